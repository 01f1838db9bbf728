//! The batch runner driven through the real binary: determinism for any
//! `--jobs` and for shards, kill -9 at random moments then resume, resume
//! skips and verifies finished jobs, extension by seeds, refusal of a
//! changed manifest and of a concurrent run, and h5py reading the layout.
//!
//! Data comparisons skip exactly what `store::VOLATILE` names (the
//! `/provenance` group and `wall_seconds`); everything else must agree
//! bitwise (compared through the `{:?}` form of f64, which round-trips).

mod common;

use common::{copy_jobs, run_ok, s, sweep, write_manifest};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};
use sweep::store::{read_ensemble, Ensemble, JobRecord};

/// 20 tiny jobs (4 points x 5 seeds).
const TINY: &str = r#"{
  "name": "tiny", "scene": "free_cooling", "dim": 2, "L": [12, 16], "phi": 0.15,
  "r": [0.9, 0.7], "delta": 1e-4, "t_max": 30, "samples": 12, "seeds": 5
}"#;

/// Jobs of a few tenths of a second each, so a run can be killed midway.
const MEDIUM: &str = r#"{
  "name": "medium", "scene": "free_cooling", "dim": 2, "L": [60, 70], "phi": 0.2,
  "r": 0.8, "delta": 1e-4, "t_max": 3000, "samples": 20, "seeds": 12
}"#;

/// The ensemble with volatile fields blanked, as comparable text.
fn data(path: &Path) -> String {
    let mut e: Ensemble = read_ensemble(path).unwrap_or_else(|err| panic!("{err}"));
    e.provenance.clear();
    for p in &mut e.points {
        p.wall_seconds.clear();
    }
    assert!(!e.points.is_empty());
    format!("{e:?}")
}

