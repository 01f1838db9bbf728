//! Finite-size scaling on synthetic ensembles with known exponents
//! (physics.md section 9): T(t, L) = L^{-z theta} f(t / L^z) with
//! f(x) = x^-theta (1 + x^2)^{-(eta - theta)/2} and log-normal, time-correlated
//! noise per realization. The collapse must recover (theta, z) within its
//! bootstrap error bars, and within absolute tolerances tight enough that
//! a wrong exponent (off by 0.1) fails.

use sweep::fss::synthetic::{generate, SyntheticSpec};
use sweep::fss::{analyse, AnalysisOptions};

fn check(theta: f64, z: f64, seed: u64) {
    let mut spec = SyntheticSpec::new(theta, z);
    spec.seed = seed;
    let series = generate(&spec);
    let opts = AnalysisOptions {
        n_bootstrap: 100,
        ..AnalysisOptions::default()
    };
    let r = analyse(&series, &opts).unwrap();
    let msg = format!("true (theta, z) = ({theta}, {z}); got {r:#?}");
    assert_eq!(r.n_bootstrap, 100);
    assert_eq!(r.bootstrap, "realizations");
    assert!(r.theta_err > 0.0 && r.z_err > 0.0, "{msg}");
    // Within the error bars (4 sigma: three cases, two exponents each)...
    assert!((r.theta - theta).abs() < 4.0 * r.theta_err, "{msg}");
    assert!((r.z - z).abs() < 4.0 * r.z_err, "{msg}");
    // ... and the error bars are small enough to catch a wrong exponent.
    assert!((r.theta - theta).abs() < 0.03, "{msg}");
    assert!((r.z - z).abs() < 0.06, "{msg}");
    // The collapse is good (S about 1 or below for correlated errors).
    assert!(r.quality < 2.0, "{msg}");
    // Direct power-law fit in x << 1 and late-time exponent eta = theta + 1.
    assert!((r.theta_direct - theta).abs() < 0.04, "{msg}");
    assert!(
        (r.theta_direct - theta).abs() < 4.0 * r.theta_direct_err,
        "{msg}"
    );
    assert!((r.eta - (theta + 1.0)).abs() < 0.06, "{msg}");
    // Window sensitivity was measured and is small for exact scaling.
    assert!(r.window_variants.len() >= 3, "{msg}");
    assert!(
        r.theta_window_spread < 0.05 && r.z_window_spread < 0.1,
        "{msg}"
    );
}

#[test]
fn recovers_theta_1_z_1() {
    check(1.0, 1.0, 11);
}

#[test]
fn recovers_theta_09_z_15() {
    check(0.9, 1.5, 12);
}

#[test]
fn recovers_theta_two_thirds_z_2() {
    check(2.0 / 3.0, 2.0, 13);
}

#[test]
fn wrong_exponents_give_a_much_worse_collapse() {
    use sweep::fss::fit::log_curves;
    use sweep::fss::quality::{quality, XWindow};
    let series = generate(&SyntheticSpec::new(1.0, 2.0));
    let curves = log_curves(&series, &Default::default());
    let good = quality(&curves, 1.0, 2.0, XWindow::default()).s;
    for (t, z) in [(1.1, 2.0), (0.9, 2.0), (1.0, 1.8), (1.0, 2.2)] {
        let bad = quality(&curves, t, z, XWindow::default()).s;
        assert!(bad > 5.0 * good, "S({t}, {z}) = {bad} vs S(1, 2) = {good}");
    }
}

#[test]
fn growing_observables_with_negative_theta_work() {
    // R(t) ~ t^{1/3}-like growth: theta = -1/3.
    let mut spec = SyntheticSpec::new(-1.0 / 3.0, 1.0);
    spec.eta = 0.0; // saturation at late times
                    // 128 seeds: with 32, z's error (0.05) was near the tolerance, and the
                    // test passed or failed by chance (1.35 sigma off).
    spec.n_seeds = 128;
    let r = analyse(
        &generate(&spec),
        &AnalysisOptions {
            n_bootstrap: 40,
            ..Default::default()
        },
    )
    .unwrap();
    assert!((r.theta + 1.0 / 3.0).abs() < 0.03, "{r:#?}");
    assert!((r.z - 1.0).abs() < 0.06, "{r:#?}");
    assert!((r.z - 1.0).abs() < 3.0 * r.z_err, "{r:#?}");
}

#[test]
fn the_analysis_is_deterministic_for_any_thread_count() {
    let series = generate(&SyntheticSpec::new(1.0, 1.5));
    let opts = AnalysisOptions {
        n_bootstrap: 30,
        ..Default::default()
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| analyse(&series, &opts).unwrap());
    let b = two.install(|| analyse(&series, &opts).unwrap());
    assert_eq!(a, b);
}

/// A window variant that cannot collapse is named in a warning (it was
/// left off the list without a word): here the largest size shares no x
/// range with the others, and the shrunk and shifted-up windows leave no
/// overlap of any two curves.
#[test]
fn a_failed_window_variant_is_reported() {
    let mut spec = SyntheticSpec::new(1.0, 1.0);
    spec.sizes = vec![8.0, 12.0, 128.0];
    spec.t_range = Some((4.0, 40.0));
    let series = generate(&spec);
    let opts = AnalysisOptions {
        n_bootstrap: 20,
        ..AnalysisOptions::default()
    };
    let r = analyse(&series, &opts).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("window variant \"shifted up\"") && w.contains("did not collapse")),
        "{:#?} {:?}",
        r.warnings,
        r.window_variants
    );
}

/// With weakly correlated neighbouring samples the error of a point
/// interpolated between two samples is smaller than the samples' own (two
/// independent means averaged). Interpolating the errors linearly had S
/// prefer z where two sizes' grids are offset by half a sample: at
/// correlation 0 and 60 times, z came out 1.512 (noise-averaged) against
/// 1.5 and its error bar covered the truth in 3 of 60 ensembles (audit,
/// session 14). The interpolated error now uses the neighbours' measured
/// correlation.
#[test]
fn uncorrelated_samples_do_not_bias_z() {
    let mut misses = vec![];
    for seed in 1..=4 {
        let mut spec = SyntheticSpec::new(1.0, 1.5);
        spec.correlation = 0.0;
        spec.n_seeds = 16;
        spec.seed = seed;
        let r = analyse(
            &generate(&spec),
            &AnalysisOptions {
                n_bootstrap: 60,
                ..Default::default()
            },
        )
        .unwrap();
        if (r.z - 1.5).abs() > 3.0 * r.z_err {
            misses.push((seed, r.z, r.z_err));
        }
    }
    assert!(misses.is_empty(), "z off by more than 3 sigma: {misses:?}");
}
