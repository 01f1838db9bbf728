//! What the analysis commands say about data they cannot use: an elastic
//! blast whose fit window never reaches the BCK crossover, a scaled plot
//! every point of which has to be left out, a fit of an observable that is
//! not there or of a window after the last sample, a collapse whose z is
//! at the edge of its search range, points that do not store an observable
//! (beta = -1: no K); and the status table of an explosion.

mod common;

use common::sweep;
use std::path::Path;

/// Standard output of `sweep args`, which must succeed.
fn succeeds(args: &[&str]) -> String {
    let o = sweep().args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// Standard error of `sweep args`, which must fail.
fn fails(args: &[&str]) -> String {
    let o = sweep().args(args).output().unwrap();
    assert!(!o.status.success());
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Runs the manifest `json` (whose name is `name`) into `dir/out` and
/// returns its ensemble file.
fn ensemble(dir: &Path, name: &str, json: &str) -> std::path::PathBuf {
    let m = dir.join(format!("{name}.json"));
    std::fs::write(&m, json).unwrap();
    let out = dir.join("out");
    succeeds(&["run", m.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    out.join(format!("{name}.h5"))
}

/// A tiny 2D explosion ensemble: elastic and r = 0.5, lambda = 0.
fn explosion(dir: &Path) -> std::path::PathBuf {
    ensemble(
        dir,
        "ex",
        r#"{"name": "ex", "scene": "explosion", "L": 60, "r": [1.0, 0.5], "t_max": 200, "samples": 20, "t_first": 0.5, "seeds": 3}"#,
    )
}

/// Found with this ensemble: the elastic blast follows the early law
/// R^2 ~ K t over the whole window, so the fit slid to R0 ~ 10^15 and
/// t0 ~ 10^31, printed as results (and its legend made the figure fail).
#[test]
fn bck_says_when_r0_is_not_determined() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let out = succeeds(&["bck", file.to_str().unwrap(), "--window", "1:100"]);
    let elastic = out.lines().find(|l| l.contains("r = 1 ")).unwrap();
    assert!(elastic.contains("R0 not determined"), "{out}");
    // K of the early law: R^2 = 2 K t, R ~ 12 at t ~ 30 gives K ~ 2.
    let k: f64 = elastic.split("K = R0^(D/2+1) / t0 = ").nth(1).unwrap()[..6]
        .trim()
        .parse()
        .unwrap();
    assert!(k > 0.5 && k < 10.0, "K = {k}: {elastic}");
    let inelastic = out.lines().find(|l| l.contains("r = 0.5")).unwrap();
    assert!(inelastic.contains("R0 = "), "{out}");
}

#[test]
fn a_scaled_plot_with_nothing_left_says_why() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let err = fails(&[
        "plot",
        file.to_str().unwrap(),
        "--observable",
        "R",
        "--scale-x",
        "lambda^1.5",
    ]);
    assert!(err.contains("lambda = 0 cannot scale a log axis"), "{err}");
    // Not "no point has observable R; it has: {.., "R", ..}".
    assert!(
        err.contains("nothing to draw") && !err.contains("it has"),
        "{err}"
    );
}

/// The status table's name column fits the longest observable name
/// (`collisions_per_active_per_R` ran into its first value).
#[test]
fn status_columns_fit_the_longest_observable_name() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let out = succeeds(&["status", file.parent().unwrap().to_str().unwrap()]);
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("collisions_per_active_per_R"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains("collisions_per_active_per_R "), "{line}");
    // Like `run`, `status` takes the manifest and --out as well as the directory.
    let dir = file.parent().unwrap().to_str().unwrap();
    let manifest = tmp.path().join("ex.json");
    let by_manifest = succeeds(&["status", manifest.to_str().unwrap(), "--out", dir]);
    assert_eq!(by_manifest, out);
    let err = fails(&["status", dir, "--out", dir]);
    assert!(err.contains("--out goes with a manifest"), "{err}");
}

/// Found by a review: `plot --scale-x N^-1` left every point out ("N =
/// absent"), N being a point attribute rather than a manifest parameter,
/// while `collapse --size N` took it.
#[test]
fn plot_scales_by_n() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let o = sweep()
        .args([
            "plot",
            file.to_str().unwrap(),
            "--observable",
            "R",
            "--scale-x",
            "N^-1",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && !err.contains("left out"), "{err}");
}

/// Found by a review: with every point skipped (lambda = 0 cannot be a
/// size) `collapse` said "no point has the observable R".
#[test]
fn collapse_says_when_every_point_was_skipped() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let err = fails(&[
        "collapse",
        file.to_str().unwrap(),
        "--observable",
        "R",
        "--size",
        "lambda^-1",
    ]);
    assert!(
        err.contains("every point with \"R\" was skipped [size parameter: lambda]")
            && err.contains("lambda = 0 cannot be a size")
            && !err.contains("has the observable"),
        "{err}"
    );
}

