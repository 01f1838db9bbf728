//! The viscoelastic explosion scene: conservation laws, monotone dissipation,
//! determinism, and the stop when the front reaches the periodic boundary.
//!
//! References: physics.md sections 5 and 6. The total momentum of the
//! isotropic impulse is zero and pair forces are exactly antisymmetric
//! (Newton's third law), so it stays zero to round-off; for A > 0 the
//! mechanical energy can only decrease (Brilliantov et al., PRE 53, 5382
//! (1996): the dissipated power is (3/2) A rho sqrt(xi) (dxi/dt)^2 >= 0), so the
//! kinetic energy at times with no contact in progress is nonincreasing. The
//! determinism checks follow rapier's `identical_results_for_any_worker_count`.

use engine::output::{Silent, StopReason};
use engine::soft::scene::{run_with_state, FinalState, RunOptions};
use engine::soft::{run, Integrator, ViscoelasticSpec};
use engine::spec::SampleGrid;
use engine::Realization;

fn small(dim: usize, side: f64, t_max: f64) -> ViscoelasticSpec {
    ViscoelasticSpec::new(
        dim,
        side,
        SampleGrid {
            t_max,
            t_first: 0.1,
            samples: 25,
        },
    )
}

fn total_momentum(s: &FinalState) -> Vec<f64> {
    let d = s.centre.len();
    (0..d)
        .map(|k| s.velocities.iter().map(|v| v[k]).sum())
        .collect()
}

#[test]
fn momentum_stays_zero_and_energy_decreases_2d() {
    for integrator in [Integrator::Rk4, Integrator::VelocityVerlet] {
        let spec = ViscoelasticSpec {
            integrator,
            ..small(2, 80.0, 60.0)
        };
        let (r, state) = run_with_state(&spec, 11, &Silent, &RunOptions::default()).unwrap();
        // L = 80 keeps the front clear of the boundary to t = 60 (at L = 40
        // it gets there near t = 20), so the final state is the last sample's.
        assert_eq!(r.stop, StopReason::Completed, "{:?}", r.notes);
        assert_eq!(r.time.len(), 26);
        assert!(r.collisions > 20, "{}", r.collisions);
        for p in total_momentum(&state) {
            assert!(p.abs() < 1e-12, "{integrator}: total momentum {p}");
        }
        // E (kinetic) may dip during a contact and recover as the contact
        // releases its elastic energy; it never exceeds an earlier value by
        // more than the elastic energy in contacts then, at most u^2 / 4 for
        // a contact at impact speed u: a percent of E here (measured: E rose
        // by 0.5% between two samples, RK4, the earlier one inside a contact).
        let e = r.series("E").unwrap();
        assert_eq!(e[0], 2.0);
        for w in e.windows(2) {
            assert!(
                w[1] <= w[0] * (1.0 + 1e-2),
                "{integrator}: E rose from {} to {}",
                w[0],
                w[1]
            );
        }
        assert!(e.last().unwrap() < &1.0, "dissipation: {e:?}");
        let na = r.series("Na").unwrap();
        assert!(na.windows(2).all(|w| w[1] >= w[0]) && na[0] == 4.0);
        let count = state.active.iter().filter(|&&a| a).count() as f64;
        assert_eq!(*na.last().unwrap(), count);
        let rr = r.series("R").unwrap();
        assert_eq!(rr[0], 1.5);
        assert!(rr.last().unwrap() > &8.0, "{rr:?}");
        let pr = r.series("Pr").unwrap();
        assert_eq!(pr[0], 4.0);
        assert!(pr.iter().all(|&p| p > 0.0), "{pr:?}");
    }
}

#[test]
fn elastic_explosion_conserves_energy_3d() {
    // 3D, six impulse particles, A = 0: kinetic energy at the end (no
    // contact in progress, or a tiny one) equals the initial 3 v0^2 to the
    // integrator's accuracy at 12 steps per contact (~2e-4 per collision).
    // The elastic front outruns v0 (each head-on contact passes the motion
    // on a diameter ahead): in L = 40 it reaches the boundary near t = 7.4.
    let spec = ViscoelasticSpec {
        a_visc: 0.0,
        ..small(3, 40.0, 6.0)
    };
    let (r, state) = run_with_state(&spec, 5, &Silent, &RunOptions::default()).unwrap();
    assert_eq!(r.stop, StopReason::Completed, "{:?}", r.notes);
    assert_eq!(state.centre.len(), 3);
    assert!(r.collisions > 10, "{}", r.collisions);
    let e = r.series("E").unwrap();
    assert_eq!(e[0], 3.0);
    assert!((e.last().unwrap() / 3.0 - 1.0).abs() < 5e-3, "{e:?}");
    for p in total_momentum(&state) {
        assert!(p.abs() < 1e-12, "total momentum {p}");
    }
}

