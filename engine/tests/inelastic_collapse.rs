//! r < 1 with delta = 0 can collapse (McNamara & Young 1992): infinitely
//! many collisions in finite time. The engine must stop with a specific
//! error naming the time and particles instead of hanging; with delta > 0
//! the same gas cools without collapse.

mod common;
use common::*;

#[test]
fn collapse_is_detected_and_delta_cures_it() {
    // Dense, strongly inelastic disks collapse within a few collisions per particle.
    let spec = smooth(2, 20.0, 0.5, 0.1, 0.0, 1e4, 20);
    let t0 = std::time::Instant::now();
    let err = engine::run(&spec, 1, &engine::output::Silent).unwrap_err();
    eprintln!(
        "collapse detected after {:.2} s: {err}",
        t0.elapsed().as_secs_f64()
    );
    let msg = err.to_string();
    assert!(msg.contains("inelastic collapse"), "{msg}");
    assert!(msg.contains("raise delta"), "{msg}");

    let cured = smooth(2, 20.0, 0.5, 0.1, 1e-4, 100.0, 20);
    let t0 = std::time::Instant::now();
    let out = engine::run(&cured, 1, &engine::output::Silent).unwrap();
    eprintln!(
        "cured run {:.2} s, {} collisions",
        t0.elapsed().as_secs_f64(),
        out.collisions
    );
    assert!(out
        .series("T")
        .unwrap()
        .iter()
        .all(|t| t.is_finite() && *t > 0.0));
}