#[test]
fn jobs_1_jobs_2_and_shards_give_identical_data() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "tiny.json", TINY);
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    run_ok(&["run", s(&m), "--out", s(&a), "--jobs", "1"]);
    run_ok(&["run", s(&m), "--out", s(&b), "--jobs", "2"]);
    let da = data(&a.join("tiny.h5"));
    assert_eq!(da, data(&b.join("tiny.h5")), "--jobs 1 and --jobs 2 differ");

    for i in 1..=3 {
        let err = run_ok(&[
            "run",
            s(&m),
            "--out",
            s(&c),
            "--jobs",
            "1",
            "--shard",
            &format!("{i}/3"),
        ]);
        assert!(err.contains("(shard"), "{err}");
        assert!(
            !c.join("tiny.h5").exists(),
            "a shard wrote the ensemble file"
        );
    }
    run_ok(&["assemble", s(&m), "--out", s(&c)]);
    assert_eq!(
        da,
        data(&c.join("tiny.h5")),
        "sharded run + assemble differs"
    );
    assert_eq!(fs::read_dir(c.join("jobs")).unwrap().count(), 20);

    // Export views of the same file.
    let o = sweep()
        .args(["export", s(&a.join("tiny.h5")), "--csv"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let csv = String::from_utf8(o.stdout).unwrap();
    assert!(
        csv.starts_with("point,L,clusters,delta,dim,"),
        "{}",
        &csv[..80]
    );
    // 4 points x 2 observables x 13 times + header
    assert_eq!(csv.lines().count(), 1 + 4 * 2 * 13);
    let o = sweep()
        .args(["export", s(&a.join("tiny.h5")), "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["points"].as_array().unwrap().len(), 4);
    // The manifest as run, with its hash (an audit found the text missing).
    let text = v["manifest"].as_str().unwrap();
    assert!(text.contains("\"name\""), "{text}");
    assert_eq!(v["manifest_sha256"].as_str().unwrap().len(), 64);
    assert_eq!(
        v["points"][0]["observables"]["T"]["realizations"]
            .as_array()
            .unwrap()
            .len(),
        5
    );
    // Numbers of the provenance are JSON numbers (they were strings).
    assert!(
        v["provenance"]["cpu_seconds"]
            .as_f64()
            .is_some_and(|x| x > 0.0),
        "{}",
        v["provenance"]
    );
    assert_eq!(
        v["provenance"]["resumed_jobs"].as_u64(),
        Some(0),
        "{}",
        v["provenance"]
    );
    assert!(v["provenance"]["host"].is_string());
}

#[test]
fn resume_skips_verifies_and_extends() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "tiny.json", TINY);
    let out = tmp.path().join("out");
    run_ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    let h5 = out.join("tiny.h5");
    let reference = data(&h5);
    let jobs = out.join("jobs");
    let mut files: Vec<PathBuf> = fs::read_dir(&jobs)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    assert_eq!(files.len(), 20);
    let mtime = |p: &Path| fs::metadata(p).unwrap().modified().unwrap();
    let before: Vec<_> = files.iter().map(|p| mtime(p)).collect();

    // The summary reports the time outside the engine (not timed here).
    let first = run_ok(&[
        "run",
        s(&m),
        "--out",
        s(&tmp.path().join("again")),
        "--jobs",
        "2",
    ]);
    assert!(
        first.contains("outside the engine:")
            && first.contains("% of the CPU time")
            && first.contains("% of the workers' wall time"),
        "{first}"
    );

    // Rerun: nothing to do, files untouched, same data.
    let err = run_ok(&["run", s(&m), "--out", s(&out)]);
    assert!(
        err.contains("0 jobs run now, 20 were already finished"),
        "{err}"
    );
    assert_eq!(files.iter().map(|p| mtime(p)).collect::<Vec<_>>(), before);
    assert_eq!(data(&h5), reference);

    // A torn job file is detected, removed and recomputed identically; a
    // missing one is recomputed.
    let bytes = fs::read(&files[3]).unwrap();
    fs::write(&files[3], &bytes[..bytes.len() / 2]).unwrap();
    fs::remove_file(&files[7]).unwrap();
    let err = run_ok(&["run", s(&m), "--out", s(&out)]);
    assert!(
        err.contains("is not valid") && err.contains("2 jobs run now, 18 were already finished"),
        "{err}"
    );
    let job_data = |b: &[u8]| {
        let mut r = JobRecord::decode(b).unwrap();
        (r.started, r.wall_seconds, r.finished) = (0.0, 0.0, 0.0); // volatile
        format!("{r:?}")
    };
    assert_eq!(
        job_data(&fs::read(&files[3]).unwrap()),
        job_data(&bytes),
        "recomputed job differs"
    );
    assert_eq!(data(&h5), reference);

    // More seeds extend the sweep: only the new jobs run.
    let m2 = write_manifest(
        tmp.path(),
        "tiny7.json",
        &TINY.replace("\"seeds\": 5", "\"seeds\": 7"),
    );
    let err = run_ok(&["run", s(&m2), "--out", s(&out)]);
    assert!(
        err.contains("8 jobs run now, 20 were already finished"),
        "{err}"
    );
    let e = read_ensemble(&h5).unwrap();
    assert_eq!(e.points[0].seeds, vec![0, 1, 2, 3, 4, 5, 6]);
    let st = sweep()
        .args(["status", s(&out), "--target-error", "0.01"])
        .output()
        .unwrap();
    let st = String::from_utf8(st.stdout).unwrap();
    assert!(st.contains("28/28 realizations done, 0 left"), "{st}");
    assert!(
        st.contains("relative stderr") && st.contains("seeds in total"),
        "{st}"
    );
}

#[test]
fn changed_manifest_is_refused_and_fresh_discards() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "tiny.json", TINY);
    let out = tmp.path().join("out");
    run_ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    let before = fs::read(out.join("tiny.h5")).unwrap();

    let changed = write_manifest(
        tmp.path(),
        "changed.json",
        &TINY.replace("\"t_max\": 30", "\"t_max\": 40"),
    );
    let o = sweep()
        .args(["run", s(&changed), "--out", s(&out)])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("the manifest changed in a way that changes existing results")
            && err.contains("--fresh"),
        "{err}"
    );
    // The edit is named (a user audit had to find it in the parameters).
    assert!(
        err.contains(
            "the manifest's nearest point differs in t_first (0.03 here, 0.04 in the manifest), \
             t_max (30.0 here, 40.0 in the manifest)"
        ),
        "{err}"
    );
    assert_eq!(
        fs::read(out.join("tiny.h5")).unwrap(),
        before,
        "refused run touched the ensemble"
    );

    let fewer = write_manifest(
        tmp.path(),
        "fewer.json",
        &TINY.replace("\"seeds\": 5", "\"seeds\": 3"),
    );
    let o = sweep()
        .args(["run", s(&fewer), "--out", s(&out)])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr)
        .contains("finished seeds are not in the manifest's seeds"));

    let err = run_ok(&["run", s(&changed), "--out", s(&out), "--fresh"]);
    assert!(
        err.contains("20 jobs run now, 0 were already finished"),
        "{err}"
    );
    let e = read_ensemble(&out.join("tiny.h5")).unwrap();
    assert_eq!(e.points[0].param_f64("t_max"), Some(40.0));

    // An ensemble file alone (copied back without sweep.json and jobs/):
    // a run of a sweep of that name must not replace it (it did, found by
    // a review), whatever it plans; --fresh still discards it.
    let bare = tmp.path().join("bare");
    fs::create_dir(&bare).unwrap();
    fs::copy(out.join("tiny.h5"), bare.join("tiny.h5")).unwrap();
    let before = fs::read(bare.join("tiny.h5")).unwrap();
    let o = sweep()
        .args(["run", s(&fewer), "--out", s(&bare)])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("tiny.h5 exists, but")
            && err.contains("has no sweep.json")
            && err.contains("20 of the 20 realizations it holds are not jobs of this manifest")
            && err.contains("and every job file"),
        "{err}"
    );
    assert_eq!(fs::read(bare.join("tiny.h5")).unwrap(), before);
    run_ok(&["run", s(&fewer), "--out", s(&bare), "--fresh"]);
    // A whole directory copied without its sweep.json: its job files cover
    // the file, so the run rebuilds all of it and goes on.
    let copied = tmp.path().join("copied");
    copy_jobs(&out, &copied);
    fs::copy(out.join("tiny.h5"), copied.join("tiny.h5")).unwrap();
    let err = run_ok(&["run", s(&changed), "--out", s(&copied)]);
    assert!(
        err.contains("0 jobs run now, 20 were already finished"),
        "{err}"
    );
    assert_eq!(data(&copied.join("tiny.h5")), data(&out.join("tiny.h5")));
}

