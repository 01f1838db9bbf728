//! The `collapse` command end to end on ensemble files: plots written,
//! JSON with the required keys, mixed parameter groups refused with a
//! message naming the parameters, `--group-by` splitting them.

mod common;

use std::path::PathBuf;

use common::tmp;
use sweep::fss::cli::{execute, render_json, render_text, CollapseArgs};
use sweep::fss::reader::write_file;
use sweep::fss::synthetic::{generate, SyntheticSpec};

fn ensemble(path: &std::path::Path, theta: f64, z: f64, r0: &str, seed: u64) {
    let mut spec = SyntheticSpec::new(theta, z);
    spec.seed = seed;
    spec.n_seeds = 16;
    spec.params.insert("scene".into(), "free_cooling".into());
    spec.params.insert("r0".into(), r0.into());
    spec.params.insert("phi".into(), "0.1".into());
    let points: Vec<_> = generate(&spec)
        .into_iter()
        .map(|s| (format!("r0={r0},L={}", s.l), s))
        .collect();
    write_file(path, "T", &points).unwrap();
}

#[test]
fn collapse_writes_plots_and_json() {
    let scratch = tmp("one");
    let dir = scratch.path();
    let file = dir.join("cooling.h5");
    ensemble(&file, 1.0, 1.5, "0.9", 3);
    let mut args = CollapseArgs::new(vec![file.clone()]);
    args.n_bootstrap = 40;
    args.json = true;
    let reports = execute(&args).unwrap();
    assert_eq!(reports.len(), 1);
    let r = &reports[0];
    assert_eq!(
        r.plots.len(),
        6,
        "raw, collapse and quality profile, SVG and PNG each"
    );
    for p in &r.plots {
        let meta = std::fs::metadata(p).unwrap();
        assert!(meta.len() > 1000, "{p:?} is too small");
        assert_eq!(p.parent().unwrap(), dir, "plots go next to the input");
    }
    assert!(r
        .plots
        .iter()
        .any(|p| p.to_string_lossy().ends_with("cooling_T_collapse.png")));
    assert!(r
        .plots
        .iter()
        .any(|p| p.to_string_lossy().ends_with("cooling_T_raw.svg")));
    assert!(r
        .plots
        .iter()
        .any(|p| p.to_string_lossy().ends_with("cooling_T_quality.png")));
    let json: serde_json::Value = serde_json::from_str(&render_json(&reports).unwrap()).unwrap();
    for key in ["theta", "theta_err", "z", "z_err", "quality", "n_bootstrap"] {
        assert!(json[key].is_number(), "{key} missing in {json}");
    }
    assert_eq!(json["n_bootstrap"], 40);
    assert_eq!(json["params"]["r0"], "0.9");
    assert!((json["theta"].as_f64().unwrap() - 1.0).abs() < 0.05);
    let text = render_text(&reports);
    assert!(
        text.contains("theta") && text.contains("±") && text.contains("quality S"),
        "{text}"
    );
    // The times used are said (only x ranges were, session 14's audit).
    assert!(text.contains("times used           all"), "{text}");
    args.t_min = Some(2.5);
    let text = render_text(&execute(&args).unwrap());
    assert!(text.contains("times used           t >= 2.5"), "{text}");
}

#[test]
fn plot_dir_is_honoured() {
    let scratch = tmp("pd");
    let dir = scratch.path();
    let file = dir.join("e.h5");
    ensemble(&file, 0.9, 1.5, "0.9", 4);
    let mut args = CollapseArgs::new(vec![file]);
    args.n_bootstrap = 0;
    args.plot_dir = Some(dir.join("figs"));
    let r = execute(&args).unwrap();
    assert!(r[0]
        .plots
        .iter()
        .all(|p| p.starts_with(dir.join("figs")) && p.exists()));
}

#[test]
fn mixed_groups_are_refused_and_group_by_splits_them() {
    let scratch = tmp("mixed");
    let dir = scratch.path();
    let a = dir.join("a.h5");
    let b = dir.join("b.h5");
    ensemble(&a, 1.0, 1.5, "0.9", 5);
    ensemble(&b, 0.8, 1.5, "0.8", 6);
    let mut args = CollapseArgs::new(vec![a, b]);
    args.n_bootstrap = 20;
    args.no_plots = true;
    let e = format!("{:#}", execute(&args).unwrap_err());
    assert!(e.contains("r0 (0.8, 0.9)"), "{e}");
    assert!(e.contains("--group-by r0"), "{e}");

    args.group_by = vec!["r0".into()];
    let reports = execute(&args).unwrap();
    assert_eq!(reports.len(), 2);
    assert_eq!(reports[0].group["r0"], "0.8");
    assert!(
        (reports[0].result.theta - 0.8).abs() < 0.05,
        "{:?}",
        reports[0].result
    );
    assert!(
        (reports[1].result.theta - 1.0).abs() < 0.05,
        "{:?}",
        reports[1].result
    );
    let json: serde_json::Value = serde_json::from_str(&render_json(&reports).unwrap()).unwrap();
    assert_eq!(json.as_array().unwrap().len(), 2);
}