/// Found by a review: `bck --observable T` of a cooling gas "fitted" and
/// printed t0 = 0, R0 = 0.001. The law is a growing radius; an observable
/// that falls over the window (here the blast's kinetic energy E) is refused.
#[test]
fn bck_refuses_an_observable_that_does_not_grow() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let err = fails(&[
        "bck",
        file.to_str().unwrap(),
        "--observable",
        "E",
        "--window",
        "1:100",
    ]);
    assert!(
        err.contains("describes a radius that grows, but E does not grow")
            && err.contains("--observable R"),
        "{err}"
    );
}

/// Found with a smooth free-cooling file (the same holds here): `fit --observable K` and a
/// window after the last sample both said "no point has observable ... with
/// at least 3 samples in t = ...", which hid whether the observable exists.
#[test]
fn fit_and_bck_say_why_nothing_could_be_fitted() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let file = file.to_str().unwrap();
    let missing = fails(&["fit", file, "--observable", "K", "--window", "1:100"]);
    assert!(
        missing.contains("no point has observable K; they have: ") && missing.contains("R, "),
        "{missing}"
    );
    let late = fails(&["fit", file, "--observable", "R", "--window", "500:1000"]);
    assert!(
        late.contains("R is sampled at t = 0.5..")
            && late.contains("; no point has 3 sample times in t = 500..1000"),
        "{late}"
    );
    let late = fails(&["bck", file, "--window", "500:1000"]);
    assert!(late.contains("R is sampled at t = 0.5.."), "{late}");
    let none = fails(&["bck", file, "--window", "1:100", "--point", "zzz"]);
    assert!(
        none.contains("no point of") && none.contains("zzz"),
        "{none}"
    );
}

/// Found with two small boxes cooled to t = 200, long before any
/// crossover: `collapse` printed "z 0.100 ± 0.017" like a result, and only
/// its last lines warned that 0.1 is the bottom of the search range.
#[test]
fn collapse_marks_an_exponent_at_the_edge_of_its_range() {
    let tmp = tempfile::tempdir().unwrap();
    let file = ensemble(
        tmp.path(),
        "fc",
        r#"{"name": "fc", "scene": "free_cooling", "dim": 2, "L": [20, 30], "phi": 0.2, "r": 0.8, "delta": 1e-4, "seeds": 4, "t_max": 200}"#,
    );
    let text = succeeds(&["collapse", file.to_str().unwrap()]);
    let z = text
        .lines()
        .find(|l| l.trim_start().starts_with("z "))
        .unwrap();
    assert!(z.contains("AT THE EDGE of the search range"), "{text}");
    assert!(
        text.contains("is at the edge of the search range [0.1, 6]"),
        "{text}"
    );
}