/// Tiny pseudo-random numbers (no rand dependency); the seed is printed.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
}

#[test]
fn kill_9_at_random_moments_then_resume_gives_identical_data() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "medium.json", MEDIUM);
    let reference = tmp.path().join("ref");
    let t0 = Instant::now();
    run_ok(&["run", s(&m), "--out", s(&reference), "--jobs", "2"]);
    let full = t0.elapsed();
    let want = data(&reference.join("medium.h5"));

    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    eprintln!("kill test: uninterrupted run took {full:?}; LCG seed {seed}");
    let mut rng = Lcg(seed);
    let out = tmp.path().join("killed");
    let bin = assert_cmd::cargo::cargo_bin("sweep");
    let mut finished_before_resume = 0;
    for round in 0..4 {
        let mut child = std::process::Command::new(&bin)
            .args(["run", s(&m), "--out", s(&out), "--jobs", "2"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Somewhere within the first ~30% of a full run (each round resumes
        // the previous one, so later rounds still land mid-run).
        let ms = 30 + rng.next() % (full.as_millis() as u64 * 3 / 10).max(50);
        std::thread::sleep(Duration::from_millis(ms));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let n = fs::read_dir(out.join("jobs"))
            .map(|d| {
                d.flatten()
                    .filter(|e| e.path().extension().is_some_and(|x| x == "job"))
                    .count()
            })
            .unwrap_or(0);
        eprintln!("kill round {round}: killed after {ms} ms, {n} job files");
        finished_before_resume = n;
    }
    assert!(!out.join("medium.h5").exists() || finished_before_resume == 24);
    let err = run_ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    assert!(
        err.contains(&format!("{finished_before_resume} were already finished")),
        "{err}"
    );
    assert_eq!(
        data(&out.join("medium.h5")),
        want,
        "killed + resumed run differs from the uninterrupted one"
    );
}

#[test]
fn concurrent_run_on_one_directory_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "medium.json", MEDIUM);
    let out = tmp.path().join("out");
    let bin = assert_cmd::cargo::cargo_bin("sweep");
    let mut first = std::process::Command::new(&bin)
        .args(["run", s(&m), "--out", s(&out), "--jobs", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the first run holds the lock (it writes its id into it).
    let t = Instant::now();
    while fs::read_to_string(out.join(".lock"))
        .map(|s| s.is_empty())
        .unwrap_or(true)
    {
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "first run never took the lock"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = sweep()
        .args(["run", s(&m), "--out", s(&out)])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    let still_running = first.try_wait().unwrap().is_none();
    first.kill().ok();
    first.wait().unwrap();
    assert!(
        still_running,
        "the first run ended before the second started; make MEDIUM bigger"
    );
    assert!(!o.status.success(), "second run was not refused");
    assert!(
        err.contains("is in use by another sweep process") && err.contains("pid"),
        "{err}"
    );
    // assemble is refused the same way while a run holds the lock
}

#[test]
fn h5py_reads_the_documented_layout() {
    let have = std::process::Command::new("python3")
        .args(["-c", "import h5py"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        eprintln!("SKIPPED h5py_reads_the_documented_layout: python3 with h5py not available (pip install h5py)");
        println!("SKIPPED: h5py not available");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(tmp.path(), "tiny.json", TINY);
    let out = tmp.path().join("out");
    run_ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/h5py_layout.py");
    let o = std::process::Command::new("python3")
        .arg(&script)
        .arg(out.join("tiny.h5"))
        .args(["4", "5"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("OK (4 points)"));

    // An explosion sweep, where some realizations stop early (front at the
    // boundary): truncation to the common samples, samples_reached,
    // scene-specific observables.
    let m = write_manifest(tmp.path(), "ex.json", EXPLOSION);
    let out = tmp.path().join("ex");
    run_ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    let o = std::process::Command::new("python3")
        .arg(&script)
        .arg(out.join("ex.h5"))
        .args(["4", "4"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let e = read_ensemble(&out.join("ex.h5")).unwrap();
    assert!(
        e.points
            .iter()
            .any(|p| p.samples_reached.iter().any(|&n| n as usize > p.time.len())),
        "no early stop exercised"
    );
}

/// Explosions; at L = 40-60 several realizations reach the boundary before t_max.
const EXPLOSION: &str = r#"{"name": "ex", "scene": "explosion", "L": [40, 60], "r": [1.0, 0.5], "t_max": 100, "samples": 30, "seeds": 4}"#;

#[test]
fn explosion_sweeps_are_deterministic() {
    let tmp = tempfile::tempdir().unwrap();
    let with_snapshots = EXPLOSION.replace("\"seeds\": 4", "\"snapshots\": 2, \"seeds\": 4");
    let m = write_manifest(tmp.path(), "ex.json", &with_snapshots);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_ok(&["run", s(&m), "--out", s(&a), "--jobs", "1"]);
    run_ok(&["run", s(&m), "--out", s(&b), "--jobs", "2"]);
    assert_eq!(data(&a.join("ex.h5")), data(&b.join("ex.h5")));
    let e = read_ensemble(&a.join("ex.h5")).unwrap();
    let p = &e.points[0];
    assert!(
        !p.snapshots.is_empty() && p.snapshots.len() <= 2 * 4,
        "{} snapshots",
        p.snapshots.len()
    );
    let sn = &p.snapshots[0];
    assert_eq!(sn.positions.len(), sn.active.len() * 2);
    assert!(sn.active.iter().any(|&a| a) && sn.active.iter().any(|&a| !a));
}

/// One point collapses (r = 0.1, delta = 0: the engine stops it with an
/// error), the other is fine: the good jobs are kept, the failures are
/// recorded and reported, the run exits non-zero and no ensemble is written.
#[test]
fn failed_jobs_are_reported_kept_apart_and_block_assembly() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(
        tmp.path(),
        "collapse.json",
        r#"{"name": "collapse", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.5, "r": 0.1, "samples": 20, "seeds": 2,
            "points": [{"delta": 0, "t_max": 10000}, {"delta": 1e-4, "t_max": 100}]}"#,
    );
    let out = tmp.path().join("out");
    let o = sweep()
        .args(["run", s(&m), "--out", s(&out), "--jobs", "2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("inelastic collapse possible"),
        "the warning is missing: {err}"
    );
    assert!(
        err.contains("Error: 2 job(s) failed") && err.contains("raise delta"),
        "{err}"
    );
    // The progress line counts the failures among the jobs that ended.
    assert!(err.contains("4/4 jobs ended (2 failed)"), "{err}");
    assert!(!out.join("collapse.h5").exists());
    let names: Vec<String> = fs::read_dir(out.join("jobs"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(
        names.iter().filter(|n| n.ends_with(".job")).count(),
        2,
        "{names:?}"
    );
    assert_eq!(
        names.iter().filter(|n| n.ends_with(".failed")).count(),
        2,
        "{names:?}"
    );

    let st = sweep().args(["status", s(&out)]).output().unwrap();
    let st = String::from_utf8(st.stdout).unwrap();
    assert!(
        st.contains("2/4 realizations done, 2 left, 2 failed") && st.contains("inelastic collapse"),
        "{st}"
    );
    let o = sweep()
        .args(["assemble", s(&m), "--out", s(&out)])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("2 of 4 jobs are not finished"));
}

/// Aggregation realizations stop at different samples (an aggregate spans
/// the box): histograms, like series, cover the samples every realization
/// reached instead of failing the assembly (found by hand: "length mismatch
/// when writing" on `mass_distribution/realizations`; they were NaN-padded
/// until issue 10 replaced padding by truncation).
#[test]
fn ragged_histograms_of_early_stopping_realizations_are_assembled() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(
        tmp.path(),
        "agg.json",
        r#"{"name": "agg", "scene": "aggregation", "dim": 3, "L": 15, "phi": 0.2,
            "t_max": 100, "seeds": 2}"#,
    );
    let out = tmp.path().join("out");
    run_ok(&["run", s(&m), "--out", s(&out)]);
    let e = read_ensemble(&out.join("agg.h5")).unwrap();
    let p = &e.points[0];
    let h = p
        .histograms
        .iter()
        .find(|h| h.name == "mass_distribution")
        .unwrap();
    assert_eq!(h.realizations.len(), 2);
    assert!(h.realizations.iter().all(|r| r.len() == p.time.len()));
    // The longer realization went further than the point's time axis.
    let reached = &p.samples_reached;
    assert_ne!(
        reached[0], reached[1],
        "both realizations stopped at the same sample"
    );
    assert_eq!(p.time.len() as u64, *reached.iter().min().unwrap());
    assert!(
        p.stops.iter().any(|s| s == "AggregateSpansBox"),
        "{:?}",
        p.stops
    );
    assert!(h
        .realizations
        .iter()
        .flatten()
        .flatten()
        .chain(h.mean.iter().flatten())
        .all(|x| x.is_finite()));
}

/// A realization that ends before t_max shortens its point's series (the
/// point keeps what every seed reached): `run` and `status` say so, with
/// the reason, the samples reached and the remedy (before, only the HDF5
/// notes did), and `run` counts the collisions after the last sample.
#[test]
fn early_stops_are_reported_by_run_and_status() {
    let tmp = tempfile::tempdir().unwrap();
    // Front at the boundary (3.5 from the centre) by t = 0.6-1.3 (v0 = 1).
    let m = write_manifest(
        tmp.path(),
        "ex.json",
        r#"{"name": "ex", "scene": "explosion", "dim": 3, "L": 10, "phi": 0.2, "r": 1,
            "t_max": 8, "seeds": 4}"#,
    );
    let out = tmp.path().join("out");
    let err = run_ok(&["run", s(&m), "--out", s(&out)]);
    let line = err
        .lines()
        .find(|l| l.contains("ended early"))
        .unwrap_or_else(|| panic!("no early-stop line:\n{err}"));
    assert!(
        line.contains("4 realizations ended early (FrontReachedBoundary)")
            && line.contains("of the 61 (t = 0 included)")
            && line.contains("raise L or lower t_max"),
        "{line}"
    );
    let e = read_ensemble(&out.join("ex.h5")).unwrap();
    let p = &e.points[0];
    assert!(
        p.samples_reached.iter().all(|&n| n < 61),
        "{:?}",
        p.samples_reached
    );
    let (lo, hi) = (
        p.samples_reached.iter().min().unwrap(),
        p.samples_reached.iter().max().unwrap(),
    );
    let at = if lo == hi {
        format!("sample {lo} of the 61")
    } else {
        format!("samples {lo}-{hi} of the 61")
    };
    assert!(line.contains(&at), "{line} (expected {at})");
    // The collision count covers every realization to its end.
    let total: u64 = fs::read_dir(out.join("jobs"))
        .unwrap()
        .map(|f| f.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "job"))
        .map(|p| JobRecord::decode(&fs::read(p).unwrap()).unwrap().collisions)
        .sum();
    let reported = err
        .lines()
        .find(|l| l.contains("jobs run now"))
        .and_then(|l| l.split("; ").nth(1))
        .and_then(|l| l.split(' ').next())
        .map(|x| x.parse::<f64>().unwrap())
        .unwrap();
    // Printed to 4 significant digits.
    assert!(
        (reported - total as f64).abs() <= 5e-4 * total as f64,
        "{reported} against {total}: {err}"
    );
    let o = sweep().args(["status", s(&out)]).output().unwrap();
    assert!(o.status.success());
    let st = String::from_utf8_lossy(&o.stdout);
    assert!(
        st.contains("4 realizations ended early (FrontReachedBoundary)") && st.contains(&at),
        "{st}"
    );
    // The JSON export carries how far each realization got, why it ended
    // and the notes (it left them out).
    let o = sweep()
        .args(["export", s(&out.join("ex.h5")), "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let q = &v["points"][0];
    let reached: Vec<u64> = q["samples_reached"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert_eq!(reached, p.samples_reached);
    assert_eq!(q["realization_stops"][0], "FrontReachedBoundary");
    assert!(q["notes"]
        .as_str()
        .unwrap()
        .contains("the front reached the boundary"));
}

/// Builds before session 9 stored E for elastic explosions (and K at
/// beta = -1). A sweep whose job files come from both must still assemble:
/// the observable not every realization has is left out, and the point's
/// notes say so.
#[test]
fn job_files_of_a_build_that_stored_more_still_assemble() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write_manifest(
        tmp.path(),
        "el.json",
        r#"{"name": "el", "scene": "explosion", "L": 40, "r": 1.0, "t_max": 50, "samples": 10, "seeds": 2}"#,
    );
    let out = tmp.path().join("el");
    run_ok(&["run", s(&m), "--out", s(&out)]);
    let job = fs::read_dir(out.join("jobs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "job"))
        .unwrap();
    let mut rec = JobRecord::decode(&fs::read(&job).unwrap()).unwrap();
    assert!(rec.series.iter().all(|(n, _)| n != "E"));
    let n_t = rec.time.len();
    rec.series.insert(2, ("E".into(), vec![2.0; n_t]));
    fs::write(&job, rec.encode()).unwrap();
    run_ok(&["assemble", s(&m), "--out", s(&out)]);
    let e = read_ensemble(&out.join("el.h5")).unwrap();
    let p = &e.points[0];
    assert!(p.observable("E").is_none() && p.observable("R").is_some());
    assert!(
        p.notes.contains("E stored by only some realizations"),
        "{}",
        p.notes
    );
}
