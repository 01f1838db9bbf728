//! `sweep status`: whether the ensemble file holds every finished
//! realization (and the warning of the analysis commands when it does not),
//! and the observable of the `--target-error` estimate.

mod common;

use common::{s, sweep, write_manifest};
use std::fs;
use std::path::Path;

/// 6 tiny jobs (2 points x 3 seeds).
const TINY: &str = r#"{
  "name": "st", "scene": "free_cooling", "dim": 2, "L": 12, "phi": 0.15,
  "r": [0.9, 0.7], "delta": 1e-4, "t_max": 30, "samples": 12, "seeds": 3
}"#;

/// (stdout, stderr) of `sweep args`, which must succeed.
fn ok(args: &[&str]) -> (String, String) {
    let o = sweep().args(args).output().unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    );
    assert!(o.status.success(), "sweep {args:?} failed:\n{err}");
    (out, err)
}

fn status_json(out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["status", s(out), "--json"];
    args.extend_from_slice(extra);
    serde_json::from_str(&ok(&args).0).unwrap()
}

/// Found: after an assembled run, the same manifest with more seeds and
/// `--no-assemble` left status saying "ensemble file written" while the file
/// held the old realizations, and fit/plot read it without a word.
#[test]
fn stale_ensemble_file_is_reported_until_assembled() {
    let tmp = tempfile::tempdir().unwrap();
    let m3 = write_manifest(tmp.path(), "st.json", TINY);
    let out = tmp.path().join("out");
    let h5 = out.join("st.h5");
    ok(&["run", s(&m3), "--out", s(&out), "--jobs", "2"]);
    let (text, _) = ok(&["status", s(&out)]);
    assert!(
        text.contains("6/6 realizations done") && text.contains("ensemble file written"),
        "{text}"
    );
    let fit = ["fit", s(&h5), "--observable", "T", "--window", "1:30"];
    assert!(!ok(&fit).1.contains("out of date"));

    // More seeds, not assembled: 10 done, the file holds 6.
    let m5 = write_manifest(
        tmp.path(),
        "st5.json",
        &TINY.replace("\"seeds\": 3", "\"seeds\": 5"),
    );
    ok(&[
        "run",
        s(&m5),
        "--out",
        s(&out),
        "--jobs",
        "2",
        "--no-assemble",
    ]);
    let (text, _) = ok(&["status", s(&out)]);
    assert!(text.contains("10/10 realizations done"), "{text}");
    assert!(!text.contains("ensemble file written"), "{text}");
    assert!(
        text.contains(
            "ensemble file OUT OF DATE: it holds 6 realizations and lacks 4 finished ones"
        ),
        "{text}"
    );
    let v = status_json(&out, &[]);
    assert_eq!(v["ensemble_exists"], true);
    assert_eq!(v["ensemble_up_to_date"], false);
    assert_eq!(v["ensemble_realizations"], 6);
    assert_eq!(v["ensemble_missing"], 4);
    let cmd = v["ensemble_update"].as_str().unwrap().to_string();
    assert!(cmd.starts_with("sweep assemble "), "{cmd}");
    assert!(
        text.contains(&format!("update the ensemble file with `{cmd}`")),
        "{text}"
    );
    // The analysis commands warn (and still work).
    let (_, err) = ok(&fit);
    assert!(
        err.contains("is out of date: it holds 6 realizations, but 4 more have finished")
            && err.contains(&cmd),
        "{err}"
    );
    let (_, err) = ok(&["export", s(&h5), "--csv"]);
    assert!(err.contains("is out of date"), "{err}");

    // The command status gives brings it up to date.
    let words: Vec<&str> = cmd.split_whitespace().collect();
    assert_eq!(words[0], "sweep");
    ok(&words[1..]);
    let (text, _) = ok(&["status", s(&out)]);
    assert!(text.contains("ensemble file written"), "{text}");
    let v = status_json(&out, &[]);
    assert_eq!(v["ensemble_up_to_date"], true);
    assert_eq!(v["ensemble_realizations"], 10);
    assert_eq!(v["ensemble_missing"], 0);
    assert!(v["ensemble_update"].is_null());
    assert!(!ok(&fit).1.contains("out of date"));

    // A shard of a further extension: not everything is finished, so the
    // update is `sweep run` (`sweep assemble` would refuse).
    let m7 = write_manifest(
        tmp.path(),
        "st7.json",
        &TINY.replace("\"seeds\": 3", "\"seeds\": 7"),
    );
    ok(&["run", s(&m7), "--out", s(&out), "--shard", "1/2"]);
    let v = status_json(&out, &[]);
    assert_eq!(v["ensemble_up_to_date"], false);
    let cmd = v["ensemble_update"].as_str().unwrap();
    assert!(cmd.starts_with("sweep run "), "{cmd}");
    let (text, _) = ok(&["status", s(&out)]);
    assert!(
        text.contains("`sweep assemble` needs every job finished"),
        "{text}"
    );
}