/// beta = -1 is the smooth limit (spins never change, K = K0): that point
/// stores no K, `check` warns before the run, and fit and plot, which
/// leave it out, say so with the point's note.
#[test]
fn fit_and_plot_say_which_points_store_no_k() {
    let tmp = tempfile::tempdir().unwrap();
    // (delta = 0: a second note, on its own line in the file.)
    let json = r#"{"name": "bm", "scene": "free_cooling", "dim": 2, "L": 30, "phi": 0.1, "r": 0.9,
        "delta": 0, "beta": [-1, 0], "t_max": 20, "samples": 10, "seeds": 2}"#;
    let m = tmp.path().join("bm.json");
    std::fs::write(&m, json).unwrap();
    let check = sweep()
        .args(["check", m.to_str().unwrap(), "--no-measure"])
        .output()
        .unwrap();
    let warned = String::from_utf8_lossy(&check.stderr).to_string();
    assert!(
        warned.contains("beta = -1") && warned.contains("stores no K"),
        "{warned}"
    );
    let file = ensemble(tmp.path(), "bm", json);
    let file = file.to_str().unwrap();
    let plots = tmp.path().join("plots");
    for args in [
        vec!["fit", file, "--observable", "K", "--window", "1:20"],
        vec![
            "plot",
            file,
            "--observable",
            "K",
            "--plot-dir",
            plots.to_str().unwrap(),
        ],
    ] {
        let o = sweep().args(&args).output().unwrap();
        assert!(o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        // On one line (the point's notes, one per line, are joined).
        assert!(
            err.lines()
                .any(|l| l.contains("K is not stored at 1 of 2 points")
                    && l.contains("beta = -1: rotation")
                    && l.ends_with(')')),
            "{args:?}: {err}"
        );
    }
    // T is stored at both: no note.
    let o = sweep()
        .args(["fit", file, "--window", "1:20"])
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("not stored"));
}

/// The figures of `sweep plot` under their names: found with a manifest
/// named `fc.r0.9`, whose plots of T and of collisions_per_particle both
/// became `fc.r0.{svg,png}` (the extension replaced everything after the
/// last dot), and with five snapshots at t = 0.012 .. 4, three of which
/// were written to `..._snapshot_p0_t0.png` (the time rounded to an integer).
#[test]
fn plots_of_a_dotted_name_and_every_snapshot_get_their_own_files() {
    let tmp = tempfile::tempdir().unwrap();
    let file = ensemble(
        tmp.path(),
        "snap.t",
        r#"{"name": "snap.t", "scene": "explosion", "dim": 2, "L": 60, "phi": 0.2, "r": 0.5, "delta": 1e-4, "t_max": 4, "samples": 20, "snapshots": 5, "seeds": 1}"#,
    );
    let dir = file.parent().unwrap();
    let f = file.to_str().unwrap();
    let mut printed = vec![];
    for obs in ["R", "Na"] {
        let out = succeeds(&["plot", f, "--observable", obs, "--snapshots"]);
        printed.extend(out.lines().map(String::from));
        for ext in ["svg", "png"] {
            let p = dir.join(format!("snap.t_{obs}.{ext}"));
            assert!(p.exists(), "{} missing: {out}", p.display());
        }
    }
    let figures: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
        .collect();
    let snapshots: Vec<_> = figures
        .iter()
        .filter(|n| n.contains("_snapshot_"))
        .collect();
    assert_eq!(snapshots.len(), 5, "{figures:?}");
    assert_eq!(figures.len(), 4 + 5, "{figures:?}");
    // Every printed path was written (twice: once per plot) and is distinct.
    let distinct: std::collections::BTreeSet<_> = printed.iter().collect();
    assert_eq!(distinct.len(), 4 + 5, "{printed:?}");
    assert!(printed.iter().all(|p| Path::new(p).exists()), "{printed:?}");
}