#[test]
fn bad_arguments_are_refused_before_reading() {
    let mut args = CollapseArgs::new(vec![PathBuf::from("/nonexistent.h5")]);
    args.x_min = Some(10.0);
    args.x_max = Some(1.0);
    let e = execute(&args).unwrap_err().to_string();
    assert!(e.contains("--x-min"), "{e}");
    args.x_max = None;
    let e = execute(&args).unwrap_err().to_string();
    assert!(e.contains("/nonexistent.h5"), "{e}");
}

#[test]
fn clap_parses_the_documented_flags() {
    use clap::Parser;
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: CollapseArgs,
    }
    let cli = Cli::try_parse_from([
        "collapse",
        "a.h5",
        "b.h5",
        "--observable",
        "K",
        "--t-min",
        "1",
        "--x-max",
        "30",
        "--fix-theta",
        "1",
        "--group-by",
        "r0,phi",
        "--json",
        "--n-bootstrap",
        "50",
        "--seed",
        "9",
        "--z-range",
        "0.5,3",
    ])
    .unwrap();
    let a = cli.args;
    assert_eq!(a.files.len(), 2);
    assert_eq!(a.observable, "K");
    assert_eq!(a.group_by, ["r0", "phi"]);
    assert_eq!(a.fix_theta, Some(1.0));
    assert_eq!(a.z_range, [0.5, 3.0]);
    assert!(a.json);
    let o = a.options().unwrap();
    assert_eq!(o.n_bootstrap, 50);
    assert_eq!(o.collapse.z_range, (0.5, 3.0));
    let d = Cli::try_parse_from(["collapse", "a.h5"]).unwrap().args;
    assert_eq!(d, CollapseArgs::new(vec!["a.h5".into()]));
}

/// `--size lambda^-1`: the same synthetic ensemble with its sizes written as
/// lambda = 1/L (and one constant L, as an explosion campaign has) collapses
/// to the same exponents; a lambda = 0 point cannot be a size and is skipped.
#[test]
fn another_parameter_can_play_the_size() {
    let scratch = tmp("lambda");
    let dir = scratch.path();
    let file = dir.join("blast.h5");
    let mut spec = SyntheticSpec::new(-0.5, 1.5);
    spec.n_seeds = 16;
    spec.seed = 5;
    let mut series = generate(&spec);
    let mut zero = series[0].clone();
    zero.params.insert("lambda".into(), "0".into());
    for s in series.iter_mut() {
        s.params.insert("lambda".into(), format!("{}", 1.0 / s.l));
        s.params.insert("L".into(), "400".into());
        // A parameter that differs with lambda, as t_max does in a campaign.
        s.params.insert("t_max".into(), format!("{}", s.l));
    }
    zero.params.insert("L".into(), "400".into());
    series.push(zero);
    let points: Vec<_> = series
        .into_iter()
        .enumerate()
        .map(|(k, s)| (format!("p{k}"), s))
        .collect();
    write_file(&file, "R", &points).unwrap();
    let mut args = CollapseArgs::new(vec![file.clone()]);
    args.observable = "R".into();
    args.size = sweep::fss::data::SizeParam::parse("lambda^-1").unwrap();
    args.ignore = vec!["t_max".into()];
    args.n_bootstrap = 20;
    let reports = execute(&args).unwrap();
    let r = &reports[0].result;
    assert_eq!(r.sizes.len(), 4, "{:?}", r.sizes);
    assert!(
        reports[0].skipped.iter().any(|s| s.contains("lambda = 0")),
        "{:?}",
        reports[0].skipped
    );
    assert!((r.theta + 0.5).abs() < 0.05, "theta = {}", r.theta);
    assert!((r.z - 1.5).abs() < 0.1, "z = {}", r.z);
    assert_eq!(reports[0].size, "lambda^-1");
    let text = render_text(&reports);
    assert!(text.contains("lambda^-1 = "), "{text}");
    // The scaling variable is named with the size parameter (it said L).
    assert!(text.contains("x = t / (lambda^-1)^z"), "{text}");
    assert!(sweep::fss::data::SizeParam::parse("lambda^0").is_err());
    assert!(sweep::fss::data::SizeParam::parse("^2").is_err());
    assert_eq!(
        sweep::fss::data::SizeParam::parse("L").unwrap(),
        Default::default()
    );
    // One usable size is refused, naming the size parameter and what was
    // skipped (before: "got 1 (L = 0.5)" for --size lambda).
    let one = dir.join("one.h5");
    let mut spec = SyntheticSpec::new(-0.5, 1.5);
    spec.n_seeds = 4;
    let mut series = generate(&spec);
    series.truncate(1);
    series[0].params.insert("lambda".into(), "0.5".into());
    let mut zero = series[0].clone();
    zero.params.insert("lambda".into(), "0".into());
    series.push(zero);
    let points: Vec<_> = series
        .into_iter()
        .enumerate()
        .map(|(k, s)| (format!("q{k}"), s))
        .collect();
    write_file(&one, "R", &points).unwrap();
    let mut args = CollapseArgs::new(vec![one]);
    args.observable = "R".into();
    args.size = sweep::fss::data::SizeParam::parse("lambda").unwrap();
    let err = format!("{:#}", execute(&args).unwrap_err());
    assert!(
        err.contains("at least 2 system sizes, got 1 (one size only: 0.5)")
            && err.contains("[size parameter: lambda]")
            && err.contains("skipped:")
            && err.contains("lambda = 0"),
        "{err}"
    );
}

