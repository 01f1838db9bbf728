//! The explosion observables of physics.md section 5 at t = 0, where they
//! are known exactly: 2 D impulse particles (four in 2D, six in 3D) at
//! distance 0.75 from the centre move radially outwards at v0, everything
//! else is at rest. So R(0) = 0.75 (their centre of mass is the
//! centre), N_a(0) = 2D, E(0) = 2D v0^2 / 2 (E = sum m v^2 / 2), and
//! P_r(0) = 2D v0 (each contributes m v . d/|d| = v0). The scaling tests
//! fit only exponents, which none of these prefactors changes.

mod common;
use engine::spec::*;

fn check(dim: usize, side: f64, v0: f64) {
    let mut spec = common::explosion_2d(side, 0.2, 0.5, common::grid(0.5, 5.0, 6));
    spec.gas.dim = dim;
    spec.v0 = v0;
    let out = engine::run(&SceneSpec::Explosion(spec), 3, &engine::output::Silent).unwrap();
    assert_eq!(out.time[0], 0.0);
    let at0 = |name: &str| out.series(name).unwrap()[0];
    let k = (2 * dim) as f64;
    let close = |name: &str, want: f64| {
        let got = at0(name);
        assert!(
            (got - want).abs() < 1e-12 * want,
            "{dim}D {name}(0) = {got}, expected {want}"
        );
    };
    close("R", 0.75);
    close("Na", k);
    close("E", k * v0 * v0 / 2.0);
    close("Pr", k * v0);
    // Inelastic collisions only lose energy; the blast has collided by t_max.
    let e = out.series("E").unwrap();
    assert!(
        e.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)),
        "E rose: {e:?}"
    );
    assert!(*e.last().unwrap() < 0.99 * e[0], "no dissipation: {e:?}");
    assert!(*out.series("Na").unwrap().last().unwrap() > k);
}

#[test]
fn explosion_observables_at_the_impulse_2d() {
    check(2, 40.0, 1.5);
}

#[test]
fn explosion_observables_at_the_impulse_3d() {
    check(3, 16.0, 0.8);
}

#[test]
fn every_particle_that_moved_is_active() {
    // physics.md section 5: a particle is active once it has collided at
    // least once, and only a collision sets a resting particle moving. So a
    // particle still inactive at a snapshot sits exactly where it sat,
    // inactive, at the previous one, whichever of a colliding pair the event
    // loop called i or j. (Snapshots list particles in memory order, which
    // the event loop re-sorts by cell: match them by position, not index.)
    let mut spec = common::explosion_2d(60.0, 0.2, 0.5, common::grid(0.5, 25.0, 12));
    spec.snapshots = 6;
    let out = engine::run(&SceneSpec::Explosion(spec), 5, &engine::output::Silent).unwrap();
    assert_eq!(out.snapshots.len(), 6);
    let resting = |s: &engine::output::Snapshot| -> std::collections::HashSet<[u64; 2]> {
        s.positions
            .chunks(2)
            .zip(&s.active)
            .filter(|(_, &a)| !a)
            .map(|(p, _)| [p[0].to_bits(), p[1].to_bits()])
            .collect()
    };
    for w in out.snapshots.windows(2) {
        let (before, after) = (resting(&w[0]), resting(&w[1]));
        let moved = after.difference(&before).count();
        assert_eq!(
            moved, 0,
            "{moved} inactive particles moved between t = {} and {}",
            w[0].time, w[1].time
        );
        // The blast has grown: fewer resting particles.
        assert!(after.len() < before.len());
    }
}

#[test]
fn a_nearly_resting_ambient_gas_is_activated_like_a_resting_one() {
    // physics.md section 5, ambient variant: a collision that involves an
    // I particle turns the E particle into I, whichever of the two moves.
    // With lambda -> 0 the ambient gas is at rest and the blast must
    // recruit it as in the plain explosion (the same positions for the
    // same seed); an E particle left type E after hitting an I particle
    // would show as a smaller N_a.
    let run = |lambda: f64, seed: u64| {
        let spec = ExplosionSpec {
            lambda,
            ..common::explosion_2d(60.0, 0.2, 0.5, common::grid(0.5, 25.0, 8))
        };
        let out = engine::run(&SceneSpec::Explosion(spec), seed, &engine::output::Silent).unwrap();
        *out.series("Na").unwrap().last().unwrap()
    };
    let (mut at_rest, mut ambient) = (0.0, 0.0);
    for seed in 0..8 {
        at_rest += run(0.0, seed);
        ambient += run(1e-4, seed);
    }
    eprintln!("N_a: resting gas {at_rest}, lambda 1e-4 {ambient}");
    assert!(at_rest > 500.0, "{at_rest}");
    assert!(
        (ambient / at_rest - 1.0).abs() < 0.04,
        "N_a at t_max: resting gas {at_rest}, lambda = 1e-4 {ambient}"
    );
}