/// Every job finished but no ensemble file (here `--no-assemble`; shards
/// likewise): status gives the `sweep assemble` command that writes it (an
/// audit found it said only "not yet written").
#[test]
fn a_missing_ensemble_file_of_finished_jobs_gets_its_command() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "st.json", TINY);
    let out = tmp.path().join("out");
    let run = ["run", s(&m), "--out", s(&out), "--jobs", "2"];
    ok(&[&run[..], &["--no-assemble"]].concat());
    let v = status_json(&out, &[]);
    assert_eq!(v["ensemble_exists"], false);
    let cmd = v["ensemble_update"].as_str().unwrap().to_string();
    assert!(cmd.starts_with("sweep assemble "), "{cmd}");
    let (text, _) = ok(&["status", s(&out)]);
    assert!(
        text.contains("not yet written") && text.contains(&format!("`{cmd}`")),
        "{text}"
    );
    let words: Vec<&str> = cmd.split_whitespace().collect();
    ok(&words[1..]);
    assert!(out.join("st.h5").is_file());
    assert!(status_json(&out, &[])["ensemble_update"].is_null());
}

/// `ceil(n (e_max / target)^2)` (at least 2) over the relative errors of
/// `obs` in a point of `status --json`.
fn expected_seeds(point: &serde_json::Value, obs: &str, target: f64) -> u64 {
    let n = point["finished"].as_f64().unwrap();
    let o = point["errors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["observable"] == obs)
        .unwrap_or_else(|| panic!("no {obs} in {point}"));
    let e = o["rel_err"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|te| te[1].as_f64())
        .fold(0.0, f64::max);
    (n * (e / target).powi(2)).ceil().max(2.0) as u64
}

/// Found: the estimate took the largest relative error of every observable,
/// so observables near zero (an explosion's kurtosis) asked for ~22 000
/// seeds where T needed a few dozen. Now it is one observable, T by default.
#[test]
fn target_error_is_for_one_observable() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "st.json", TINY);
    let out = tmp.path().join("out");
    ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);

    let v = status_json(&out, &["--target-error", "0.01"]);
    assert_eq!(v["target_observable"], "T");
    for p in v["points"].as_array().unwrap() {
        assert_eq!(p["seeds_needed"], expected_seeds(p, "T", 0.01), "{p}");
    }
    let (text, _) = ok(&["status", s(&out), "--target-error", "0.01"]);
    assert!(
        text.contains("target error 1.00% of T at every time shown"),
        "{text}"
    );
    assert!(text.contains("target 1.00% of T: about "), "{text}");

    let other = "collisions_per_particle";
    let v = status_json(&out, &["--target-error", "0.01", "--observable", other]);
    assert_eq!(v["target_observable"], other);
    for p in v["points"].as_array().unwrap() {
        assert_eq!(p["seeds_needed"], expected_seeds(p, other, 0.01), "{p}");
    }
    let (text, _) = ok(&[
        "status",
        s(&out),
        "--target-error",
        "0.01",
        "--observable",
        other,
    ]);
    assert!(
        text.contains(&format!("target 1.00% of {other}: about ")),
        "{text}"
    );
    // Without a target there is no target observable.
    assert!(status_json(&out, &[])["target_observable"].is_null());

    let o = sweep()
        .args([
            "status",
            s(&out),
            "--target-error",
            "0.01",
            "--observable",
            "Q",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("--observable Q: no finished realization of this sweep has it; they have: T"),
        "{err}"
    );
    let o = sweep()
        .args(["status", s(&out), "--observable", "T"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--target-error"));
}

/// Explosions store no T: the default is the radius R.
#[test]
fn target_error_of_an_explosion_is_for_r() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(
        tmp.path(),
        "ex.json",
        r#"{"name": "ex", "scene": "explosion", "L": 40, "r": 0.5, "t_max": 50, "samples": 10, "t_first": 0.5, "seeds": 3}"#,
    );
    let out = tmp.path().join("out");
    ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    let v = status_json(&out, &["--target-error", "0.05"]);
    assert_eq!(v["target_observable"], "R");
    let p = &v["points"][0];
    assert_eq!(p["seeds_needed"], expected_seeds(p, "R", 0.05), "{p}");
}

/// Found by a review: a point whose every job had failed (inelastic
/// collapse at delta = 0) was counted as "not started".
#[test]
fn a_point_whose_jobs_failed_is_not_called_not_started() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(
        tmp.path(),
        "sf.json",
        r#"{"name": "sf", "scene": "free_cooling", "dim": 2, "L": 20, "t_max": 200, "samples": 10,
            "seeds": 2, "points": [{"r": 0.9, "delta": 1e-4, "phi": 0.15},
                                   {"r": 0.1, "delta": 0, "phi": 0.3}]}"#,
    );
    let out = tmp.path().join("out");
    let run = sweep()
        .args(["run", s(&m), "--out", s(&out)])
        .output()
        .unwrap();
    assert!(!run.status.success(), "the collapsing point fails");
    let (text, _) = ok(&["status", s(&out)]);
    assert!(
        text.contains("2 failed")
            && text.contains("(+ 1 point with no finished realization, 1 of them with failed jobs")
            && !text.contains("not started"),
        "{text}"
    );
}