/// Found with `--group-by r` on a file with r = 0.6 and 0.9: the six plots
/// of each group were all written to `res_T_r=0.{svg,png}` (the extension
/// replaced everything after the last dot), each overwriting the last.
#[test]
fn group_by_values_and_file_names_with_dots_keep_every_plot() {
    let scratch = tmp("dots");
    let dir = scratch.path();
    let a = dir.join("fc.r0.9.h5");
    let b = dir.join("fc.r0.8.h5");
    ensemble(&a, 1.0, 1.5, "0.9", 7);
    ensemble(&b, 0.8, 1.5, "0.8", 8);
    let mut args = CollapseArgs::new(vec![a, b]);
    args.n_bootstrap = 0;
    args.group_by = vec!["r0".into()];
    let reports = execute(&args).unwrap();
    assert_eq!(reports.len(), 2);
    let plots: Vec<&PathBuf> = reports.iter().flat_map(|r| &r.plots).collect();
    let distinct: std::collections::BTreeSet<_> = plots.iter().collect();
    assert_eq!(distinct.len(), 12, "{plots:?}");
    for r0 in ["0.8", "0.9"] {
        for kind in ["raw", "collapse", "quality"] {
            for ext in ["svg", "png"] {
                let p = dir.join(format!("fc.r0.9_T_r0={r0}_{kind}.{ext}"));
                assert!(p.exists(), "{} missing; written: {plots:?}", p.display());
                assert!(
                    plots.contains(&&p),
                    "{} not reported: {plots:?}",
                    p.display()
                );
            }
        }
    }
}

