//! Error bars of the collapse: they shrink as realizations are added
//! (about 1/sqrt(n_seeds)), fixing one exponent works, and data without
//! stored realizations (or only two) fall back to a parametric bootstrap.

use sweep::fss::synthetic::{generate, SyntheticSpec};
use sweep::fss::{analyse, AnalysisOptions, CollapseOptions};

fn opts(n: usize) -> AnalysisOptions {
    AnalysisOptions {
        n_bootstrap: n,
        ..AnalysisOptions::default()
    }
}

#[test]
fn error_bars_shrink_with_more_realizations() {
    // A bootstrap error is itself a noisy estimate: average it over three
    // independent ensembles for each number of seeds.
    let mean_errs = |n_seeds: usize| {
        let (mut t, mut z) = (0.0, 0.0);
        for seed in [21, 22, 23] {
            let mut spec = SyntheticSpec::new(0.9, 1.5);
            spec.n_seeds = n_seeds;
            spec.seed = seed;
            let r = analyse(
                &generate(&spec),
                &AnalysisOptions {
                    window_variants: false,
                    ..opts(100)
                },
            )
            .unwrap();
            assert_eq!(r.n_seeds, vec![n_seeds; 4]);
            t += r.theta_err / 3.0;
            z += r.z_err / 3.0;
        }
        (t, z)
    };
    let (t8, z8) = mean_errs(8);
    let (t32, z32) = mean_errs(32);
    // Expected ratio about 1/2 (1/sqrt(4)); allow for the scatter of the estimates.
    assert!(
        t32 < 0.8 * t8 && t32 > 0.3 * t8,
        "theta_err {t32} (32 seeds) vs {t8} (8)"
    );
    assert!(
        z32 < 0.8 * z8 && z32 > 0.3 * z8,
        "z_err {z32} (32 seeds) vs {z8} (8)"
    );
}

#[test]
fn fixing_theta_fits_z_only() {
    let series = generate(&SyntheticSpec::new(2.0 / 3.0, 2.0));
    let o = AnalysisOptions {
        collapse: CollapseOptions {
            fix_theta: Some(2.0 / 3.0),
            ..Default::default()
        },
        ..opts(60)
    };
    let r = analyse(&series, &o).unwrap();
    assert!(r.fixed_theta && !r.fixed_z);
    assert_eq!(r.theta, 2.0 / 3.0);
    assert_eq!(r.theta_err, 0.0);
    assert!(r.z_err > 0.0);
    assert!(
        (r.z - 2.0).abs() < 0.06 && (r.z - 2.0).abs() < 4.0 * r.z_err,
        "{r:#?}"
    );
}

#[test]
fn fixing_z_fits_theta_only() {
    let series = generate(&SyntheticSpec::new(1.0, 1.0));
    let o = AnalysisOptions {
        collapse: CollapseOptions {
            fix_z: Some(1.0),
            ..Default::default()
        },
        ..opts(60)
    };
    let r = analyse(&series, &o).unwrap();
    assert!(r.fixed_z && !r.fixed_theta);
    assert_eq!((r.z, r.z_err), (1.0, 0.0));
    assert!(
        (r.theta - 1.0).abs() < 0.03 && (r.theta - 1.0).abs() < 4.0 * r.theta_err,
        "{r:#?}"
    );
}

#[test]
fn fixing_a_wrong_exponent_shows_in_the_quality() {
    let series = generate(&SyntheticSpec::new(1.0, 1.5));
    let free = analyse(&series, &opts(0)).unwrap();
    let wrong = analyse(
        &series,
        &AnalysisOptions {
            collapse: CollapseOptions {
                fix_z: Some(1.8),
                ..Default::default()
            },
            ..opts(0)
        },
    )
    .unwrap();
    assert!(
        wrong.quality > 5.0 * free.quality,
        "{} vs {}",
        wrong.quality,
        free.quality
    );
    assert_eq!(free.bootstrap, "none");
    assert!(free.theta_err.is_nan());
}

#[test]
fn without_realizations_the_bootstrap_is_parametric() {
    let mut series = generate(&SyntheticSpec::new(1.0, 1.5));
    for s in &mut series {
        s.realizations.clear();
    }
    let r = analyse(&series, &opts(50)).unwrap();
    assert_eq!(r.bootstrap, "parametric");
    assert!(r.theta_err > 0.0 && r.theta_err.is_finite());
    assert!((r.theta - 1.0).abs() < 0.05);
}

/// Two realizations per size: a bootstrap over realizations would only
/// draw the pair again (or one of them twice, with zero standard error,
/// which fails), so its errors were zero; the parametric one is used.
#[test]
fn with_two_realizations_the_bootstrap_is_parametric() {
    let mut spec = SyntheticSpec::new(1.0, 1.5);
    spec.n_seeds = 2;
    let r = analyse(&generate(&spec), &opts(50)).unwrap();
    assert_eq!(r.bootstrap, "parametric");
    assert_eq!(r.n_bootstrap_failed, 0);
    for (v, e) in [(r.theta, r.theta_err), (r.z, r.z_err)] {
        assert!(e > 1e-4 * v && e < 0.5 * v, "{v} ± {e}");
    }
    // Those errors ignore the correlation between times and were 10-40x
    // too small (analysis audit, session 14): the result says so.
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("parametric bootstrap") && w.contains("not to be published")),
        "{:?}",
        r.warnings
    );
}

