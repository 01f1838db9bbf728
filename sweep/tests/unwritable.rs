//! `sweep run` where results cannot be saved. Found: with `DIR/jobs/`
//! immutable every job ran (4.4 s), then the first job file failed and
//! nothing was saved. A directory that cannot be written is refused before
//! any work; a job file that fails mid-run (disk full, quota) stops the run
//! at once, keeping what was saved, and a rerun resumes.
//!
//! Both use real file-system conditions that hold for root too (chmod does
//! not): `DIR/jobs` a symlink to `/proc/sys` (a directory no one can create
//! files in), and a file size limit (`ulimit -f`, with SIGXFSZ ignored so
//! writes fail with EFBIG as they would with ENOSPC) that the small job
//! files fit and the large ones do not.

mod common;

use assert_cmd::Command;
use common::{outcome, s, sweep};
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

/// `sweep run MANIFEST --out OUT --jobs 1 --plain` under a file size
/// limit of `blocks` (`ulimit -f`, SIGXFSZ ignored so that writes past it
/// fail with EFBIG, as they would with ENOSPC): success and stderr.
fn run_with_file_limit(blocks: u32, manifest: &Path, out: &Path) -> (bool, String) {
    outcome(
        Command::new("sh")
            .args([
                "-c",
                &format!(r#"trap '' XFSZ; ulimit -f {blocks} && exec "$0" "$@""#),
            ])
            .arg(assert_cmd::cargo::cargo_bin("sweep"))
            .args([
                "run",
                s(manifest),
                "--out",
                s(out),
                "--jobs",
                "1",
                "--plain",
            ]),
    )
}

/// Files `DIR/jobs/*.ext`.
fn job_files(out: &Path, ext: &str) -> usize {
    fs::read_dir(out.join("jobs"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension() == Some(ext.as_ref()))
        .count()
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
    let (ok, err) =
        outcome(sweep().args(["run", s(&m), "--out", s(&out), "--jobs", "1", "--plain"]));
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

#[test]
fn a_job_file_that_cannot_be_written_stops_the_run_and_a_rerun_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("mixed.json");
    fs::write(&m, MIXED).unwrap();
    let out = tmp.path().join("out");
    // 32 blocks: 16 KB (dash) or 32 KB (bash), either between the sizes.
    let (ok, err) = run_with_file_limit(32, &m, &out);
    assert!(!ok, "{err}");
    let jobs = out.join("jobs");
    assert!(
        err.contains("File too large")
            && err.contains(&format!(
                "8 jobs of this run finished and were saved in {}",
                jobs.display()
            ))
            && (err.contains("was lost") || err.contains("were lost"))
            && err.contains("rerun the same command: it resumes from the saved job files"),
        "{err}"
    );
    // Stopped at once: of the 24 jobs after the last saved one, the one
    // that failed and at most those finished meanwhile have run.
    let not_run: usize = err
        .split(" not run")
        .next()
        .and_then(|head| head.rsplit(", and ").next())
        .and_then(|n| n.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count of jobs not run: {err}"));
    assert!(not_run >= 20, "{not_run} not run: {err}");
    assert_eq!(job_files(&out, "job"), 8);
    assert_eq!(
        job_files(&out, "failed"),
        0,
        "cancelled jobs are no failures"
    );

    let (ok, err) = outcome(sweep().args(["run", s(&m), "--out", s(&out), "--jobs", "2"]));
    assert!(ok, "{err}");
    assert!(
        err.contains("24 jobs run now, 8 were already finished, 0 unfinished"),
        "{err}"
    );
    assert!(out.join("mixed.h5").exists());
}

/// A probe whose write fails (here a file size limit of 0: the file is
/// created, its first byte refused) is removed, not left in DIR for good
/// (found by a review: each attempt left a `.sweep-write-probe...` file
/// there, which neither a later run nor `--fresh` removed).
#[test]
fn a_failed_probe_leaves_no_file() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("mixed.json");
    fs::write(&m, MIXED).unwrap();
    let out = tmp.path().join("out");
    let (ok, err) = run_with_file_limit(0, &m, &out);
    assert!(!ok && err.contains("cannot write in"), "{err}");
    let probes: Vec<_> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("sweep-write-probe"))
        .collect();
    assert!(probes.is_empty(), "{probes:?}");
}
