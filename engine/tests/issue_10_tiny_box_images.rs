//! Regression test (issue 10, extreme cases): in a box narrower than three
//! cells the grid is a single cell and every pair is predicted directly. The
//! pair that collides may be a periodic image other than the nearest one at
//! prediction time; only the minimum image used to be tried, so two disks in
//! a box of side 2.5 moving apart never collided again (0 collisions instead
//! of ~180 per particle over t = 100).
//!
//! Reference: for N = 2 with zero total momentum, elastic collisions keep
//! the relative speed u = 2 |v_1| fixed, and the relative coordinate is a
//! point billiard in the torus minus a ball of radius 1 (a Sinai billiard,
//! ergodic). Its mean free path is Santalo's formula: pi |Q| / |dQ| in 2D,
//! 4 |Q| / |dQ| in 3D (Chernov 1997, "Entropy, Lyapunov exponents and mean
//! free path for billiards"), so the collision rate is u / lambda with
//! lambda = (L^2 - pi) / 2 (2D) and (L^3 - 4 pi / 3) / pi (3D).

use engine::edmd::Edmd;
use engine::geometry::vector::norm2;
use engine::geometry::PeriodicBox;
use engine::init::{random_positions, thermal_velocities};
use engine::laws::Smooth;
use engine::output::Silent;
use engine::particles::Particles;
use engine::random::Stream;
use engine::spec::Restitution;

/// Mean collision rate of N = 2 over `seeds` realizations to `t_max`, and
/// the smallest contact ratio seen at the samples.
fn pair_rate<const D: usize>(side: f64, t_max: f64, seeds: u64) -> (f64, f64, f64) {
    let (mut measured, mut predicted, mut min_d) = (0.0, 0.0, f64::INFINITY);
    for seed in 0..seeds {
        let mut rng = Stream::new(seed);
        let bx = PeriodicBox::<D>::new(side);
        let pos = random_positions(&mut rng, &bx, 2).unwrap();
        let vel = thermal_velocities::<D>(&mut rng, 2, 1.0);
        let u = 2.0 * norm2(&vel[0]).sqrt();
        let mut sim = Edmd::new(
            bx,
            Particles::new(pos, vel, vec![]),
            Smooth::new(Restitution::constant(1.0)),
            1.0,
        );
        assert_eq!(sim.grid.per_axis, 1, "not the one-cell grid");
        let mut t = 1.0;
        while t <= t_max {
            sim.run_until(t, u64::MAX, &Silent).unwrap();
            min_d = min_d.min(sim.min_distance());
            sim.synchronise(&Silent);
            t += 1.0;
        }
        let (free, surface) = if D == 2 {
            (
                side * side - std::f64::consts::PI,
                2.0 * std::f64::consts::PI,
            )
        } else {
            (
                side.powi(3) - 4.0 / 3.0 * std::f64::consts::PI,
                4.0 * std::f64::consts::PI,
            )
        };
        let lambda = if D == 2 { std::f64::consts::PI } else { 4.0 } * free / surface;
        measured += sim.collisions as f64 / t_max;
        predicted += u / lambda;
    }
    (measured / seeds as f64, predicted / seeds as f64, min_d)
}

#[test]
fn two_disks_in_a_tiny_box_collide_at_the_billiard_rate() {
    let (m, p, min_d) = pair_rate::<2>(2.5, 1000.0, 4);
    eprintln!("rate {m} vs billiard {p}, min distance {min_d}");
    assert!((m / p - 1.0).abs() < 0.05, "rate {m} vs billiard {p}");
    assert!(min_d > 1.0 - 1e-9, "overlap: {min_d}");
}

#[test]
fn two_spheres_in_a_tiny_box_collide_at_the_billiard_rate() {
    let (m, p, min_d) = pair_rate::<3>(2.5, 1000.0, 4);
    eprintln!("rate {m} vs billiard {p}, min distance {min_d}");
    assert!((m / p - 1.0).abs() < 0.05, "rate {m} vs billiard {p}");
    assert!(min_d > 1.0 - 1e-9, "overlap: {min_d}");
}