/// Few realizations give unreliable bootstrap errors, and realizations
/// that end early (NaN) make the replicates see other data than the fit:
/// both are said (before session 14 neither was, and `sweep fit` warned of
/// the second while the collapse did not).
#[test]
fn few_seeds_and_missing_samples_are_warned_of() {
    let warned =
        |r: &sweep::fss::CollapseResult, what: &str| r.warnings.iter().any(|w| w.contains(what));
    let mut spec = SyntheticSpec::new(1.0, 1.5);
    spec.n_seeds = 4;
    let r = analyse(&generate(&spec), &opts(20)).unwrap();
    assert!(warned(&r, "only 4 realizations"), "{:?}", r.warnings);
    spec.n_seeds = 8;
    let mut series = generate(&spec);
    let r = analyse(&series, &opts(20)).unwrap();
    assert!(
        !warned(&r, "realizations for some size"),
        "{:?}",
        r.warnings
    );
    assert!(!warned(&r, "NaN"), "{:?}", r.warnings);
    let last = series[3].realizations[0].len();
    for k in last - 10..last {
        series[3].realizations[1][k] = f64::NAN;
    }
    let r = analyse(&series, &opts(20)).unwrap();
    assert!(
        warned(&r, "missing (NaN) samples (L = 64: 1 of 8)"),
        "{:?}",
        r.warnings
    );
    // The advice (--t-max below the missing samples) silences it.
    let o = AnalysisOptions {
        collapse: CollapseOptions {
            t_max: Some(0.99 * series[3].time[last - 10]),
            ..Default::default()
        },
        ..opts(20)
    };
    let r = analyse(&series, &o).unwrap();
    assert!(!warned(&r, "NaN"), "{:?}", r.warnings);
}

#[test]
fn time_and_x_windows_restrict_the_data() {
    let series = generate(&SyntheticSpec::new(1.0, 1.5));
    let full = analyse(&series, &opts(0)).unwrap();
    let o = AnalysisOptions {
        collapse: CollapseOptions {
            window: sweep::fss::quality::XWindow {
                x_min: Some(0.1),
                x_max: Some(10.0),
            },
            t_min: Some(1.0),
            ..Default::default()
        },
        ..opts(0)
    };
    let r = analyse(&series, &o).unwrap();
    assert!(r.n_pairs < full.n_pairs);
    assert!(
        r.x_window.0 >= 0.1 * 0.999 && r.x_window.1 <= 10.0 * 1.001,
        "{:?}",
        r.x_window
    );
    assert!(
        (r.theta - 1.0).abs() < 0.05 && (r.z - 1.5).abs() < 0.1,
        "{r:#?}"
    );
}

#[test]
fn no_overlap_is_a_clear_error() {
    let series = generate(&SyntheticSpec::new(1.0, 1.5));
    let o = AnalysisOptions {
        collapse: CollapseOptions {
            window: sweep::fss::quality::XWindow {
                x_min: Some(1e30),
                x_max: Some(1e31),
            },
            ..Default::default()
        },
        ..opts(0)
    };
    let e = analyse(&series, &o).unwrap_err().to_string();
    assert!(e.contains("overlap") && e.contains("--x-min"), "{e}");
    // Where the window selects points, says so, and what to try (it said
    // "for no theta and z" of a window selected at one z only).
    assert!(
        e.contains("the points it selects at z = ") && e.contains("--fix-z"),
        "{e}"
    );
}

#[test]
fn a_single_realization_per_size_is_refused_with_a_reason() {
    let mut spec = SyntheticSpec::new(1.0, 1.5);
    spec.n_seeds = 1;
    let e = analyse(&generate(&spec), &opts(0)).unwrap_err().to_string();
    assert!(
        e.contains("usable samples") && e.contains("2 realizations"),
        "{e}"
    );
}

/// A t window past the data is named as such, with the data's time range
/// (it was told that a collapse needs realizations and stored errors).
#[test]
fn a_t_window_past_the_data_says_so() {
    let series = generate(&SyntheticSpec::new(1.0, 1.5));
    let last = series[0].time.last().copied().unwrap();
    let o = AnalysisOptions {
        collapse: CollapseOptions {
            t_min: Some(10.0 * last),
            ..Default::default()
        },
        ..opts(0)
    };
    let e = analyse(&series, &o).unwrap_err().to_string();
    assert!(
        e.contains("0 samples inside the t window") && e.contains("choose --t-min/--t-max"),
        "{e}"
    );
}
