//! What `sweep run` and `sweep assemble` do with files already in the
//! directory: an ensemble file that cannot be read is judged under the lock
//! (a directory in use is reported as such first), one holding realizations
//! without a job file is never replaced by a smaller assembly, a
//! `manifest.json` no sweep wrote is never replaced, and `--fresh` deletes
//! only the files sweeps write.

mod common;

use common::{copy_jobs, run_ok, s, sweep, try_sweep};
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

/// `sweep args` must fail; its stderr.
fn refused(args: &[&str]) -> String {
    let (ok, err) = try_sweep(args);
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
    // Without the record (the check reads the file either way).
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

/// Found: an ensemble file merged elsewhere (4 seeds) copied into a
/// directory with its sweep.json and the job files of 2 seeds was replaced
/// by the 2-seed assembly of `sweep run` without a word. Realizations
/// without a job file that the manifest plans are computed again (a job
/// file deleted or torn is recomputed, bitwise the same), and those whose
/// job file is here are no reason to refuse, planned or not (an older,
/// smaller assembly may run after a newer one; the job files keep them).
#[test]
fn a_larger_ensemble_copied_in_is_not_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let (two, four) = (manifest(tmp.path(), 2), manifest(tmp.path(), 4));
    let big = tmp.path().join("big");
    run_ok(&["run", s(&four), "--out", s(&big), "--jobs", "2"]);
    let seeds = |d: &Path| sweep::store::ensemble_seeds(&d.join("safe.h5")).unwrap();
    let copied_in = |d: &Path| {
        run_ok(&["run", s(&two), "--out", s(d), "--jobs", "2"]);
        fs::copy(big.join("safe.h5"), d.join("safe.h5")).unwrap();
        fs::read(d.join("safe.h5")).unwrap()
    };

    let small = tmp.path().join("small");
    let merged = copied_in(&small);
    for cmd in ["run", "assemble"] {
        let err = refused(&[cmd, s(&two), "--out", s(&small)]);
        assert!(
            err.contains(&format!("{} exists", small.join("safe.h5").display()))
                && err.contains("4 of the 8 realizations it holds have no job file in")
                && err.contains("and are not jobs of this manifest")
                && err.contains("would lose them for good")
                && err.contains("Move the file away")
                && err.contains("another --out")
                && err.contains("--fresh` discards it"),
            "{cmd}: {err}"
        );
        assert_eq!(fs::read(small.join("safe.h5")).unwrap(), merged, "{cmd}");
    }
    // The larger plan computes them again.
    let err = run_ok(&["run", s(&four), "--out", s(&small)]);
    assert!(
        err.contains("4 jobs run now, 4 were already finished"),
        "{err}"
    );
    assert_eq!(seeds(&small), seeds(&big));

    // With the job files of the file here the smaller plan assembles (what
    // it leaves out stays in jobs/), and the larger one writes all again.
    let older = tmp.path().join("older");
    copied_in(&older);
    copy_jobs(&big, &older);
    let err = run_ok(&["run", s(&two), "--out", s(&older)]);
    assert!(
        err.contains("0 jobs run now, 4 were already finished"),
        "{err}"
    );
    assert_eq!(seeds(&older).values().map(Vec::len).sum::<usize>(), 4);
    let err = run_ok(&["run", s(&four), "--out", s(&older)]);
    assert!(
        err.contains("0 jobs run now, 8 were already finished"),
        "{err}"
    );
    assert_eq!(seeds(&older), seeds(&big));

    // --fresh still discards a file it would lose.
    let other = tmp.path().join("other");
    copied_in(&other);
    let err = run_ok(&["run", s(&two), "--out", s(&other), "--fresh"]);
    assert!(err.contains("4 jobs run now"), "{err}");
    assert_eq!(seeds(&other).values().map(Vec::len).sum::<usize>(), 4);
}

