//! Every class of bad manifest is refused before any work starts, with the
//! message stored next to the input: `tests/bad/<case>.json` holds the
//! manifest, `tests/bad/<case>.expected` one expected substring of stderr per
//! line. A refused run must not touch an existing results directory.

mod common;

use common::{files_with_ext, sweep};
use std::fs;
use std::path::Path;

fn listing(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = walk(dir);
    v.sort();
    v
}

fn walk(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = vec![];
    for e in fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push((p.display().to_string(), fs::read(&p).unwrap()));
        }
    }
    out
}

#[test]
fn bad_manifests_are_refused_with_their_message() {
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let cases = files_with_ext(&bad, "json");
    assert!(cases.len() >= 15, "fixtures missing");

    // An existing results directory that a refused run must leave alone.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("existing");
    fs::create_dir_all(out.join("jobs")).unwrap();
    fs::write(out.join("t.h5"), b"previous results").unwrap();
    fs::write(out.join("jobs/x.job"), b"previous job").unwrap();
    let before = listing(&out);

    let mut failures = vec![];
    for case in &cases {
        let expected = fs::read_to_string(case.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{} has no .expected sidecar", case.display()));
        for verb in ["check", "run"] {
            let mut cmd = sweep();
            cmd.arg(verb).arg(case);
            if verb == "run" {
                cmd.arg("--out").arg(&out);
            }
            let o = cmd.output().unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            if o.status.success() {
                failures.push(format!("{} ({verb}): accepted", case.display()));
                continue;
            }
            if !stderr.starts_with("Error: ") {
                failures.push(format!(
                    "{} ({verb}): stderr does not start with `Error: `: {stderr}",
                    case.display()
                ));
            }
            for line in expected.lines().filter(|l| !l.trim().is_empty()) {
                if !stderr.contains(line.trim()) {
                    failures.push(format!(
                        "{} ({verb}): expected `{}` in:\n{stderr}",
                        case.display(),
                        line.trim()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert_eq!(
        listing(&out),
        before,
        "a refused run touched the existing results"
    );
}

#[test]
fn missing_manifest_file_is_a_clear_error() {
    let o = sweep()
        .args(["check", "/nonexistent/m.json"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("cannot read manifest /nonexistent/m.json"),
        "{e}"
    );
}

/// `sweep assemble` into a directory that was never run said only
/// "DIR/.lock: No such file or directory".
#[test]
fn assemble_from_a_missing_directory_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m.json");
    std::fs::write(
        &m,
        r#"{"name": "m", "scene": "free_cooling", "dim": 2, "L": 10, "phi": 0.1, "r": 0.9, "t_max": 1, "seeds": 1}"#,
    )
    .unwrap();
    let dir = tmp.path().join("never_run");
    let o = sweep()
        .args([
            "assemble",
            m.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("does not exist") && !e.contains(".lock"), "{e}");
    assert!(!dir.exists(), "assemble created {}", dir.display());
}
