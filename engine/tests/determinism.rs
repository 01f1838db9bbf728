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
