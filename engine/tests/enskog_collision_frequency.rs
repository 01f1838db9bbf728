//! The collision frequency of an elastic hard-sphere gas at phi = 0.05
//! matches Enskog theory, omega = 2 n g2 sqrt(pi T) (2D) and
//! 4 n g2 sqrt(pi T) (3D) with the Henderson / Carnahan-Starling contact
//! value (Chapman & Cowling; physics.md section 8), within 2%.

mod common;
use common::*;
use engine::theory;

fn check(dim: usize) {
    let phi = 0.05;
    let n = 2000;
    let side = side_for(dim, n, phi);
    let spec = smooth(dim, side, phi, 1.0, 0.0, 1.0, 2);
    let engine::SceneSpec::FreeCooling(fc) = spec else {
        unreachable!()
    };
    let omega =
        theory::collision_frequency(dim, fc.gas.number_density(), fc.gas.realised_phi(), 1.0);
    // About 40 collisions per particle per realization.
    let t_end = 40.0 / omega;
    let spec = smooth(dim, side, phi, 1.0, 0.0, t_end, 4);
    let (t, cpp) = ensemble(&spec, 0..4, "collisions_per_particle");
    // Rate over the second half (the start is already at equilibrium velocities;
    // positions from random insertion relax within a collision time).
    let k = t.len() - 1;
    let rate = (cpp[k] - cpp[1]) / (t[k] - t[1]);
    let rel = (rate - omega) / omega;
    assert!(
        rel.abs() < 0.02,
        "D={dim}: measured {rate:.5}, Enskog {omega:.5} ({:+.2}%)",
        100.0 * rel
    );
}

#[test]
fn disks_collide_at_the_enskog_rate() {
    check(2);
}

#[test]
fn spheres_collide_at_the_enskog_rate() {
    check(3);
}
