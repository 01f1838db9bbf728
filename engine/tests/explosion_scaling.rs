//! Granular explosions in 2D at phi = 0.2 (physics.md sections 5 and 8):
//! the elastic blast conserves energy and its radius grows as
//! t^{2/(D+2)} = t^{1/2}; the inelastic one (r = 0.1) conserves radial
//! momentum at late times (it never decreases: collisions only convert
//! random into radial motion) and grows as t^{1/(D+1)} = t^{1/3}
//! (Pathak, Jabeen, Das, Rajesh, PRL 112, 038001 (2014); Joy, Pathak,
//! Rajesh PRE 95, 062912 (2017)). Exponents are fitted per realization in
//! the late window and averaged; the tolerance allows the slow approach to
//! the asymptote (the elastic slope is 0.44 at t ~ 10^2 and 0.49 at
//! t ~ 10^3) but not the other regime's exponent.

mod common;

use engine::spec::*;

fn explosion(side: f64, r: f64, t_max: f64) -> SceneSpec {
    SceneSpec::Explosion(common::explosion_2d(
        side,
        0.2,
        r,
        common::grid(1.0, t_max, 30),
    ))
}

/// Least-squares slope of ln y against ln t for t in [t_lo, t_hi].
fn slope(t: &[f64], y: &[f64], t_lo: f64, t_hi: f64) -> f64 {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= t_lo && **t <= t_hi)
        .map(|(t, y)| (t.ln(), y.ln()))
        .collect();
    assert!(pts.len() >= 4, "too few points in the fit window");
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

fn fitted_exponent(
    spec: &SceneSpec,
    seeds: u64,
    t_lo: f64,
    t_hi: f64,
    check: impl Fn(&engine::Realization),
) -> (f64, f64) {
    let slopes: Vec<f64> = (0..seeds)
        .map(|s| {
            let out = engine::run(spec, s, &engine::output::Silent).unwrap();
            check(&out);
            slope(&out.time, out.series("R").unwrap(), t_lo, t_hi)
        })
        .collect();
    let n = slopes.len() as f64;
    let mean = slopes.iter().sum::<f64>() / n;
    let var = slopes.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

#[test]
fn elastic_explosion_conserves_energy_and_grows_as_t_to_the_half() {
    let spec = explosion(600.0, 1.0, 5000.0);
    let (a, err) = fitted_exponent(&spec, 2, 500.0, 5000.0, |out| {
        assert_eq!(out.stop, engine::output::StopReason::Completed);
        common::assert_energy_watched(out);
    });
    eprintln!("elastic 2D explosion: R ~ t^{a:.3} +- {err:.3}");
    assert!(
        (a - 0.5).abs() < 0.03,
        "elastic exponent {a} +- {err}, expected 1/2"
    );
}

#[test]
fn inelastic_explosion_keeps_radial_momentum_and_grows_as_t_to_the_third() {
    let spec = explosion(200.0, 0.1, 8000.0);
    let (a, err) = fitted_exponent(&spec, 4, 800.0, 8000.0, |out| {
        let pr = out.series("Pr").unwrap();
        // Radial momentum is nondecreasing (up to sampling noise of the active set).
        assert!(
            pr.windows(2).all(|w| w[1] >= w[0] * (1.0 - 1e-3)),
            "Pr decreased: {pr:?}"
        );
        let e = out.series("E").unwrap();
        assert!(e.windows(2).all(|w| w[1] <= w[0]), "energy increased");
    });
    eprintln!("inelastic 2D explosion: R ~ t^{a:.3} +- {err:.3}");
    assert!(
        (a - 1.0 / 3.0).abs() < 0.03,
        "inelastic exponent {a} +- {err}, expected 1/3"
    );
}