/// 3D snapshots are stored but not drawn: `--snapshots` says so instead of
/// writing nothing without a word.
#[test]
fn snapshots_of_3d_points_are_reported_not_dropped() {
    let tmp = tempfile::tempdir().unwrap();
    let file = ensemble(
        tmp.path(),
        "snap3",
        r#"{"name": "snap3", "scene": "explosion", "dim": 3, "L": 20, "phi": 0.2, "r": 0.5, "delta": 1e-4, "t_max": 2, "samples": 10, "snapshots": 3, "seeds": 1}"#,
    );
    // Three unless the front reached the boundary first.
    let stored = sweep::store::read_ensemble(&file).unwrap().points[0]
        .snapshots
        .len();
    assert!(stored > 0);
    let o = sweep()
        .args([
            "plot",
            file.to_str().unwrap(),
            "--observable",
            "R",
            "--snapshots",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("note: {stored} snapshot"))
            && err.contains(" of 3D points ")
            && err.contains(" not drawn (only 2D ones are)")
            && err.contains("/snapshots/"),
        "{err}"
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(!stdout.contains("_snapshot_"), "{stdout}");
}

/// `bck` writes its fit and its ratio under the whole file name: for
/// `e.x.h5` both were `e.{svg,png}`, the ratio overwriting the fit.
#[test]
fn bck_figures_of_a_dotted_name_are_distinct() {
    let tmp = tempfile::tempdir().unwrap();
    let file = ensemble(
        tmp.path(),
        "e.x",
        r#"{"name": "e.x", "scene": "explosion", "L": 60, "r": [1.0, 0.5], "t_max": 200, "samples": 20, "t_first": 0.5, "seeds": 3}"#,
    );
    succeeds(&["bck", file.to_str().unwrap(), "--window", "1:100"]);
    let dir = file.parent().unwrap();
    for name in ["e.x_R_bck", "e.x_R_bck_ratio"] {
        for ext in ["svg", "png"] {
            let p = dir.join(format!("{name}.{ext}"));
            assert!(p.exists(), "{} missing", p.display());
        }
    }
}

/// Standard output and standard error of `sweep args`, which must succeed.
fn succeeds_with_stderr(args: &[&str]) -> (String, String) {
    let o = sweep().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{args:?}: {err}");
    (String::from_utf8_lossy(&o.stdout).to_string(), err)
}

/// Overwrites `obs` of point `id` in `file`: every value of realization
/// `r` at sample `k` becomes `f(r, k, value)`, and the mean follows.
fn rewrite(file: &Path, id: &str, obs: &str, f: impl Fn(usize, usize, f64) -> f64) {
    // Without a lock: a `sweep` child another test spawns while this
    // process has an HDF5 file open inherits its descriptor (HDF5 does not
    // set close-on-exec), and with it the lock, until the child exits.
    let h = hdf5_metno::File::with_options()
        .with_fapl(|p| p.file_locking(false))
        .open_rw(file)
        .unwrap();
    let g = h.group(&format!("points/{id}/{obs}")).unwrap();
    let ds = g.dataset("realizations").unwrap();
    let (n_r, n_t) = (ds.shape()[0], ds.shape()[1]);
    let mut v: Vec<f64> = ds.read_raw().unwrap();
    for r in 0..n_r {
        for k in 0..n_t {
            v[r * n_t + k] = f(r, k, v[r * n_t + k]);
        }
    }
    ds.write_raw(&v).unwrap();
    let mean: Vec<f64> = (0..n_t)
        .map(|k| (0..n_r).map(|r| v[r * n_t + k]).sum::<f64>() / n_r as f64)
        .collect();
    g.dataset("mean").unwrap().write_raw(&mean).unwrap();
}

/// The explosion ensemble with an R that a log axis cannot take: at
/// r = 1, realization 0 negative from the fourth sample on and
/// realization 1 NaN at sample 10; at r = 0.5 every value negative (as
/// a2 and kurtosis of a gas at r > 0.7 are). Returns the file and the ids
/// of the two points.
fn explosion_with_bad_values(dir: &Path) -> (std::path::PathBuf, String, String) {
    let file = explosion(dir);
    let ens = sweep::store::read_ensemble(&file).unwrap();
    let id = |r: f64| {
        ens.points
            .iter()
            .find(|p| p.param_f64("r") == Some(r))
            .unwrap()
            .id
            .clone()
    };
    let (elastic, inelastic) = (id(1.0), id(0.5));
    rewrite(&file, &elastic, "R", |r, k, v| match (r, k) {
        (0, k) if k >= 3 => -v,
        (1, 10) => f64::NAN,
        _ => v,
    });
    rewrite(&file, &inelastic, "R", |_, _, v| -v.abs() - 1.0);
    (file, elastic, inelastic)
}

/// Sample times of point `id` in `file` inside `lo..=hi` (t > 0).
fn samples_in(file: &Path, id: &str, lo: f64, hi: f64) -> usize {
    let ens = sweep::store::read_ensemble(file).unwrap();
    let p = ens.points.iter().find(|p| p.id == id).unwrap();
    p.time
        .iter()
        .filter(|&&t| t > 0.0 && t >= lo && t <= hi)
        .count()
}

/// Found with a2 and kurtosis of a free-cooling gas at r = 0.9 (negative):
/// `fit` used the few positive samples and printed an exponent, dropped a
/// realization with fewer than three and the point with no positive value
/// without a word, printed the window's sample count as the one used, and
/// skipped injected NaN silently.
#[test]
fn fit_names_values_it_cannot_take_the_log_of() {
    let tmp = tempfile::tempdir().unwrap();
    let (file, elastic, inelastic) = explosion_with_bad_values(tmp.path());
    let f = file.to_str().unwrap();
    let args = ["fit", f, "--observable", "R", "--window", "1:200"];
    let (out, err) = succeeds_with_stderr(&args);
    let row = |id: &str| {
        out.lines()
            .find(|l| l.contains(id))
            .unwrap_or_else(|| panic!("{id} missing: {out}"))
            .to_string()
    };
    // r = 1: realization 0 keeps no positive sample in the window (its
    // first three are at t < 1), so 2 of 3 are fitted, one without the NaN.
    let e = row(&elastic);
    assert!(
        e.starts_with("! ")
            && e.contains("2 of 3 realizations")
            && e.contains(" values <= 0 or not finite left out"),
        "{e}"
    );
    let n_window = samples_in(&file, &elastic, 1.0, 200.0);
    assert!(
        e.contains(&format!(
            "{}-{n_window} of {n_window} samples",
            n_window - 1
        )),
        "{e}"
    );
    let i = row(&inelastic);
    assert!(
        i.starts_with("! ")
            && i.contains("not fitted: no realization has 3 positive, finite values of R in t = 1..200 (at most 0 of"),
        "{i}"
    );
    let warned = |id: &str| {
        err.lines()
            .find(|l| l.starts_with(&format!("warning: point {id} (r = ")))
            .unwrap_or_else(|| panic!("no warning for {id}: {err}"))
            .to_string()
    };
    let w = warned(&elastic);
    assert!(
        w.contains("values of R in t = 1..200 (2 of 3 realizations) are not positive and finite (")
            && w.contains(" negative, 1 NaN or infinite)")
            && w.contains(
                "1 of 3 realizations (seed 0) keeps fewer than 3 usable samples and is not fitted"
            )
            && w.contains("a log-log fit is not meaningful")
            && w.contains("--lin-y")
            && w.contains("never stores NaN"),
        "{w}"
    );
    let n_inelastic = samples_in(&file, &inelastic, 1.0, 200.0);
    let w = warned(&inelastic);
    assert!(
        w.contains(&format!(
            "{} of {} values",
            3 * n_inelastic,
            3 * n_inelastic
        )) && w.contains("(3 of 3 realizations)"),
        "{w}"
    );
    // --json: the same counts as fields, the skipped point on stderr.
    let (json, err) = succeeds_with_stderr(&[&args[..], &["--json"]].concat());
    let fits: serde_json::Value = serde_json::from_str(&json).unwrap();
    let fits = fits.as_array().unwrap();
    assert_eq!(fits.len(), 1, "{json}");
    let fit = &fits[0];
    assert_eq!(fit["realizations"], 2);
    assert_eq!(fit["realizations_total"], 3);
    assert_eq!(fit["samples"], n_window);
    assert_eq!(fit["samples_used_min"], n_window - 1);
    assert_eq!(fit["skipped_seeds"], serde_json::json!([0]));
    assert_eq!(fit["unusable"]["non_finite"], 1);
    assert_eq!(fit["unusable"]["realizations"], 2);
    assert!(fit["unusable"]["negative"].as_u64().unwrap() >= n_window as u64 - 3);
    assert_eq!(fit["warnings"].as_array().unwrap().len(), 1);
    assert!(
        err.contains(&format!(
            "note: point {inelastic} (r = 0.5) not fitted: no realization has 3"
        )),
        "{err}"
    );
}

/// Found with an elastic blast run to t = 800 beside one run to 5000:
/// `--window 500:5000` fitted it on its last 3 samples (0.2 decades) under
/// a header saying 500..5000, and `--window 900:5000` left it out of the
/// table without a note.
#[test]
fn fit_names_points_it_skips_and_the_window_it_used() {
    let tmp = tempfile::tempdir().unwrap();
    let file = ensemble(
        tmp.path(),
        "tw",
        r#"{"name": "tw", "scene": "explosion", "dim": 2, "L": 60, "phi": 0.2, "delta": 1e-4, "t_first": 0.5, "samples": 20, "seeds": 2,
            "points": [{"r": 1.0, "t_max": 20}, {"r": 0.5, "t_max": 200}]}"#,
    );
    let ens = sweep::store::read_ensemble(&file).unwrap();
    let short = &ens.points[0];
    let last = *short.time.last().unwrap();
    assert!(last <= 20.0, "{last}");
    let in_window = short.time.iter().filter(|&&t| t >= 10.0).count();
    let f = file.to_str().unwrap();
    let (out, err) = succeeds_with_stderr(&["fit", f, "--observable", "R", "--window", "10:200"]);
    let row = out.lines().find(|l| l.contains(&short.id)).unwrap();
    assert!(
        row.starts_with("! ") && row.contains(&format!("{in_window} samples; fitted on t = ")),
        "{row}"
    );
    let w = err
        .lines()
        .find(|l| l.starts_with(&format!("warning: point {}", short.id)))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        w.contains(&format!(
            "the fit of R rests on {in_window} samples spanning "
        )) && w.contains(" of the 1.30 asked (t = 10..200); the point is sampled at t = 0.5..")
            && w.ends_with("the exponent is poorly determined"),
        "{w}"
    );
    // The other point covers the window: no mark, no warning.
    let other = out.lines().find(|l| l.contains(&ens.points[1].id)).unwrap();
    assert!(
        other.starts_with("  ") && !other.contains("fitted on"),
        "{other}"
    );
    // A window after its last sample: listed as not fitted, with why.
    let (out, _) = succeeds_with_stderr(&["fit", f, "--observable", "R", "--window", "30:200"]);
    let row = out
        .lines()
        .find(|l| l.contains(&short.id))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        row.contains("not fitted: no sample in t = 30..200: it is sampled at t = 0.5.."),
        "{row}"
    );
    let (_, err) = succeeds_with_stderr(&[
        "fit",
        f,
        "--observable",
        "R",
        "--window",
        "30:200",
        "--json",
    ]);
    assert!(
        err.contains(&format!(
            "note: point {} (r = 1, t_max = 20) not fitted: no sample in t = 30..200",
            short.id
        )),
        "{err}"
    );
}

