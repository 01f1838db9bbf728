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
