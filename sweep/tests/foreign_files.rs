//! Files of the user's at names a sweep uses for itself: `DIR/.lock` (and
//! the shard locks `DIR/.lock-shard-<i>-of-<n>`) holding anything but a
//! sweep's lock line is refused before any work instead of being
//! overwritten, while lock files that earlier runs left (empty, or with
//! their lock line) are used as before; and `DIR/<name>.h5.tmp`, the
//! ensemble's temporary of earlier versions, is no longer deleted.

mod common;

use common::{s, try_sweep};
use std::fs;
use std::path::{Path, PathBuf};

/// 4 tiny jobs (2 points x 2 seeds).
const TINY: &str = r#"{
  "name": "own", "scene": "free_cooling", "dim": 2, "L": 12, "phi": 0.15,
  "r": [0.9, 0.7], "delta": 1e-4, "t_max": 30, "samples": 12, "seeds": 2
}"#;

fn setup() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("own.json");
    fs::write(&m, TINY).unwrap();
    let out = tmp.path().join("out");
    (tmp, m, out)
}

fn job_files(out: &Path) -> usize {
    fs::read_dir(out.join("jobs"))
        .map(|rd| {
            rd.flatten()
                .filter(|e| e.file_name().to_string_lossy().ends_with(".job"))
                .count()
        })
        .unwrap_or(0)
}

/// Found by an audit: a user's own `DIR/.lock` was replaced by the lock
/// line of `sweep run`. Now `run`, `assemble` and shards refuse it, naming
/// the file and what it holds, before any job runs, and leave it as it was.
#[test]
fn a_users_lock_file_is_refused_and_kept() {
    let (_tmp, m, out) = setup();
    fs::create_dir_all(&out).unwrap();
    let mine = "my lock combination: 12-34-56\n";
    for name in [".lock", ".lock-shard-1-of-2"] {
        let lock = out.join(name);
        fs::write(&lock, mine).unwrap();
        for args in [
            vec!["run", s(&m), "--out", s(&out), "--jobs", "1"],
            vec!["run", s(&m), "--out", s(&out), "--shard", "1/2"],
            vec!["assemble", s(&m), "--out", s(&out)],
        ] {
            if name != ".lock" && !args.contains(&"--shard") {
                continue; // only a shard run uses the shard's lock
            }
            let (ok, err) = try_sweep(&args);
            assert!(!ok, "{args:?} was not refused:\n{err}");
            assert!(err.contains(s(&lock)), "{args:?}: {err}");
            assert!(err.contains("my lock combination"), "{args:?}: {err}");
            assert!(err.contains("Move it away"), "{args:?}: {err}");
            assert_eq!(fs::read_to_string(&lock).unwrap(), mine, "{args:?}");
            assert_eq!(job_files(&out), 0, "{args:?} ran jobs");
        }
        fs::remove_file(&lock).unwrap();
    }
}

/// Lock files a sweep left: empty (a shared lock creates it so), or with
/// the lock line of this or an earlier version, are taken as before.
#[test]
fn lock_files_a_sweep_left_are_used() {
    let (_tmp, m, out) = setup();
    fs::create_dir_all(&out).unwrap();
    fs::write(out.join(".lock"), "").unwrap();
    fs::write(
        out.join(".lock-shard-1-of-2"),
        "`sweep run --shard`, pid 4242 on node17, since 2026-01-02T03:04:05Z\n",
    )
    .unwrap();
    let (ok, err) = try_sweep(&["run", s(&m), "--out", s(&out), "--shard", "1/2"]);
    assert!(ok, "{err}");
    fs::write(
        out.join(".lock"),
        "`sweep assemble`, pid 17 on login1.cluster.example, since 2025-12-31T23:59:59Z\n",
    )
    .unwrap();
    let (ok, err) = try_sweep(&["run", s(&m), "--out", s(&out), "--jobs", "1"]);
    assert!(ok, "{err}");
    assert_eq!(job_files(&out), 4);
    let line = fs::read_to_string(out.join(".lock")).unwrap();
    assert!(line.starts_with("`sweep run`, pid "), "{line}");
}

/// Found by an audit: writing the ensemble deleted `DIR/<name>.h5.tmp`
/// first, a name in no sweep's namespace (no leading dot, no pid) that a
/// user's file may have. It stays now; the ensemble goes through a hidden
/// temporary of the sweep's own pattern, which is gone after the run.
#[test]
fn a_file_at_the_old_ensemble_temporary_name_stays() {
    let (_tmp, m, out) = setup();
    fs::create_dir_all(&out).unwrap();
    let old_tmp = out.join("own.h5.tmp");
    fs::write(&old_tmp, "my copy of the ensemble\n").unwrap();
    // A temporary a killed assembly left (a pid no process has).
    let stale = out.join(".own.h5.tmp-4194305");
    fs::write(&stale, "torn").unwrap();
    let (ok, err) = try_sweep(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    assert!(ok, "{err}");
    assert!(out.join("own.h5").is_file());
    assert_eq!(
        fs::read_to_string(&old_tmp).unwrap(),
        "my copy of the ensemble\n"
    );
    let names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert_eq!(names, ["own.h5.tmp"], "temporaries left: {names:?}");
}

/// The Slurm path never makes a full run: its shards and `sweep assemble`
/// must clear the temporary a killed assembly left (as large as the
/// ensemble, and hidden), or it stays for good.
#[test]
fn assemble_removes_a_killed_assemblys_temporary() {
    let (_tmp, m, out) = setup();
    for shard in ["1/2", "2/2"] {
        let (ok, err) = try_sweep(&["run", s(&m), "--out", s(&out), "--shard", shard]);
        assert!(ok, "{err}");
    }
    let stale = out.join(".own.h5.tmp-4194305");
    fs::write(&stale, "torn").unwrap();
    let mine = out.join(".notes.txt.tmp-1");
    fs::write(&mine, "not an ensemble's\n").unwrap();
    let (ok, err) = try_sweep(&["assemble", s(&m), "--out", s(&out)]);
    assert!(ok, "{err}");
    assert!(out.join("own.h5").is_file());
    assert!(!stale.exists(), "a killed assembly's temporary stayed");
    assert!(mine.exists());
}
