//! Rough spheres and disks in a full simulation: with r = 1 and beta = +1
//! the total (translational + rotational) energy is conserved to round-off
//! (physics.md section 3); energy per particle is (D/2) T + ((2D-3)/2) K.
//! With beta = -1 the spins never change, and the scene runs the smooth
//! gas. With 0 < r < 1 energy decreases monotonically.

mod common;
use common::*;

fn energy(dim: usize, t: f64, k: f64) -> f64 {
    0.5 * dim as f64 * t + 0.5 * (2 * dim - 3) as f64 * k
}

fn run(dim: usize, r: f64, beta: f64) -> engine::Realization {
    let side = side_for(dim, 1500, 0.25);
    let spec = rough(dim, side, 0.25, r, beta, 1.0, 150.0, 12);
    engine::run(&spec, 3, &engine::output::Silent).unwrap()
}

#[test]
fn elastic_perfectly_rough_gas_conserves_total_energy() {
    for dim in [2, 3] {
        let out = run(dim, 1.0, 1.0);
        assert!(
            out.collisions > 100_000,
            "only {} collisions",
            out.collisions
        );
        let (t, k) = (out.series("T").unwrap(), out.series("K").unwrap());
        let e0 = energy(dim, t[0], k[0]);
        for (ti, ki) in t.iter().zip(k) {
            let e = energy(dim, *ti, *ki);
            assert!(((e - e0) / e0).abs() < 1e-10, "D={dim}: energy {e} vs {e0}");
        }
        // Energy flows between T and K but the total holds.
        assert!(t.iter().any(|x| (x - t[0]).abs() > 1e-3));
    }
}

/// beta = -1 leaves every spin as it was (the law is then the smooth one bit
/// for bit, `rough_collision_law.rs`), so K = K0 is constant: the scene runs
/// the smooth gas, stores neither K nor K_over_T, and says why.
#[test]
fn beta_minus_one_runs_as_the_smooth_gas() {
    for (dim, r) in [(2, 1.0), (3, 1.0), (2, 0.7), (3, 0.7)] {
        let side = side_for(dim, 1500, 0.25);
        let rough_gas = rough(dim, side, 0.25, r, -1.0, 1.0, 50.0, 12);
        let out = engine::run(&rough_gas, 3, &engine::output::Silent).unwrap();
        let smooth_gas = smooth(dim, side, 0.25, r, 0.0, 50.0, 12);
        let plain = engine::run(&smooth_gas, 3, &engine::output::Silent).unwrap();
        assert!(
            out.collisions > 10_000,
            "only {} collisions",
            out.collisions
        );
        assert_eq!(out.series("T"), plain.series("T"), "D={dim} r={r}");
        assert_eq!(out.collisions, plain.collisions);
        assert!(out.series("K").is_none() && out.series("K_over_T").is_none());
        assert!(
            out.notes.iter().any(|n| n.contains("beta = -1")),
            "{:?}",
            out.notes
        );
        if r == 1.0 {
            let t = out.series("T").unwrap();
            assert!(t.iter().all(|x| (x - 1.0).abs() < 1e-10), "D={dim}: {t:?}");
        }
    }
}

#[test]
fn inelastic_rough_gas_loses_energy_monotonically() {
    for dim in [2, 3] {
        let out = run(dim, 0.8, 0.4);
        let (t, k) = (out.series("T").unwrap(), out.series("K").unwrap());
        let e: Vec<f64> = t.iter().zip(k).map(|(a, b)| energy(dim, *a, *b)).collect();
        assert!(e.windows(2).all(|w| w[1] <= w[0]), "D={dim}: {e:?}");
        assert!(e.last().unwrap() < &(0.5 * e[0]));
    }
}

/// The rough law at beta = -1 in a whole gas (not only pair by pair, as in
/// `rough_collision_law.rs`): the same trajectory as the smooth law bit for
/// bit, in 2D and 3D, and every spin unchanged. This is what lets the scene
/// run beta = -1 as smooth particles.
#[test]
fn rough_law_at_beta_minus_one_moves_a_gas_as_the_smooth_law() {
    fn check<const D: usize>(q: f64) {
        use engine::edmd::Edmd;
        use engine::geometry::PeriodicBox;
        use engine::laws::{Rough, Smooth};
        use engine::particles::Particles;
        use engine::spec::Restitution;
        let side = side_for(D, 2000, 0.2);
        let bx = PeriodicBox::<D>::new(side);
        let mut rng = engine::random::Stream::new(11);
        let pos = engine::init::random_positions::<D>(&mut rng, &bx, 2000).unwrap();
        let vel = engine::init::thermal_velocities::<D>(&mut rng, 2000, 1.0);
        let comps = if D == 2 { 1 } else { 3 };
        let spin = engine::init::thermal_spins(&mut rng, 2000, comps, q, 1.0);
        let r = Restitution {
            r0: 0.7,
            delta: 1e-4,
            sigma: 2.0,
        };
        let mut smooth = Edmd::new(
            bx,
            Particles::new(pos.clone(), vel.clone(), vec![]),
            Smooth::new(r),
            0.3,
        );
        let mut rough = Edmd::new(
            bx,
            Particles::new(pos, vel, spin.clone()),
            Rough::new(r, -1.0, q),
            0.3,
        );
        for t in [0.5, 3.0, 40.0] {
            smooth
                .run_until(t, u64::MAX, &engine::output::Silent)
                .unwrap();
            rough
                .run_until(t, u64::MAX, &engine::output::Silent)
                .unwrap();
            let a: Vec<_> = smooth.p.velocities().collect();
            let b: Vec<_> = rough.p.velocities().collect();
            assert_eq!(a, b, "D={D}: velocities differ by t = {t}");
            assert_eq!(smooth.collisions, rough.collisions);
        }
        assert!(rough.collisions > 10_000, "{} collisions", rough.collisions);
        // The loop keeps memory sorted by cell: compare the spins as a set.
        let sorted = |w: &[f64]| {
            let mut c: Vec<Vec<u64>> = w
                .chunks(comps)
                .map(|x| x.iter().map(|v| v.to_bits()).collect())
                .collect();
            c.sort_unstable();
            c
        };
        assert_eq!(sorted(&rough.p.spin), sorted(&spin), "D={D}: spins changed");
    }
    check::<2>(0.5);
    check::<3>(0.4);
}
