//! `sweep slurm` never overwrites a file under `DIR/slurm/` that it did not
//! just decide to write (no Slurm needed, scripts only): with
//! `submissions.json` deleted, submission numbering used to restart at
//! `001` and replaced the scripts and task lists of the earlier submission
//! 001; a user's own file at one of the names a submission writes was
//! replaced the same way. Now the new submission takes the first number
//! none of whose files exist, says why, and every file is created anew.
//! A user's own `DIR/.lock` is refused before any script is written.

mod slurm_common;

use slurm_common::*;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Every file under `d` with its contents.
fn snapshot(d: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut m = BTreeMap::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in fs::read_dir(&p).unwrap() {
            let e = e.unwrap().path();
            if e.is_dir() {
                stack.push(e);
            } else {
                m.insert(e.clone(), fs::read(&e).unwrap());
            }
        }
    }
    m
}

fn setup() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("tiny.json");
    fs::write(&manifest, TINY).unwrap();
    let out = tmp.path().join("cluster");
    (tmp, manifest, out)
}

/// Found by an audit: after `rm DIR/slurm/submissions.json`, a new `sweep
/// slurm` numbered its submission 001 again and silently replaced the
/// scripts and task lists of the first submission 001.
#[test]
fn a_lost_submissions_record_does_not_reuse_a_number() {
    let (_tmp, manifest, out) = setup();
    let m = manifest.to_str().unwrap();
    let o = out.to_str().unwrap();
    slurm(&[m, "--out", o, "--pack", "1"]).unwrap();
    let slurm_dir = out.join("slurm");
    // A log as Slurm would write it, and the assembly's.
    fs::write(slurm_dir.join("logs/17_0.out"), "sweep-slurm: exit 0\n").unwrap();
    fs::write(
        slurm_dir.join("logs/assemble-001-18.out"),
        "sweep-slurm: exit 0\n",
    )
    .unwrap();
    fs::remove_file(slurm_dir.join("submissions.json")).unwrap();
    let before = snapshot(&slurm_dir);
    assert!(before.contains_key(&slurm_dir.join("array-001-0.sbatch")));

    // Other options, so that a rewritten 001 would differ.
    slurm(&[m, "--out", o, "--pack", "3", "--partition", "other"]).unwrap();
    let after = snapshot(&slurm_dir);
    for (p, bytes) in &before {
        assert_eq!(
            after.get(p),
            Some(bytes),
            "{} was changed or removed",
            p.display()
        );
    }
    let subs = sweep::slurm::read_submissions(&out).unwrap();
    assert_eq!(subs.submissions.len(), 1);
    let s = &subs.submissions[0];
    assert_eq!(s.id, "002", "the number of files already there was reused");
    assert!(s.arrays[0].script.ends_with("array-002-0.sbatch"), "{s:?}");
    let script = fs::read_to_string(&s.arrays[0].script).unwrap();
    assert!(script.contains("#SBATCH --partition=other"), "{script}");
    assert!(slurm_dir.join("tasks/002/manifest.json").is_file());
    assert!(slurm_dir.join("assemble-002.sbatch").is_file());
    // 001 was warned about once and is remembered as unlisted, so the next
    // submission does not warn about it again.
    assert_eq!(subs.unlisted, ["001"]);
    slurm(&[m, "--out", o, "--pack", "1"]).unwrap();
    let subs = sweep::slurm::read_submissions(&out).unwrap();
    let ids: Vec<&str> = subs.submissions.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(ids, ["002", "003"]);
    assert_eq!(subs.unlisted, ["001"]);
}

/// A user's own file at a name of the next submission (here the first
/// array script of submission 001 and, in a second directory, the
/// directory of the task lists of 001) stays; the submission takes 002.
#[test]
fn a_users_file_at_a_submission_name_stays() {
    let (_tmp, manifest, out) = setup();
    let m = manifest.to_str().unwrap();
    for (name, is_dir) in [("array-001-0.sbatch", false), ("tasks/001", true)] {
        let out = out.join(name.replace('/', "_"));
        let p = out.join("slurm").join(name);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        if is_dir {
            fs::create_dir(&p).unwrap();
            fs::write(p.join("1.txt"), "my own list\n").unwrap();
        } else {
            fs::write(&p, "my own script\n").unwrap();
        }
        let before = snapshot(&out.join("slurm"));
        slurm(&[m, "--out", out.to_str().unwrap(), "--pack", "2"]).unwrap();
        let after = snapshot(&out.join("slurm"));
        for (f, bytes) in &before {
            assert_eq!(after.get(f), Some(bytes), "{} was changed", f.display());
        }
        let subs = sweep::slurm::read_submissions(&out).unwrap();
        assert_eq!(subs.submissions[0].id, "002", "{name}");
        // The next submission goes on from the record.
        slurm(&[m, "--out", out.to_str().unwrap(), "--pack", "2"]).unwrap();
        let subs = sweep::slurm::read_submissions(&out).unwrap();
        let ids: Vec<&str> = subs.submissions.iter().map(|s| s.id.as_str()).collect();
        assert_eq!(ids, ["002", "003"], "{name}");
    }
}

/// A `submissions.json` that is not a record of submissions is refused
/// with what to do, and nothing is written.
#[test]
fn an_unreadable_submissions_record_is_refused() {
    let (_tmp, manifest, out) = setup();
    let p = out.join("slurm/submissions.json");
    fs::create_dir_all(p.parent().unwrap()).unwrap();
    fs::write(&p, "my notes\n").unwrap();
    let e = format!(
        "{:#}",
        slurm(&[manifest.to_str().unwrap(), "--out", out.to_str().unwrap()]).unwrap_err()
    );
    assert!(e.contains(p.to_str().unwrap()), "{e}");
    assert!(e.contains("move it away"), "{e}");
    assert_eq!(fs::read_to_string(&p).unwrap(), "my notes\n");
    assert!(!out.join("slurm/tasks").exists());
    assert!(!out.join("slurm/array-001-0.sbatch").exists());
}

/// A user's own `DIR/.lock` is refused by `sweep slurm` too (its tasks
/// would refuse it, and the assembly would overwrite it), before any
/// script is written.
#[test]
fn a_users_lock_file_is_refused_before_any_script() {
    let (_tmp, manifest, out) = setup();
    fs::create_dir_all(&out).unwrap();
    let lock = out.join(".lock");
    fs::write(&lock, "my notes\n").unwrap();
    let e = format!(
        "{:#}",
        slurm(&[manifest.to_str().unwrap(), "--out", out.to_str().unwrap()]).unwrap_err()
    );
    assert!(e.contains(lock.to_str().unwrap()), "{e}");
    assert!(e.contains("Move it away"), "{e}");
    assert_eq!(fs::read_to_string(&lock).unwrap(), "my notes\n");
    assert!(!out.join("slurm/tasks").exists());
    assert!(!out.join("slurm/submissions.json").exists());
}