/// `sweep status MANIFEST --out DIR` plans the given manifest against DIR
/// (until session 13 it planned DIR's copy of the last run's manifest: an
/// extension to 80 jobs showed "36/36 done", found by a review): an
/// extension shows what is done of it, a manifest `run` would refuse says
/// so, and one whose directory does not exist yet shows nothing done.
#[test]
fn status_of_a_given_manifest_plans_that_manifest() {
    let tmp = tempfile::tempdir().unwrap();
    let m3 = write_manifest(tmp.path(), "st.json", TINY);
    let out = tmp.path().join("out");
    ok(&["run", s(&m3), "--out", s(&out), "--jobs", "2"]);
    let m5 = write_manifest(
        tmp.path(),
        "st5.json",
        &TINY.replace("\"seeds\": 3", "\"seeds\": 5"),
    );
    let (text, _) = ok(&["status", s(&m5), "--out", s(&out)]);
    assert!(text.contains("6/10 realizations done, 4 left"), "{text}");
    assert!(!text.contains("would refuse"), "{text}");
    let (text, _) = ok(&["status", s(&out)]);
    assert!(text.contains("6/6 realizations done"), "{text}");
    let m2 = write_manifest(
        tmp.path(),
        "st2.json",
        &TINY.replace("\"seeds\": 3", "\"seeds\": 2"),
    );
    let (text, _) = ok(&["status", s(&m2), "--out", s(&out)]);
    assert!(
        text.contains("4/4 realizations done")
            && text.contains("`sweep run` would refuse this manifest here")
            && text.contains("finished seeds are not in the manifest's seeds"),
        "{text}"
    );
    let (text, _) = ok(&["status", s(&m5), "--out", s(&tmp.path().join("nowhere"))]);
    assert!(text.contains("0/10 realizations done"), "{text}");
    // A point not started yet is costed by the work estimate, scaled to the
    // finished jobs' time (it said "cost unknown").
    let m_more = write_manifest(
        tmp.path(),
        "st_more.json",
        &TINY.replace("[0.9, 0.7]", "[0.9, 0.7, 0.5]"),
    );
    let (text, _) = ok(&["status", s(&m_more), "--out", s(&out)]);
    assert!(
        text.contains("6/9 realizations done")
            && text.contains("(+ 1 point with no finished realization, about ")
            && text.contains("more by the work estimate of `sweep check`"),
        "{text}"
    );
    let (text, _) = ok(&[
        "status",
        s(&m_more),
        "--out",
        s(&tmp.path().join("nowhere")),
    ]);
    // Nothing finished anywhere: not "about 0 s left (+ ..., cost unknown)".
    assert!(
        text.contains("job time left unknown until a realization finishes")
            && !text.contains("about 0 s"),
        "{text}"
    );
    // `status DIR` of a directory without sweep.json whose ensemble file
    // holds a realization without its job file: run would refuse, and
    // status says so (a review found it silent).
    let bare = tmp.path().join("bare");
    fs::create_dir_all(bare.join("jobs")).unwrap();
    for f in ["st.h5", "manifest.json"] {
        fs::copy(out.join(f), bare.join(f)).unwrap();
    }
    let jobs: Vec<_> = fs::read_dir(out.join("jobs"))
        .unwrap()
        .map(|f| f.unwrap().path())
        .collect();
    for f in &jobs[1..] {
        fs::copy(f, bare.join("jobs").join(f.file_name().unwrap())).unwrap();
    }
    let (text, _) = ok(&["status", s(&bare)]);
    assert!(
        text.contains("`sweep run` would refuse this manifest here")
            && text.contains("1 of the 6 realizations it holds is not"),
        "{text}"
    );
}