/// A user audit: a collapse of R labelled its direct fit `T ~ t^-theta`.
#[test]
fn the_direct_fit_names_the_observable_collapsed() {
    let scratch = tmp("direct_label");
    let file = scratch.path().join("blast.h5");
    let mut spec = SyntheticSpec::new(-0.5, 1.5);
    spec.n_seeds = 4;
    let points: Vec<_> = generate(&spec)
        .into_iter()
        .map(|s| (format!("L={}", s.l), s))
        .collect();
    write_file(&file, "R", &points).unwrap();
    let mut args = CollapseArgs::new(vec![file]);
    args.observable = "R".into();
    args.n_bootstrap = 0;
    args.no_plots = true;
    let text = render_text(&execute(&args).unwrap());
    let line = text
        .lines()
        .find(|l| l.contains("theta, direct fit"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(line.contains("R ~ t^-theta, x in ["), "{line}");
    assert!(!text.contains("T ~"), "{text}");
}

/// A user audit: `--group-by foo` ran, labelling its one group
/// `[foo=<absent>]`, and `--ignore foo` was accepted silently; both name
/// the option, the name and the parameters the points have.
#[test]
fn group_by_and_ignore_refuse_a_parameter_no_point_has() {
    let scratch = tmp("unknown_param");
    let file = scratch.path().join("cooling.h5");
    ensemble(&file, 1.0, 1.5, "0.9", 5);
    let mut args = CollapseArgs::new(vec![file]);
    args.n_bootstrap = 0;
    args.no_plots = true;
    args.group_by = vec!["foo".into()];
    let err = format!("{:#}", execute(&args).unwrap_err());
    assert!(
        err.starts_with("--group-by foo: no point has a parameter foo; the points have: L, "),
        "{err}"
    );
    assert!(err.contains("r0") && err.contains("phi"), "{err}");
    args.group_by = vec!["r0".into()];
    args.ignore = vec!["phi".into(), "bar".into()];
    let err = format!("{:#}", execute(&args).unwrap_err());
    assert!(
        err.starts_with("--ignore bar: no point has a parameter bar"),
        "{err}"
    );
    // Known names still work.
    args.ignore = vec!["phi".into()];
    assert_eq!(execute(&args).unwrap().len(), 1);
}

/// `--min-size` / `--max-size` collapse a chosen range of sizes (to see
/// whether the exponents drift as the smallest boxes go), list the sizes
/// left out, keep the plots of all sizes, and refuse a range with no size.
#[test]
fn a_range_of_sizes_can_be_chosen() {
    let scratch = tmp("sizes");
    let dir = scratch.path();
    let file = dir.join("s.h5");
    ensemble(&file, 1.0, 1.5, "0.9", 7);
    let mut args = CollapseArgs::new(vec![file]);
    args.n_bootstrap = 0;
    args.min_size = Some(16.0);
    let r = execute(&args).unwrap();
    let text = render_text(&r);
    assert!(text.contains("L = 16, 32, 64"), "{text}");
    assert_eq!(r[0].skipped.len(), 1, "{:?}", r[0].skipped);
    assert!(
        r[0].skipped[0].contains("L = 8, below --min-size 16"),
        "{:?}",
        r[0].skipped
    );
    assert!(
        r[0].plots
            .iter()
            .all(|p| p.to_string_lossy().contains("s_T_Lmin=16_")),
        "{:?}",
        r[0].plots
    );
    assert!(
        (r[0].result.theta - 1.0).abs() < 0.05,
        "{}",
        r[0].result.theta
    );

    args.max_size = Some(32.0);
    let r = execute(&args).unwrap();
    assert!(
        render_text(&r).contains("L = 16, 32 "),
        "{}",
        render_text(&r)
    );
    assert_eq!(r[0].skipped.len(), 2, "{:?}", r[0].skipped);

    args.min_size = Some(100.0);
    args.max_size = None;
    let e = format!("{:#}", execute(&args).unwrap_err());
    assert!(
        e.contains("--min-size 100 leaves no size to collapse") && e.contains("L = 8, 16, 32, 64"),
        "{e}"
    );
    args.max_size = Some(50.0);
    let e = execute(&args).unwrap_err().to_string();
    assert!(
        e.contains("--min-size = 100 must not be above --max-size = 50"),
        "{e}"
    );
}

/// A negative lower bound of `--theta-range` (the documented `LO,HI`) is
/// parsed, and negative values of the positive options reach the checks
/// that name them: clap took `-3,5` and `-5` for unknown flags.
#[test]
fn negative_values_are_parsed_and_named() {
    use clap::Parser;
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: CollapseArgs,
    }
    let parse = |extra: &[&str]| {
        let mut argv = vec!["collapse", "a.h5"];
        argv.extend_from_slice(extra);
        Cli::try_parse_from(argv).map(|c| c.args)
    };
    let a = parse(&["--theta-range", "-3,5"]).unwrap();
    assert_eq!(a.theta_range, [-3.0, 5.0]);
    for (flag, name) in [
        ("--t-min", "--t-min = -5"),
        ("--t-max", "--t-max = -5"),
        ("--x-min", "--x-min = -5"),
        ("--x-max", "--x-max = -5"),
        ("--fix-z", "--fix-z = -5"),
        ("--min-size", "--min-size = -5"),
        ("--max-size", "--max-size = -5"),
        ("--pl-x-max", "--pl-x-max = -5"),
        ("--late-x-min", "--late-x-min = -5"),
    ] {
        let a = parse(&[flag, "-5"]).unwrap_or_else(|e| panic!("{flag}: {e}"));
        let e = a.options().unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("positive"), "{flag}: {e}");
    }
    let a = parse(&["--z-range", "-1,2"]).unwrap();
    let e = a.options().unwrap_err().to_string();
    assert!(e.contains("--z-range must be positive"), "{e}");
}