/// Found with kurtosis (negative at r = 0.9): the log-log figure showed 3
/// points of one curve, the other was in the legend with no data, and
/// nothing was said. The warning names the curves and how many samples
/// they lose; a figure a log axis could show nothing of is drawn linear.
#[test]
fn plot_names_curves_a_log_axis_cannot_show() {
    let tmp = tempfile::tempdir().unwrap();
    let (file, elastic, inelastic) = explosion_with_bad_values(tmp.path());
    let f = file.to_str().unwrap();
    let plots = tmp.path().join("plots");
    let dir = plots.to_str().unwrap();
    let (_, err) = succeeds_with_stderr(&["plot", f, "--observable", "R", "--plot-dir", dir]);
    let all = samples_in(&file, &inelastic, 0.0, f64::INFINITY);
    assert!(
        err.contains("warning: R is <= 0 at samples a logarithmic y axis cannot show, left out of the figure (")
            && err.contains(&format!("r = 0.5: all {all} samples < 0, no curve drawn"))
            && err.contains("draw it with --lin-y"),
        "{err}"
    );
    let svg = std::fs::read_to_string(plots.join("ex_R.svg")).unwrap();
    assert!(
        svg.contains("r = 0.5 (no value &gt; 0)") || svg.contains("r = 0.5 (no value > 0)"),
        "legend"
    );
    // --lin-y: nothing to say, and a figure of its own (it overwrote the
    // log-scale one; found by an audit).
    let (out, err) =
        succeeds_with_stderr(&["plot", f, "--observable", "R", "--plot-dir", dir, "--lin-y"]);
    assert!(!err.contains("<= 0"), "{err}");
    assert!(out.contains("ex_R_lin.svg"), "{out}");
    assert_eq!(
        std::fs::read_to_string(plots.join("ex_R.svg")).unwrap(),
        svg
    );
    // Nothing positive at all: a linear axis, with a note (it was an error).
    let (_, err) = succeeds_with_stderr(&[
        "plot",
        f,
        "--observable",
        "R",
        "--plot-dir",
        dir,
        "--point",
        &inelastic,
    ]);
    assert!(
        err.contains("note: R is <= 0 at every sample of every curve")
            && err.contains("the y axis is linear instead"),
        "{err}"
    );
    let svg = std::fs::read_to_string(plots.join("ex_R.svg")).unwrap();
    assert!(
        svg.contains("−"),
        "no negative tick label on the linear axis"
    );
    // --fit says what it could not fit, as `fit` does.
    let (_, err) = succeeds_with_stderr(&[
        "plot",
        f,
        "--observable",
        "R",
        "--plot-dir",
        dir,
        "--fit",
        "1:200",
    ]);
    assert!(
        err.contains(&format!("warning: --fit: point {elastic} (r = 1): "))
            && err.contains(&format!(
                "note: --fit: no fit drawn for point {inelastic} (r = 0.5): no realization has 3"
            )),
        "{err}"
    ); // Under a name of its own: the plain figure stays (a user audit found
       // it overwritten).
    assert!(plots.join("ex_R_fit.svg").exists() && plots.join("ex_R_fit.png").exists());
    assert_eq!(
        std::fs::read_to_string(plots.join("ex_R.svg")).unwrap(),
        svg,
        "the plain figure was overwritten"
    );
}