fn run_threads(
    spec: &ViscoelasticSpec,
    seed: u64,
    threads: usize,
    parallel_min: usize,
) -> (Realization, FinalState) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run_with_state(spec, seed, &Silent, &RunOptions { parallel_min }).unwrap())
}

#[test]
fn same_seed_same_bits_for_any_thread_count() {
    // Seed 3 reaches the boundary (near t = 28), seed 4 does not.
    let spec = small(2, 60.0, 30.0);
    let a = run(&spec, 3, &Silent).unwrap();
    let b = run(&spec, 3, &Silent).unwrap();
    assert_eq!(a, b);
    let c = run(&spec, 4, &Silent).unwrap();
    assert_ne!(a.series("R"), c.series("R"), "different seeds must differ");
    // parallel_min = 1 forces the rayon path on every evaluation.
    let serial = run_threads(&spec, 3, 1, usize::MAX);
    for (threads, pmin) in [(1, 1), (2, 1), (2, 2048)] {
        let par = run_threads(&spec, 3, threads, pmin);
        assert_eq!(serial.0, par.0, "{threads} threads, parallel_min {pmin}");
        assert_eq!(serial.1, par.1, "{threads} threads, parallel_min {pmin}");
    }
    assert_eq!(serial.0, a);
}

#[test]
fn three_d_is_identical_for_one_and_two_threads() {
    // Reaches the boundary near t = 5.5, the same step for both.
    let spec = ViscoelasticSpec {
        integrator: Integrator::VelocityVerlet,
        ..small(3, 30.0, 10.0)
    };
    let one = run_threads(&spec, 9, 1, usize::MAX);
    let two = run_threads(&spec, 9, 2, 1);
    assert!(one.0.collisions > 0);
    assert_eq!(one, two);
}

/// A box far too small for t_max (the reviewer's case: L = 50, t_max = 1000,
/// where the disturbance gets within two diameters of L/2 near t = 20):
/// the run stops there, as the hard explosion does, with
/// `FrontReachedBoundary`, and its series end at the last sample before
/// (until this test it went on to t_max with a note, R falling at the end as
/// the periodic images met).
#[test]
fn the_front_at_the_boundary_stops_the_run() {
    for (dim, side, seed) in [(2, 50.0, 0), (2, 50.0, 1), (3, 24.0, 2)] {
        let grid = SampleGrid {
            t_max: 1000.0,
            t_first: 0.5,
            samples: 20,
        };
        let spec = ViscoelasticSpec::new(dim, side, grid);
        let all = grid.times();
        let (r, state) = run_with_state(&spec, seed, &Silent, &RunOptions::default()).unwrap();
        assert_eq!(r.stop, StopReason::FrontReachedBoundary, "{:?}", r.notes);
        let n = r.time.len();
        assert!(
            n >= 2 && n < all.len(),
            "{dim}D: {n} of {} samples",
            all.len()
        );
        assert_eq!(r.time[..], all[..n], "not a prefix of the grid");
        for s in &r.series {
            assert_eq!(s.values.len(), n, "{}", s.name);
        }
        let note = r.notes.last().unwrap();
        assert!(
            note.starts_with("the front reached the boundary at t = ")
                && note.contains(&format!("series end at sample {n} of {}", all.len())),
            "{note}"
        );
        // Stopped before the next sample, with an active particle beyond
        // L/2 minus two diameters (the final state is the stop's): a resting
        // particle just touched, at most a diameter (2 radii) and a step
        // beyond the moving ones, which were inside the step before.
        let limit = spec.boundary_distance();
        assert_eq!(limit, 0.5 * side - 4.0);
        let far = state
            .positions
            .iter()
            .zip(&state.active)
            .filter(|(_, &a)| a)
            .map(|(p, _)| {
                p.iter()
                    .zip(&state.centre)
                    .map(|(x, c)| {
                        let d = (x - c).abs();
                        d.min(side - d).powi(2)
                    })
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        assert!(far > limit && far < limit + 2.1, "{dim}D: {far} vs {limit}");
        // The checks above all passed on the old code except the stop; its
        // series reached t_max.
        assert!(*r.time.last().unwrap() < 100.0, "{:?}", r.time);
    }
}
