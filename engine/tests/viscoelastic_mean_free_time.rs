//! The initial mean collision time of the viscoelastic explosion: kinetic
//! theory, as for the hard explosion (`explosion_mean_free_time.rs`), not a
//! measurement over the first sample interval.
//!
//! The start is the hard explosion's: a gas at rest and the impulse
//! particles moving at v0 from the centre. An impulse particle touches
//! (overlaps) every resting particle whose centre comes within one diameter
//! d = 2 radii of its path, so its collision rate is n v0 s with the
//! cross-section s = 2d = 4 in 2D and pi d^2 = 4 pi in 3D (unit radius),
//! tau = 1 / (n v0 s), n = N / L^D. Until this test the scene stored
//! n_active (t_1 - t_0) / (2 onsets) over the first sample interval with a
//! contact, which depended on the sample grid: for L = 60 and
//! t_first = 0.01, 0.1, 0.5, 2 seed 1 gave 0.18, 0.25, 1.25, 2.0.
//!
//! As in the hard case, each touch wakes one resting particle, so before
//! secondary contacts N_a(t) = 2D (1 + t / tau): the activation rate checks
//! that tau is the physical one (a radius used for the diameter would be a
//! factor 2 (2D) or 4 (3D) off).

use engine::output::Silent;
use engine::soft::{run, ViscoelasticSpec};
use engine::spec::SampleGrid;
use std::f64::consts::PI;

fn spec(dim: usize, side: f64, phi: f64, grid: SampleGrid) -> ViscoelasticSpec {
    ViscoelasticSpec {
        phi,
        ..ViscoelasticSpec::new(dim, side, grid)
    }
}

/// 1 / (n v0 s), written out here (not the engine's function).
fn kinetic_theory(s: &ViscoelasticSpec) -> f64 {
    let n = s.n_particles() as f64 / s.side.powi(s.dim as i32);
    let cross_section = if s.dim == 2 {
        2.0 * 2.0
    } else {
        PI * 2.0 * 2.0
    };
    1.0 / (n * s.v0 * cross_section)
}

#[test]
fn initial_collision_time_is_kinetic_theory_for_any_sample_grid() {
    // The reported case (2D, L = 60, t_max = 5), a slower impulse, and 3D.
    for (dim, side, v0, t_max) in [
        (2, 60.0, 1.0, 5.0),
        (2, 60.0, 0.5, 5.0),
        (3, 20.0, 1.0, 4.0),
    ] {
        let mut values = vec![];
        for t_first in [0.01, 0.1, 0.5, 2.0] {
            for samples in [5, 20] {
                let grid = SampleGrid {
                    t_max,
                    t_first,
                    samples,
                };
                let s = ViscoelasticSpec {
                    v0,
                    ..spec(dim, side, 0.2, grid)
                };
                let expected = kinetic_theory(&s);
                for seed in [0, 1] {
                    let out = run(&s, seed, &Silent).unwrap();
                    assert!(out.collisions > 0, "no contact: nothing to time");
                    let tau = out.initial_collision_time;
                    assert!(
                        (tau - expected).abs() <= 1e-12 * expected,
                        "{dim}D v0 = {v0}, t_first = {t_first}, samples = {samples}, seed {seed}: \
                         {tau} instead of 1 / (n v0 s) = {expected}"
                    );
                    values.push(tau);
                }
            }
        }
        // Not only close: the same number for every grid and seed.
        assert!(values.iter().all(|&v| v == values[0]), "{values:?}");
    }
}

fn activation_against_tau(dim: usize, side: f64, phi: f64, t: f64) {
    let s = spec(
        dim,
        side,
        phi,
        SampleGrid {
            t_max: t,
            t_first: 0.5 * t,
            samples: 2,
        },
    );
    let seeds = 0..300u64;
    let k = (2 * dim) as f64;
    let mut woken = 0.0;
    let mut tau = 0.0;
    for seed in seeds.clone() {
        let out = run(&s, seed, &Silent).unwrap();
        tau = out.initial_collision_time;
        woken += out.series("Na").unwrap().last().unwrap() - k;
    }
    woken /= seeds.count() as f64;
    // t / tau about 0.2: secondary contacts add about (t / tau)^2 / 2
    // relative, the dilute gas's Enskog factor 1.08 (2D) and 1.05 (3D); the
    // sampling error of the mean is about 6%. Measured over 2000 seeds:
    // 1.081 (2D) and 1.031 (3D), as the hard explosion at the matching
    // restitution r = 0.19 (1.072 and 1.035); these 300 seeds give 1.086
    // and 0.923. The boxes are large so that the impulse particles, which
    // n counts but nobody hits, are a negligible part of N (at L = 40 in
    // 2D they are 4 of 25, and the ratio drops to 0.87).
    let predicted = k * t / tau;
    let ratio = woken / predicted;
    assert!(
        (0.85..1.2).contains(&ratio),
        "{dim}D: {woken:.3} particles woken by t = {t}, kinetic theory {predicted:.3} (tau = {tau:.3}); ratio {ratio:.3}"
    );
}

#[test]
fn viscoelastic_tau_is_the_impulse_particles_mean_free_time_2d() {
    // N = 637, n = 0.0159 per radius^2, tau = 1 / (4 n) = 15.7.
    activation_against_tau(2, 200.0, 0.05, 3.0);
}

#[test]
fn viscoelastic_tau_is_the_impulse_particles_mean_free_time_3d() {
    // N = 1031, n = 0.0048 per radius^3, tau = 1 / (4 pi n) = 16.7.
    activation_against_tau(3, 60.0, 0.02, 3.0);
}