/// Found: a user's own `manifest.json` in a directory without sweep.json
/// was silently replaced by the run's copy. Refused before any work (with
/// `--fresh` and by `assemble` too); a copy of the manifest run, byte for
/// byte or formatted otherwise, is the run's own and goes on.
#[test]
fn a_manifest_json_no_sweep_wrote_is_not_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let m = manifest(tmp.path(), 2);
    let out = tmp.path().join("user");
    fs::create_dir_all(out.join("jobs")).unwrap();
    let mine = out.join("manifest.json");
    let precious = r#"{"my": "own manifest, precious"}"#;
    fs::write(&mine, precious).unwrap();
    for args in [
        vec!["run", s(&m), "--out", s(&out)],
        vec!["run", s(&m), "--out", s(&out), "--fresh"],
        vec!["assemble", s(&m), "--out", s(&out)],
    ] {
        let err = refused(&args);
        assert!(
            err.contains(&format!(
                "{} is not the copy of this manifest",
                mine.display()
            )) && err.contains("has no sweep.json")
                && err.contains("the run would replace it")
                && err.contains("Move it away, or use another --out"),
            "{args:?}: {err}"
        );
        assert_eq!(fs::read_to_string(&mine).unwrap(), precious, "{args:?}");
        assert!(!out.join("sweep.json").exists(), "{args:?}");
        assert_eq!(fs::read_dir(out.join("jobs")).unwrap().count(), 0);
    }
    let o = sweep()
        .args(["status", s(&m), "--out", s(&out)])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("`sweep run` would refuse this manifest here")
            && text.contains("is not the copy of this manifest"),
        "{text}"
    );
    // The manifest run, as it is or formatted otherwise.
    fs::copy(&m, &mine).unwrap();
    run_ok(&["run", s(&m), "--out", s(&out)]);
    let other = tmp.path().join("other");
    fs::create_dir(&other).unwrap();
    let value: serde_json::Value = serde_json::from_str(&fs::read_to_string(&m).unwrap()).unwrap();
    fs::write(other.join("manifest.json"), value.to_string()).unwrap();
    let err = run_ok(&["run", s(&m), "--out", s(&other)]);
    assert!(err.contains("4 jobs run now"), "{err}");
}

/// Found: `--fresh` deleted `jobs/` and `checkpoints/` whole, a user's
/// `jobs/mydata.csv` and `checkpoints/mine.txt` with them. Only the files
/// sweeps write go (job files by their names); the others stay and are
/// named, in a sweep's directory as in one that never was.
#[test]
fn fresh_deletes_only_the_files_sweeps_write() {
    let tmp = tempfile::tempdir().unwrap();
    let m = manifest(tmp.path(), 2);
    let (swept, bare) = (tmp.path().join("swept"), tmp.path().join("bare"));
    run_ok(&["run", s(&m), "--out", s(&swept)]);
    fs::create_dir_all(bare.join("checkpoints")).unwrap();
    fs::create_dir_all(bare.join("jobs")).unwrap();
    for out in [&swept, &bare] {
        let mine = [
            out.join("jobs").join("mydata.csv"),
            out.join("checkpoints").join("mine.txt"),
            out.join("notes.txt"),
        ];
        for f in &mine {
            fs::write(f, "mine").unwrap();
        }
        let err = run_ok(&["run", s(&m), "--out", s(out), "--fresh"]);
        assert!(
            err.contains("4 jobs run now, 0 were already finished")
                && err.contains("--fresh kept 2 files that no sweep writes")
                && err.contains(&mine[0].display().to_string())
                && err.contains(&mine[1].display().to_string()),
            "{}: {err}",
            out.display()
        );
        for f in &mine {
            assert_eq!(fs::read_to_string(f).unwrap(), "mine", "{}", f.display());
        }
        let jobs = fs::read_dir(out.join("jobs")).unwrap().count();
        assert_eq!(jobs, 5, "4 job files and mydata.csv");
    }
}
