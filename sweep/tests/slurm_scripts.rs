//! `sweep slurm` without `--submit` (no Slurm needed): the scripts it writes
//! (array split at --max-array-size, %K throttle, sbatch options, absolute
//! paths, the shard table, `--checkpoint-every` passed on), and running those scripts by hand with bash, one
//! array task after the other, then the assembly script, gives the same
//! ensemble data as a local `sweep run`.

mod slurm_common;

use slurm_common::*;
use std::fs;

#[test]
fn scripts_only_and_run_by_hand() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("tiny.json");
    fs::write(&manifest, TINY).unwrap();
    let out = tmp.path().join("cluster");
    slurm(&[
        manifest.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--pack",
        "1",
        "--max-array-size",
        "4",
        "--array-limit",
        "1",
        "--partition",
        "debug",
        "--time",
        "00:10:00",
        "--mem",
        "100M",
        "--sbatch-arg=--comment=ci",
        "--checkpoint-every",
        "5m",
    ])
    .unwrap();

    let subs = sweep::slurm::read_submissions(&out).unwrap();
    assert_eq!(subs.submissions.len(), 1);
    let s = &subs.submissions[0];
    assert_eq!(s.id, "001");
    assert!(!s.submitted);
    assert_eq!(s.jobs, 6);
    assert_eq!(s.shard_count, 6);
    // 6 tasks, at most 4 per array job.
    assert_eq!(
        s.arrays
            .iter()
            .map(|a| a.shards.clone())
            .collect::<Vec<_>>(),
        vec![vec![1, 2, 3, 4], vec![5, 6]]
    );
    let a0 = fs::read_to_string(&s.arrays[0].script).unwrap();
    let a1 = fs::read_to_string(&s.arrays[1].script).unwrap();
    for line in [
        "#SBATCH --array=0-3%1",
        "#SBATCH --partition=debug",
        "#SBATCH --time=00:10:00",
        "#SBATCH --mem=100M",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --comment=ci",
        "SHARDS=(1 2 3 4)",
        "--no-assemble",
        "--checkpoint-every 300s",
    ] {
        assert!(a0.contains(line), "{line} missing in\n{a0}");
    }
    assert!(a1.contains("#SBATCH --array=0-1%1"), "{a1}");
    assert!(a1.contains("SHARDS=(5 6)"), "{a1}");
    assert!(
        a0.contains(&format!("'{}' run", sweep_bin().display())),
        "{a0}"
    );
    assert!(a0.contains(&format!("--out '{}'", out.display())), "{a0}");
    let asm = fs::read_to_string(&s.assemble.as_ref().unwrap().script).unwrap();
    assert!(asm.contains(" assemble "), "{asm}");

    // Without Slurm: run every array task with bash, then the assembly.
    for a in &s.arrays {
        for t in 0..a.shards.len() {
            let o = std::process::Command::new("bash")
                .arg(&a.script)
                .env("SLURM_ARRAY_TASK_ID", t.to_string())
                .env("SLURM_ARRAY_JOB_ID", "0")
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&o.stderr).to_string()
                + &String::from_utf8_lossy(&o.stdout);
            assert!(o.status.success(), "{text}");
            assert!(text.contains("1 job run now"), "{text}");
        }
    }
    let lines = sweep::slurm::status_lines(&out);
    assert!(
        lines[0].contains("scripts only, not submitted"),
        "{lines:?}"
    );
    assert!(
        lines
            .iter()
            .filter(|l| l.contains("1/1 jobs finished"))
            .count()
            == 6,
        "{lines:?}"
    );
    let o = std::process::Command::new("bash")
        .arg(&s.assemble.as_ref().unwrap().script)
        .env("SLURM_JOB_ID", "0")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let local = tmp.path().join("local");
    run_local(&manifest, &local);
    assert_same_data(&out.join("slurm_tiny.h5"), &local.join("slurm_tiny.h5"));

    // Everything finished: a further `sweep slurm` submits nothing.
    slurm(&[manifest.to_str().unwrap(), "--out", out.to_str().unwrap()]).unwrap();
    assert_eq!(
        sweep::slurm::read_submissions(&out)
            .unwrap()
            .submissions
            .len(),
        1
    );
}