/// Found by a review: `plot` of a stored histogram said no point had it,
/// and `collapse` reported its [n_seeds, n_t, n_bins] shape as if the
/// file were malformed; `fit` already said what it is.
#[test]
fn plot_and_collapse_say_a_histogram_is_not_a_series() {
    let tmp = tempfile::tempdir().unwrap();
    let file = ensemble(
        tmp.path(),
        "ag",
        r#"{"name": "ag", "scene": "aggregation", "dim": 2, "L": [20, 28], "phi": 0.1, "t_max": 20, "samples": 8, "seeds": 2}"#,
    );
    let f = file.to_str().unwrap();
    let err = fails(&["plot", f, "--observable", "mass_distribution"]);
    assert!(err.contains("mass_distribution"), "{err}");
    assert!(err.contains("is a histogram per sample time"), "{err}");
    assert!(!err.contains("no point"), "{err}");
    let err = fails(&["collapse", f, "--observable", "mass_distribution"]);
    assert!(err.contains("is a histogram per sample time"), "{err}");
    assert!(!err.contains("has shape"), "{err}");
}

/// Found by a user audit: `plot --scale-x foo^1` left every point out
/// ("foo = absent cannot scale a log axis") and listed the observables as
/// a Rust set (`{"E", "Na", ...}`); `plot --point P` drew every point of
/// an ambiguous prefix, which `export --point` refuses.
#[test]
fn plot_names_unknown_parameters_observables_and_ambiguous_points_plainly() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let f = file.to_str().unwrap();
    let plots = tmp.path().join("plots");
    let p = plots.to_str().unwrap();
    let err = fails(&[
        "plot",
        f,
        "--plot-dir",
        p,
        "--observable",
        "R",
        "--scale-x",
        "foo^1",
    ]);
    assert!(
        err.contains("--scale-x foo^1: no point has a parameter foo; the points have: L, N, "),
        "{err}"
    );
    assert!(err.contains("lambda") && !err.contains("absent"), "{err}");
    let err = fails(&["plot", f, "--plot-dir", p, "--observable", "nope"]);
    let list = err
        .split("it has: ")
        .nth(1)
        .unwrap_or_else(|| panic!("{err}"));
    assert!(list.contains("R, ") && !list.contains(['{', '"']), "{err}");
    // The empty prefix matches both points.
    for cmd in ["plot", "export"] {
        let err = fails(&[cmd, f, "--point="]);
        assert!(
            err.contains("--point : the prefix is ambiguous, 2 points match: "),
            "{cmd}: {err}"
        );
    }
}

