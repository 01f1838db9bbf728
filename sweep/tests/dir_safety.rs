//! What `sweep run` and `sweep assemble` do with an ensemble file already in
//! the directory: a file another process may be writing is not called
//! unreadable before the lock is taken (the lock decides), and one holding
//! realizations without a job file is never replaced by a smaller assembly.

use assert_cmd::Command;
use std::fs;
use std::path::{Path, PathBuf};
use sweep::store::SweepDir;

/// 4 tiny jobs (2 points x 2 seeds); `seeds` is replaced for larger plans.
const TINY: &str = r#"{
  "name": "safe", "scene": "free_cooling", "dim": 2, "L": 12, "phi": 0.15,
  "r": [0.9, 0.7], "delta": 1e-4, "t_max": 30, "samples": 12, "seeds": 2
}"#;

fn manifest(dir: &Path, seeds: u64) -> PathBuf {
    let p = dir.join(format!("safe-{seeds}.json"));
    fs::write(
        &p,
        TINY.replace("\"seeds\": 2", &format!("\"seeds\": {seeds}")),
    )
    .unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Success and stderr of `sweep args`.
fn sweep(args: &[&str]) -> (bool, String) {
    let o = Command::cargo_bin("sweep")
        .unwrap()
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn run_ok(args: &[&str]) -> String {
    let (ok, err) = sweep(args);
    assert!(ok, "sweep {args:?} failed:\n{err}");
    err
}

/// `sweep args` must fail; its stderr.
fn refused(args: &[&str]) -> String {
    let (ok, err) = sweep(args);
    assert!(!ok, "sweep {args:?} was not refused:\n{err}");
    err
}

/// Found: with another process holding the directory (and writing its
/// ensemble file), `run` read the half-written file before taking the lock
/// and refused with "realizations this build cannot read" instead of saying
/// the directory is in use. Once the lock is free, the check under it still
/// refuses an unreadable file, for `assemble` as for `run`.
#[test]
fn a_file_being_written_is_left_to_the_lock() {
    let tmp = tempfile::tempdir().unwrap();
    let m = manifest(tmp.path(), 2);
    let out = tmp.path().join("out");
    run_ok(&["run", s(&m), "--out", s(&out), "--jobs", "2"]);
    // Without the record, whose absence makes the check read the file.
    fs::remove_file(out.join("sweep.json")).unwrap();
    let ensemble = out.join("safe.h5");
    let torn = b"the first bytes of an ensemble file being written".to_vec();
    fs::write(&ensemble, &torn).unwrap();

    let writer = SweepDir::new(&out).lock_exclusive("a writer").unwrap();
    for cmd in ["run", "assemble"] {
        let err = refused(&[cmd, s(&m), "--out", s(&out)]);
        assert!(
            err.contains("is in use by another sweep process") && err.contains("`a writer`"),
            "{cmd}: {err}"
        );
        assert!(!err.contains("cannot read"), "{cmd}: {err}");
    }
    drop(writer);

    for cmd in ["assemble", "run"] {
        let err = refused(&[cmd, s(&m), "--out", s(&out)]);
        assert!(
            err.contains("safe.h5 exists") && err.contains("realizations this build cannot read"),
            "{cmd}: {err}"
        );
        assert_eq!(fs::read(&ensemble).unwrap(), torn, "{cmd} touched the file");
    }
    let err = run_ok(&["run", s(&m), "--out", s(&out), "--fresh"]);
    assert!(err.contains("4 jobs run now"), "{err}");
}
