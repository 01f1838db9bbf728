//! `sweep run` where results cannot be saved. Found: with `DIR/jobs/`
//! immutable every job ran (4.4 s), then the first job file failed and
//! nothing was saved. A directory that cannot be written is refused before
//! any work.
//!
//! A real file-system condition that holds for root too (chmod does not):
//! `DIR/jobs` a symlink to `/proc/sys` (a directory no one can create files
//! in).

use assert_cmd::Command;
use std::fs;
use std::path::Path;

/// 32 jobs, 8 per point. Most expensive first: the L = 40 points, of which
/// the samples = 12 one (job files of about 1 KB) precedes the samples =
/// 3000 one (about 72 KB): with `--jobs 1` 8 small files are saved, then
/// the first large one fails.
const MIXED: &str = r#"{
  "name": "mixed", "scene": "free_cooling", "dim": 2, "L": [40, 12], "phi": 0.15,
  "r": 0.9, "delta": 1e-4, "t_max": 30, "samples": [12, 3000], "seeds": 8
}"#;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Success and stderr of a finished command.
fn outcome(cmd: &mut Command) -> (bool, String) {
    let o = cmd.output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_jobs_directory_that_cannot_be_written_is_refused_before_any_work() {
    if !Path::new("/proc/sys").is_dir() {
        eprintln!("skipped: no /proc/sys");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("mixed.json");
    fs::write(&m, MIXED).unwrap();
    let out = tmp.path().join("out");
    fs::create_dir(&out).unwrap();
    std::os::unix::fs::symlink("/proc/sys", out.join("jobs")).unwrap();
    let (ok, err) = outcome(Command::cargo_bin("sweep").unwrap().args([
        "run",
        s(&m),
        "--out",
        s(&out),
        "--jobs",
        "1",
        "--plain",
    ]));
    assert!(!ok, "{err}");
    assert!(
        err.contains(&format!("cannot write in {}", out.join("jobs").display()))
            && err.contains("(os error")
            && err.contains("so it did not start")
            && err.contains("Make the directory writable")
            && err.contains("another --out"),
        "{err}"
    );
    assert!(!err.contains("jobs done"), "jobs were run: {err}");
    assert!(!out.join("sweep.json").exists(), "the record was written");
}
