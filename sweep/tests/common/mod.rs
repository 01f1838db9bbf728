//! Helpers shared by the tests that drive the real `sweep` binary: the
//! command, path arguments, manifests on disk, scratch directories and the
//! outcome of a run.
// Each test file is its own crate and uses only some of these helpers.
#![allow(dead_code)]

use assert_cmd::Command;
use std::path::{Path, PathBuf};

/// The `sweep` binary of this build, as a command to add arguments to.
pub fn sweep() -> Command {
    Command::cargo_bin("sweep").unwrap()
}

/// A path as a command-line argument (test paths are UTF-8).
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Writes `text` to `dir/name` and returns that path.
pub fn write_manifest(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The files `dir/*.ext`, sorted by name.
pub fn files_with_ext(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    v.sort();
    v
}

/// Copies every file of `from/jobs` into `to/jobs`, creating it.
pub fn copy_jobs(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.join("jobs")).unwrap();
    for f in std::fs::read_dir(from.join("jobs")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, to.join("jobs").join(f.file_name().unwrap())).unwrap();
    }
}

/// A scratch directory named after the test file and `name`, removed when
/// the test ends.
pub fn tmp(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("{}_{name}_", env!("CARGO_CRATE_NAME")))
        .tempdir()
        .unwrap()
}

/// Success and stderr of a finished command.
pub fn outcome(cmd: &mut Command) -> (bool, String) {
    let o = cmd.output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Success and stderr of `sweep args`.
pub fn try_sweep(args: &[&str]) -> (bool, String) {
    outcome(sweep().args(args))
}

/// Runs `sweep args`, which must succeed; returns stderr.
pub fn run_ok(args: &[&str]) -> String {
    let (ok, err) = try_sweep(args);
    assert!(ok, "sweep {args:?} failed:\n{err}");
    err
}

/// Runs the command, which must fail; returns stderr.
pub fn refused(cmd: &mut Command) -> String {
    let (ok, err) = outcome(cmd);
    assert!(!ok, "accepted: {err}");
    err
}