/// Found by a user audit: with an edited manifest (r changed) `status` said
/// "ensemble file written" of a file holding none of its realizations, and
/// nothing said that a run was using the directory.
#[test]
fn status_says_whose_realizations_the_file_holds_and_who_uses_the_directory() {
    use fs2::FileExt;
    use std::io::Write;
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "st.json", TINY);
    let out = tmp.path().join("out");
    ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    let edited = write_manifest(
        tmp.path(),
        "st_r.json",
        &TINY.replace("[0.9, 0.7]", "[0.9, 0.6]"),
    );
    let (text, _) = ok(&["status", s(&edited), "--out", s(&out)]);
    assert!(
        text.contains(
            "ensemble file written, holding 6 realizations, 3 of them not jobs of this manifest"
        ),
        "{text}"
    );
    let json = status_json(&out, &[]);
    assert_eq!(json["ensemble_of_manifest"], 6, "{json}");
    assert_eq!(json["in_use_by"], serde_json::json!([]), "{json}");
    // A process holding the directory's lock, as a run does.
    let mut lock = fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(out.join(".lock"))
        .unwrap();
    lock.try_lock_exclusive().unwrap();
    lock.set_len(0).unwrap();
    writeln!(lock, "`sweep run st.json`, pid 1 on test, since now").unwrap();
    let (text, _) = ok(&["status", s(&out)]);
    assert!(
        text.contains("in use now by `sweep run st.json`, pid 1 on test, since now"),
        "{text}"
    );
    lock.unlock().unwrap();
    let (text, _) = ok(&["status", s(&out)]);
    assert!(!text.contains("in use now"), "{text}");
}