#[test]
fn bad_options_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("tiny.json");
    fs::write(&manifest, TINY).unwrap();
    let m = manifest.to_str().unwrap();
    for (args, expect) in [
        (
            vec![m, "--pack", "0"],
            "'0' for '--pack <S>': give a whole number of at least 1",
        ),
        (vec![m, "--time", "2h"], "--time \"2h\""),
        (vec![m, "--mem", "4GB"], "--mem \"4GB\""),
        (
            vec![m, "--array-limit", "0"],
            "'0' for '--array-limit <K>': give a whole number of at least 1",
        ),
        (vec![m, "--out", "/tmp/a b"], "whitespace"),
    ] {
        let e = format!("{:#}", slurm(&args).unwrap_err());
        assert!(e.contains(expect), "{args:?}: {e}");
    }
}

/// Right after `sweep slurm` (nothing run yet), `sweep status DIR` works: it
/// reads the record `sweep slurm` wrote, shows 0 of 6 done and the cluster
/// view. The array tasks accept that record, and an edited manifest is still
/// refused once results exist.
#[test]
fn status_right_after_slurm() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("tiny.json");
    fs::write(&manifest, TINY).unwrap();
    let out = tmp.path().join("cluster");
    slurm(&[
        manifest.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--pack",
        "2",
    ])
    .unwrap();
    let status = |args: &[&str]| {
        std::process::Command::new(sweep_bin())
            .arg("status")
            .arg(&out)
            .args(args)
            .output()
            .unwrap()
    };
    let o = status(&[]);
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("0/6 realizations done, 6 left"), "{text}");
    assert!(text.contains("ensemble file not yet written"), "{text}");
    assert!(text.contains("scripts only, not submitted"), "{text}");
    let o = status(&["--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["finished"], 0);
    assert_eq!(v["planned"], 6);
    // Points not started spent 0.0 CPU seconds, not -0.0 (an empty f64 sum).
    let raw = String::from_utf8_lossy(&o.stdout);
    assert!(!raw.contains("-0.0"), "{raw}");
    assert_eq!(v["points"][0]["cpu_seconds"].as_f64().unwrap().to_bits(), 0);

    // An array task (shard 1 of 3, two jobs) accepts the record.
    let s = &sweep::slurm::read_submissions(&out).unwrap().submissions[0];
    let o = std::process::Command::new("bash")
        .arg(&s.arrays[0].script)
        .env("SLURM_ARRAY_TASK_ID", "0")
        .env("SLURM_ARRAY_JOB_ID", "0")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{text}");
    assert!(text.contains("2 jobs run now"), "{text}");
    let o = status(&[]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(text.contains("2/6 realizations done"), "{text}");

    // Editing the manifest so that finished results change meaning is refused.
    let edited = tmp.path().join("edited.json");
    fs::write(&edited, TINY.replace("\"t_max\":2", "\"t_max\":3")).unwrap();
    let o = std::process::Command::new(sweep_bin())
        .arg("run")
        .arg(&edited)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "{text}");
    assert!(text.contains("the manifest changed"), "{text}");
    let e = format!(
        "{:#}",
        slurm(&[edited.to_str().unwrap(), "--out", out.to_str().unwrap()]).unwrap_err()
    );
    assert!(e.contains("the manifest changed"), "{e}");

    // While a full run or an assembly holds the directory, a resubmission
    // still goes through (the tasks write the record when they start).
    let lock = fs::File::open(out.join(".lock")).unwrap();
    lock.lock().unwrap();
    slurm(&[manifest.to_str().unwrap(), "--out", out.to_str().unwrap()]).unwrap();
    assert_eq!(
        sweep::slurm::read_submissions(&out)
            .unwrap()
            .submissions
            .len(),
        2
    );
    lock.unlock().unwrap();
}
