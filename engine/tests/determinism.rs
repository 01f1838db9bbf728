//! The same scene and seed give bitwise-identical output; another seed
//! gives another realization.

mod common;
use common::*;

fn bits(r: &engine::Realization) -> Vec<u64> {
    r.series
        .iter()
        .flat_map(|s| s.values.iter().map(|v| v.to_bits()))
        .collect()
}

#[test]
fn same_seed_same_bits() {
    for spec in [
        smooth(2, 30.0, 0.2, 0.5, 1e-4, 20.0, 10),
        smooth(3, 10.0, 0.3, 0.8, 1e-4, 5.0, 10),
        rough(3, 10.0, 0.2, 0.9, 0.3, 1.0, 5.0, 10),
    ] {
        let a = engine::run(&spec, 11, &engine::output::Silent).unwrap();
        let b = engine::run(&spec, 11, &engine::output::Silent).unwrap();
        let c = engine::run(&spec, 12, &engine::output::Silent).unwrap();
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a.collisions, b.collisions);
        assert_ne!(bits(&a), bits(&c));
    }
}

#[test]
fn extras_are_produced_only_when_asked_and_are_finite() {
    let spec = smooth(2, 40.0, 0.3, 0.5, 1e-4, 50.0, 8);
    let plain = engine::run(&spec, 1, &engine::output::Silent).unwrap();
    assert!(plain.series("kurtosis").is_none() && plain.histograms.is_empty());
    let engine::SceneSpec::FreeCooling(mut fc) = spec else {
        unreachable!()
    };
    fc.extras.clusters = true;
    fc.extras.velocity_distribution = true;
    let spec = engine::SceneSpec::FreeCooling(fc);
    let out = engine::run(&spec, 1, &engine::output::Silent).unwrap();
    // The extras do not perturb the dynamics.
    assert_eq!(
        bits(&plain)[..],
        bits(&out)[..plain.series.iter().map(|s| s.values.len()).sum::<usize>()]
    );
    let k = out.series("kurtosis").unwrap();
    assert!(k[0].abs() < 0.2, "initial Gaussian kurtosis {}", k[0]);
    let m = out.series("cluster_M_max").unwrap();
    assert!(m.iter().all(|x| *x >= 1.0 && x.is_finite()));
    assert_eq!(out.histograms.len(), 2);
    for h in &out.histograms {
        assert_eq!(h.values.len(), out.time.len());
        assert!(h.values.iter().flatten().all(|x| x.is_finite()));
    }
}

/// Prefetching (`Edmd::prefetch`, on by default only where the state
/// outgrows the L2 cache) is a cache hint: forced on and off in small
/// boxes (many cells at the periodic boundary, where its addresses are
/// clamped) it must leave every bit of the trajectory as it was.
#[test]
fn prefetching_changes_no_bit() {
    fn run<const D: usize>(n: usize, r0: f64, prefetch: bool) -> (u64, u64, Vec<u64>) {
        use engine::geometry::PeriodicBox;
        use engine::laws::Smooth;
        use engine::spec::Restitution;
        let phi = 0.2;
        let volume = engine::spec::unit_sphere_volume(D);
        let bx = PeriodicBox::<D>::new((n as f64 * volume / phi).powf(1.0 / D as f64));
        let mut rng = engine::random::Stream::new(7);
        let p = engine::scenes::start::thermal_gas::<D>(&mut rng, &bx, n, phi, None, &mut vec![])
            .unwrap();
        let law = Smooth::new(Restitution {
            r0,
            delta: 1e-4,
            sigma: f64::INFINITY,
        });
        let mut sim = engine::edmd::Edmd::new(bx, p, law, 1e-3);
        sim.prefetch = prefetch;
        sim.run_until(1e9, 40 * n as u64, &engine::output::Silent)
            .unwrap();
        let bits = sim
            .positions_now()
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect();
        (sim.collisions, sim.events, bits)
    }
    for r0 in [1.0, 0.5] {
        assert_eq!(run::<3>(2000, r0, false), run::<3>(2000, r0, true));
        assert_eq!(run::<2>(2000, r0, false), run::<2>(2000, r0, true));
    }
}
