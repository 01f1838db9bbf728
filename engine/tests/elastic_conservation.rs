//! Elastic hard spheres conserve kinetic energy and momentum exactly in
//! exact arithmetic; in floating point the relative energy error must stay
//! at round-off (1e-10) over 10^6 collisions, and no pair may ever overlap.
//! (Standard EDMD validation, e.g. Rapaport, "The Art of Molecular Dynamics
//! Simulation", ch. 14; Alder & Wainwright 1959.)

use engine::edmd::Edmd;
use engine::geometry::PeriodicBox;
use engine::init::{random_positions, thermal_velocities};
use engine::laws::Smooth;
use engine::observe::energy::{momentum, translational_temperature};
use engine::output::Silent;
use engine::particles::Particles;
use engine::random::Stream;
use engine::spec::Restitution;

/// An elastic gas of `n` spheres at T = 1, randomly placed.
fn elastic_gas<const D: usize>(side: f64, n: usize, seed: u64) -> Edmd<D, Smooth> {
    let mut rng = Stream::new(seed);
    let bx = PeriodicBox::<D>::new(side);
    let pos = random_positions(&mut rng, &bx, n).unwrap();
    let vel = thermal_velocities::<D>(&mut rng, n, 1.0);
    let p = Particles::new(pos, vel, vec![]);
    Edmd::new(bx, p, Smooth::new(Restitution::constant(1.0)), 0.1)
}

fn check<const D: usize>(side: f64, n: usize, collisions: u64) {
    let mut sim = elastic_gas::<D>(side, n, 2024);
    let e0 = translational_temperature(sim.p.velocities(), n);
    let mut t = 1.0;
    let mut min_d = f64::INFINITY;
    while sim.collisions < collisions {
        sim.run_until(t, collisions, &Silent).unwrap();
        min_d = min_d.min(sim.min_distance());
        sim.synchronise(&Silent);
        t *= 1.5;
    }
    let e1 = translational_temperature(sim.p.velocities(), n);
    let p1 = momentum(sim.p.velocities());
    assert!(sim.collisions >= collisions);
    assert!(
        ((e1 - e0) / e0).abs() < 1e-10,
        "relative energy drift {}",
        (e1 - e0) / e0
    );
    for k in 0..D {
        assert!(p1[k].abs() < 1e-9 * (n as f64).sqrt(), "momentum {p1:?}");
    }
    assert!(min_d > 1.0 - 1e-9, "overlap: min distance {min_d}");
}

#[test]
fn elastic_disks_conserve_energy_over_a_million_collisions() {
    // phi = 0.3, N = 1000
    check::<2>(51.2, 1000, 1_000_000);
}

#[test]
fn elastic_spheres_conserve_energy_over_a_million_collisions() {
    // phi = 0.2, N = 1000
    check::<3>(13.8, 1000, 1_000_000);
}

/// Boxes under three cell widths have no cells: predictions use the minimum
/// image and must be refreshed before another image can come closer, or a
/// pair passes through each other after its first collision. Checked by
/// sampling the minimum distance finely over thousands of collisions.
fn tiny_box<const D: usize>(side: f64, n: usize) {
    let mut sim = elastic_gas::<D>(side, n, 7);
    let e0 = translational_temperature(sim.p.velocities(), n);
    let mut min_d = f64::INFINITY;
    for k in 1..=20_000 {
        sim.run_until(0.05 * k as f64, u64::MAX, &Silent).unwrap();
        min_d = min_d.min(sim.min_distance());
    }
    let e1 = translational_temperature(sim.p.velocities(), n);
    assert!(sim.collisions > 1000, "only {} collisions", sim.collisions);
    assert!(min_d > 1.0 - 1e-9, "overlap: min distance {min_d}");
    assert!(((e1 - e0) / e0).abs() < 1e-10);
}

#[test]
fn tiny_boxes_without_cells_never_miss_a_collision() {
    tiny_box::<2>(2.8, 2);
    tiny_box::<2>(4.5, 5);
    tiny_box::<3>(2.9, 3);
}