/// Found by a user audit: a missing file gave fit, plot and bck HDF5's own
/// message, twice over ("reading F: F: H5Fopen(): unable to open file:
/// unable to open file: name = ..."), where export said "no such file".
#[test]
fn every_reader_says_no_such_file_alike() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("none.h5");
    let m = missing.to_str().unwrap();
    let want = format!("Error: {m}: no such file (give an ensemble file DIR/<name>.h5)\n");
    for args in [
        vec!["fit", m, "--window", "1:10"],
        vec!["plot", m],
        vec!["bck", m, "--window", "1:10"],
        vec!["export", m],
        vec!["collapse", m],
    ] {
        let err = fails(&args);
        assert!(err.ends_with(&want), "{args:?}: {err}");
        assert!(
            !err.contains("H5F") && !err.contains("reading"),
            "{args:?}: {err}"
        );
    }
    let d = tmp.path().to_str().unwrap();
    let err = fails(&["plot", d]);
    assert!(
        err.contains(&format!(
            "{d}: is a directory (give an ensemble file DIR/<name>.h5)"
        )),
        "{err}"
    );
}

/// Found by a user audit: the advice for a histogram named `M_max`
/// (aggregation's) in a file whose moment is `cluster_M_max`.
#[test]
fn the_histogram_advice_names_the_series_the_file_stores() {
    let tmp = tempfile::tempdir().unwrap();
    let file = ensemble(
        tmp.path(),
        "cl",
        r#"{"name": "cl", "scene": "free_cooling", "dim": 2, "L": [16, 20], "phi": 0.2, "r": 0.9, "delta": 1e-4, "t_max": 5, "samples": 5, "seeds": 2, "clusters": true}"#,
    );
    let f = file.to_str().unwrap();
    let plots = tmp.path().join("plots");
    for cmd in ["plot", "collapse"] {
        let err = fails(&[
            cmd,
            f,
            "--observable",
            "cluster_mass_distribution",
            "--plot-dir",
            plots.to_str().unwrap(),
        ]);
        assert!(
            err.contains("is a histogram per sample time"),
            "{cmd}: {err}"
        );
        assert!(err.contains("`cluster_M_max`"), "{cmd}: {err}");
        assert!(
            !err.contains("`M_max`") && !err.contains("kurtosis"),
            "{cmd}: {err}"
        );
    }
}

