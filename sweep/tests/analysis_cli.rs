//! What the analysis commands say about data they cannot use: an elastic
//! blast whose fit window never reaches the BCK crossover, a scaled plot
//! every point of which has to be left out, a fit of an observable that is
//! not there or of a window after the last sample, a collapse whose z is
//! at the edge of its search range, points that do not store an observable
//! (beta = -1: no K); and the status table of an explosion.

use assert_cmd::Command;
use std::path::Path;

fn sweep() -> Command {
    Command::cargo_bin("sweep").unwrap()
}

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
    let json = r#"{"name": "bm", "scene": "free_cooling", "dim": 2, "L": 30, "phi": 0.1, "r": 0.9,
        "delta": 1e-4, "beta": [-1, 0], "t_max": 20, "samples": 10, "seeds": 2}"#;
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
        assert!(
            err.contains("K is not stored at 1 of 2 points") && err.contains("beta = -1: rotation"),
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
