//! `sweep run --checkpoint-every` driven through the real binary: a job
//! killed with SIGKILL after it wrote a checkpoint (twice), then resumed,
//! continues from its checkpoint and the ensemble and job files are bitwise
//! identical to an uninterrupted run, for every scene (free cooling smooth
//! and rough, aggregation with rotation, an explosion with hopping and
//! snapshots, a viscoelastic explosion). A torn, foreign or other-version
//! checkpoint is discarded with a log line and the job restarts, with the
//! same result; `--fresh` removes checkpoints.
//!
//! `--checkpoint-every 0s` takes a checkpoint at every safe point, so the
//! runs can be killed with a checkpoint on disk without long jobs.

mod common;

use common::{files_with_ext, run_ok, s, sweep};
use std::fs;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};
use sweep::store::checkpoint::JobCheckpoint;
use sweep::store::{read_ensemble, JobRecord};

/// Free cooling, two jobs of about half a second each.
const SMOOTH: &str = r#"{"name": "smooth", "scene": "free_cooling", "dim": 2, "L": 100, "phi": 0.2,
  "r": 0.8, "delta": 1e-4, "t_max": 3000, "samples": 20, "seeds": 2}"#;
const ROUGH: &str = r#"{"name": "rough", "scene": "free_cooling", "dim": 3, "L": 25, "phi": 0.2,
  "r": 0.9, "beta": 0.3, "delta": 1e-4, "t_max": 300, "samples": 20, "seeds": 1}"#;
const AGGREGATION: &str = r#"{"name": "agg", "scene": "aggregation", "dim": 2, "L": 600, "phi": 0.05,
  "rotation": true, "K0": 1, "t_max": 10000, "samples": 20, "velocity_distribution": true, "seeds": 1}"#;
const EXPLOSION: &str = r#"{"name": "ex", "scene": "explosion", "dim": 2, "L": 200, "phi": 0.3,
  "r": 0.9, "delta": 1e-4, "kappa": 1.0, "n_check": 100, "t_max": 1000, "samples": 20,
  "snapshots": 2, "seeds": 1}"#;
const VISCOELASTIC: &str = r#"{"name": "visco", "scene": "viscoelastic_explosion", "dim": 2,
  "L": 120, "phi": 0.2, "t_max": 100, "samples": 10, "seeds": 1}"#;

/// The ensemble without its volatile fields, as comparable text.
fn data(path: &Path) -> String {
    let mut e = read_ensemble(path).unwrap_or_else(|err| panic!("{err}"));
    e.provenance.clear();
    for p in &mut e.points {
        p.wall_seconds.clear();
    }
    format!("{e:?}")
}

/// Every job file without its volatile fields, sorted by name, and the
/// largest segment count.
fn jobs(dir: &Path) -> (Vec<String>, u64) {
    let files = files_with_ext(&dir.join("jobs"), "job");
    let mut segments = 0;
    let text = files
        .iter()
        .map(|f| {
            let mut r = JobRecord::decode(&fs::read(f).unwrap()).unwrap();
            segments = segments.max(r.segments);
            (r.started, r.wall_seconds, r.finished, r.segments) = (0.0, 0.0, 0.0, 0);
            format!("{r:?}")
        })
        .collect();
    (text, segments)
}

fn checkpoint_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = fs::read_dir(dir.join("checkpoints"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "ckpt"))
        .collect();
    v.sort();
    v
}