/// `fit --point` fits one point (id or unique prefix), as `plot` and
/// `export` select it, and keeps its label among the file's points.
#[test]
fn fit_takes_one_point() {
    let tmp = tempfile::tempdir().unwrap();
    let file = explosion(tmp.path());
    let file = file.to_str().unwrap();
    let table_args = ["fit", file, "--observable", "R", "--window", "10:200"];
    let fit = [&table_args[..], &["--json"]].concat();
    let all: serde_json::Value = serde_json::from_str(&succeeds(&fit)).unwrap();
    assert_eq!(all.as_array().unwrap().len(), 2, "{all}");
    let second = &all[1];
    let id = second["point"].as_str().unwrap();
    let one: serde_json::Value =
        serde_json::from_str(&succeeds(&[&fit[..], &["--point", &id[..6]]].concat())).unwrap();
    assert_eq!(one.as_array().unwrap().len(), 1, "{one}");
    assert_eq!(one[0], *second);
    let table = succeeds(&[&table_args[..], &["--point", id]].concat());
    assert!(table.contains(id) && table.contains("r = 0.5"), "{table}");
    let none = fails(&[&fit[..], &["--point", "zzz"]].concat());
    assert!(
        none.contains("--point zzz: no point zzz in the file"),
        "{none}"
    );
}
