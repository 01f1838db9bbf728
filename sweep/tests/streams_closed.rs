//! Stdout and stderr through the real binary. When the reader of stdout
//! goes away (`sweep check m.json | head -1`) the command stops quietly with
//! status 0, as `ls | head` does, instead of panicking on the broken pipe;
//! any other failure to write stdout (a full disk) is an ordinary error
//! naming stdout. A stderr that cannot take the progress lines and warnings
//! (closed, or full) loses them, never the run: the sweep finishes and
//! writes its file.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A manifest of 4000 points: `sweep check` prints a line per point, about
/// 250 kB, far more than a pipe holds, so it is still writing when the
/// reader closes.
fn many_points(dir: &Path) -> PathBuf {
    let r: Vec<String> = (0..4000)
        .map(|i| format!("{:.4}", 0.5 + i as f64 * 1e-4))
        .collect();
    let text = format!(
        r#"{{"name": "many", "scene": "free_cooling", "dim": 2, "L": 16, "phi": 0.1,
            "r": [{}], "delta": 1e-4, "t_max": 10, "samples": 5, "seeds": 1}}"#,
        r.join(", ")
    );
    let p = dir.join("many.json");
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sweep"))
}

/// A stream on which every write fails with "No space left on device".
#[cfg(target_os = "linux")]
fn dev_full() -> std::fs::File {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap()
}

#[test]
fn a_reader_that_goes_away_ends_the_command_quietly() {
    let tmp = tempfile::tempdir().unwrap();
    let m = many_points(tmp.path());
    // Many small writes (the table), and one large one (the JSON).
    for extra in [None, Some("--json")] {
        let mut child = sweep()
            .args(["check", "--no-measure"])
            .arg(&m)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        // The reader is dropped here: the read end of the pipe is closed.
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            first.starts_with("sweep `many`") || first.starts_with('{'),
            "{extra:?}: first line {first:?}"
        );
        assert!(!stderr.contains("panicked"), "{extra:?}: {stderr}");
        assert!(!stderr.contains("Error"), "{extra:?}: {stderr}");
        assert!(o.status.success(), "{extra:?}: {:?}\n{stderr}", o.status);
    }
}

#[cfg(target_os = "linux")]
#[test]
fn another_write_error_is_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let m = many_points(tmp.path());
    let o = sweep()
        .args(["check", "--no-measure"])
        .arg(&m)
        .stdout(dev_full())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("Error: cannot write to stdout: No space left on device"),
        "{stderr}"
    );
}

/// A small sweep: 2 points x 3 seeds of a tiny 2D gas, a second or so.
fn small_sweep(dir: &Path) -> PathBuf {
    let p = dir.join("small.json");
    std::fs::write(
        &p,
        r#"{"name": "small", "scene": "free_cooling", "dim": 2, "L": 16, "phi": 0.1,
            "r": [0.9, 0.7], "delta": 1e-4, "t_max": 100, "samples": 8, "seeds": 3}"#,
    )
    .unwrap();
    p
}

/// Found with `sweep run m.json 2>&1 | head -1`: the first progress line
/// after `head` exited panicked (status 101) before the HDF5 file was
/// written; with stderr on a full device the sweep died before any job.
#[cfg(target_os = "linux")]
#[test]
fn a_stderr_that_cannot_be_written_does_not_stop_a_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let m = small_sweep(tmp.path());
    for case in ["closed", "full"] {
        let out = tmp.path().join(case);
        let mut cmd = sweep();
        cmd.arg("run").arg(&m).arg("--out").arg(&out);
        let o = if case == "closed" {
            let mut child = cmd
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            // Close the read end before the sweep writes anything to stderr.
            drop(child.stderr.take());
            child.wait_with_output().unwrap()
        } else {
            cmd.stdout(Stdio::null())
                .stderr(dev_full())
                .output()
                .unwrap()
        };
        assert!(o.status.success(), "stderr {case}: {:?}", o.status);
        assert!(out.join("small.h5").is_file(), "stderr {case}: no file");
    }
}