/// Starts `sweep run` with checkpoints at every safe point and kills it
/// with SIGKILL as soon as a checkpoint file appears that was not among
/// `seen` (path and inode: a rewritten checkpoint is a new file). Panics if
/// the run ends first (the jobs are too short to test anything).
fn kill_after_new_checkpoint(manifest: &Path, out: &Path, seen: &[(PathBuf, u64)]) {
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sweep"))
        .args(["run", s(manifest), "--out", s(out), "--jobs", "1"])
        .args(["--checkpoint-every", "0s", "--plain"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        let fresh = checkpoint_files(out)
            .into_iter()
            .any(|p| fs::metadata(&p).is_ok_and(|m| !seen.contains(&(p.clone(), m.ino()))));
        if fresh {
            child.kill().unwrap(); // SIGKILL
            child.wait().unwrap();
            return;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the run ended ({status}) before writing a new checkpoint; make the jobs longer"
            );
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn inodes(out: &Path) -> Vec<(PathBuf, u64)> {
    checkpoint_files(out)
        .into_iter()
        .map(|p| {
            let ino = fs::metadata(&p).unwrap().ino();
            (p, ino)
        })
        .collect()
}

/// Reference run, then a run killed twice after a checkpoint, then resumed:
/// identical ensemble and job files, and the job ran in three segments.
fn killed_twice_and_resumed(name: &str, manifest_text: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join(format!("{name}.json"));
    fs::write(&m, manifest_text).unwrap();
    let reference = tmp.path().join("ref");
    run_ok(&["run", s(&m), "--out", s(&reference), "--jobs", "1"]);

    let out = tmp.path().join("out");
    kill_after_new_checkpoint(&m, &out, &[]);
    let first = inodes(&out);
    assert!(!first.is_empty());
    kill_after_new_checkpoint(&m, &out, &first);
    let st = sweep().args(["status", s(&out)]).output().unwrap();
    let st = String::from_utf8_lossy(&st.stdout);
    assert!(st.contains(" with a checkpoint)"), "{st}");
    let err = run_ok(&["run", s(&m), "--out", s(&out), "--jobs", "1"]);
    assert!(err.contains("continues from its checkpoint"), "{err}");
    let h5 = format!("{name}.h5");
    assert_eq!(
        data(&out.join(&h5)),
        data(&reference.join(&h5)),
        "{name}: resumed ensemble differs"
    );
    let (got, segments) = jobs(&out);
    assert_eq!(got, jobs(&reference).0, "{name}: resumed job files differ");
    assert!(segments >= 3, "{name}: at most {segments} segments");
    assert!(checkpoint_files(&out).is_empty(), "checkpoints left behind");
    let e = read_ensemble(&out.join(&h5)).unwrap();
    let resumed = e.provenance.get("resumed_jobs");
    assert!(resumed.is_some_and(|v| v != "0"), "{:?}", e.provenance);
}

#[test]
fn free_cooling_smooth_resumes_bitwise() {
    killed_twice_and_resumed("smooth", SMOOTH);
}

#[test]
fn free_cooling_rough_resumes_bitwise() {
    killed_twice_and_resumed("rough", ROUGH);
}

#[test]
fn aggregation_resumes_bitwise() {
    killed_twice_and_resumed("agg", AGGREGATION);
}

#[test]
fn explosion_with_hopping_resumes_bitwise() {
    killed_twice_and_resumed("ex", EXPLOSION);
}

#[test]
fn viscoelastic_explosion_resumes_bitwise() {
    killed_twice_and_resumed("visco", VISCOELASTIC);
}

/// A torn checkpoint, one of another job, and one of another engine format
/// version are each discarded with a log line; the jobs restart and the
/// result is the uninterrupted one. `--fresh` removes checkpoints.
#[test]
fn bad_checkpoints_are_discarded_and_fresh_removes_them() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("smooth.json");
    fs::write(&m, SMOOTH.replace("\"seeds\": 2", "\"seeds\": 3")).unwrap();
    let reference = tmp.path().join("ref");
    run_ok(&["run", s(&m), "--out", s(&reference), "--jobs", "2"]);
    let want = data(&reference.join("smooth.h5"));

    let out = tmp.path().join("out");
    kill_after_new_checkpoint(&m, &out, &[]);
    let ckpt = checkpoint_files(&out).remove(0);
    let good = fs::read(&ckpt).unwrap();
    // Another job's id: the checkpoint copied to the name of an unfinished job.
    let job_ids: Vec<String> = {
        let plan = fs::read_to_string(out.join("sweep.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&plan).unwrap();
        let (id, p) = v["points"].as_object().unwrap().iter().next().unwrap();
        let seeds = p["seeds"].as_array().unwrap();
        seeds.iter().map(|s| format!("{id}-{s}")).collect()
    };
    let this = ckpt.file_stem().unwrap().to_str().unwrap().to_string();
    let others: Vec<&String> = job_ids
        .iter()
        .filter(|id| **id != this && !out.join("jobs").join(format!("{id}.job")).exists())
        .collect();
    assert!(!others.is_empty(), "no unfinished job left");
    fs::write(
        out.join("checkpoints").join(format!("{}.ckpt", others[0])),
        &good,
    )
    .unwrap();
    // Another engine format version, correctly sealed by the sweep layer.
    if let Some(other) = others.get(1) {
        let mut c = JobCheckpoint::decode(good.clone()).unwrap();
        c.job_id = other.to_string();
        c.engine[8] = c.engine[8].wrapping_add(1);
        c.write(&out.join("checkpoints").join(format!("{other}.ckpt")))
            .unwrap();
    }
    // And the original torn in the middle.
    fs::write(&ckpt, &good[..good.len() / 2]).unwrap();

    let err = run_ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    assert!(!err.contains("continues from its checkpoint"), "{err}");
    assert!(
        err.contains("checksum mismatch") && err.contains(&format!("job {this} starts again")),
        "{err}"
    );
    assert!(
        err.contains(&format!("file holds job {this} instead")),
        "{err}"
    );
    if others.len() > 1 {
        assert!(err.contains("format version"), "{err}");
    }
    assert_eq!(data(&out.join("smooth.h5")), want);
    assert!(checkpoint_files(&out).is_empty());

    // --fresh discards results and checkpoints alike.
    let again = tmp.path().join("again");
    kill_after_new_checkpoint(&m, &again, &[]);
    assert!(!checkpoint_files(&again).is_empty());
    let err = run_ok(&["run", s(&m), "--out", s(&again), "--fresh"]);
    assert!(!err.contains("continues from its checkpoint"), "{err}");
    assert!(checkpoint_files(&again).is_empty());
    assert_eq!(data(&again.join("smooth.h5")), want);
}
