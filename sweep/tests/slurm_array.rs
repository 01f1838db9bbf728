//! Issue 9 on a real single-node Slurm (`ci/slurm/start.sh`):
//!
//! 1. `sweep slurm MANIFEST --out DIR --submit --pack 2` on six tiny jobs:
//!    one array job of three tasks, then the afterany assembly job; the
//!    ensemble's data are bitwise those of a local `sweep run`, and a later
//!    local `sweep run` on DIR recomputes nothing.
//! 2. One array task is `scancel`ed mid-run; the assembly then reports the
//!    missing job, and a resubmission covers exactly the missing jobs and
//!    leaves the finished job files untouched (same inode and mtime).
//!
//! Slurm: if `SWEEP_SLURM_CONF` is set it is used; otherwise the state
//! directory of start.sh (`SWEEP_SLURM_STATE`, default
//! /tmp/granular-sweep-slurm) is consulted, and if no cluster is up the test
//! runs start.sh itself and stop.sh at the end. When the packages cannot be
//! installed (start.sh writes the `unavailable` marker), or with
//! `SWEEP_SLURM=skip`, the test prints a visible SKIP line and passes. Both
//! scenarios run in one test so they never compete for the node's 2 CPUs.

mod slurm_common;

use slurm_common::*;
use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use sweep::slurm::{read_submissions, status_lines};

/// Written straight to stderr, so it shows even when the test harness captures output.
fn notice(msg: &str) {
    let _ = writeln!(std::io::stderr(), "{msg}");
}

struct Cluster {
    /// Stop the daemons at the end (this test started them).
    stop: Option<PathBuf>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if let Some(state) = &self.stop {
            let _ = Command::new(ci("stop.sh"))
                .env("SWEEP_SLURM_STATE", state)
                .status();
        }
    }
}

fn ci(script: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../ci/slurm")
        .join(script)
}

fn sinfo_ok() -> bool {
    Command::new("sinfo")
        .arg("-h")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A running Slurm, or None (after a visible SKIP notice) when unavailable.
fn cluster() -> Option<Cluster> {
    if std::env::var("SWEEP_SLURM").as_deref() == Ok("skip") {
        notice("SKIP: slurm tests disabled by SWEEP_SLURM=skip");
        return None;
    }
    if let Ok(conf) = std::env::var("SWEEP_SLURM_CONF") {
        std::env::set_var("SLURM_CONF", &conf);
        assert!(sinfo_ok(), "SWEEP_SLURM_CONF={conf} but sinfo fails");
        return Some(Cluster { stop: None });
    }
    let state = PathBuf::from(
        std::env::var("SWEEP_SLURM_STATE").unwrap_or_else(|_| "/tmp/granular-sweep-slurm".into()),
    );
    let available = state.join("available");
    if let Ok(conf) = fs::read_to_string(&available) {
        std::env::set_var("SLURM_CONF", conf.trim());
        if sinfo_ok() {
            return Some(Cluster { stop: None });
        }
    }
    notice("slurm: no cluster up; running ci/slurm/start.sh");
    let st = Command::new(ci("start.sh"))
        .env("SWEEP_SLURM_STATE", &state)
        .status()
        .expect("run ci/slurm/start.sh");
    if let Ok(reason) = fs::read_to_string(state.join("unavailable")) {
        notice(&format!("SKIP: slurm unavailable ({})", reason.trim()));
        return None;
    }
    assert!(st.success(), "ci/slurm/start.sh failed (see its output)");
    let conf = fs::read_to_string(&available).expect("start.sh wrote the available marker");
    std::env::set_var("SLURM_CONF", conf.trim());
    assert!(sinfo_ok(), "Slurm started but sinfo fails");
    Some(Cluster { stop: Some(state) })
}

/// Waits (bounded) until none of `ids` is pending or running.
fn wait_for(ids: &[String], limit: Duration) {
    let t0 = Instant::now();
    loop {
        let o = Command::new("squeue")
            .args(["-h", "-o", "%F"])
            .output()
            .expect("squeue");
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        let left: Vec<&str> = text
            .lines()
            .map(str::trim)
            .filter(|l| ids.iter().any(|i| i == l))
            .collect();
        if o.status.success() && left.is_empty() {
            return;
        }
        assert!(
            t0.elapsed() < limit,
            "Slurm jobs {left:?} still queued after {limit:?}:\n{}",
            String::from_utf8_lossy(&Command::new("squeue").output().unwrap().stdout)
        );
        std::thread::sleep(Duration::from_millis(300));
    }
}

fn job_ids(dir: &Path, sub: usize) -> (Vec<String>, String) {
    let s = &read_submissions(dir).unwrap().submissions[sub];
    assert!(s.submitted);
    (
        s.arrays.iter().map(|a| a.job_id.clone().unwrap()).collect(),
        s.assemble.as_ref().unwrap().job_id.clone().unwrap(),
    )
}

fn job_files(dir: &Path) -> BTreeMap<String, (u64, i64, i64)> {
    fs::read_dir(dir.join("jobs"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".job"))
        .map(|e| {
            let m = e.metadata().unwrap();
            (
                e.file_name()
                    .to_string_lossy()
                    .trim_end_matches(".job")
                    .to_string(),
                (m.ino(), m.mtime(), m.mtime_nsec()),
            )
        })
        .collect()
}

fn log_of(dir: &Path) -> String {
    let mut s = String::new();
    if let Ok(rd) = fs::read_dir(dir.join("slurm/logs")) {
        let mut v: Vec<_> = rd.flatten().map(|e| e.path()).collect();
        v.sort();
        for p in v {
            s += &format!(
                "--- {}\n{}",
                p.display(),
                fs::read_to_string(&p).unwrap_or_default()
            );
        }
    }
    s
}

#[test]
fn slurm_arrays_end_to_end() {
    let Some(_cluster) = cluster() else { return };
    let t_start = Instant::now();
    // Slurm runs the tasks as root on this machine, and they read/write here.
    let tmp = tempfile::Builder::new()
        .prefix("sweep-slurm-test-")
        .tempdir_in("/tmp")
        .unwrap();

    // --- 1. array + assembly == local run ---------------------------------
    let manifest = tmp.path().join("tiny.json");
    fs::write(&manifest, TINY).unwrap();
    let out = tmp.path().join("cluster");
    let (m, o) = (manifest.to_str().unwrap(), out.to_str().unwrap());
    slurm(&[m, "--out", o, "--submit", "--pack", "2"]).unwrap();
    let subs = read_submissions(&out).unwrap();
    let s = &subs.submissions[0];
    assert_eq!((s.jobs, s.shard_count), (6, 3));
    assert_eq!(s.arrays.len(), 1);
    assert_eq!(s.arrays[0].shards, vec![1, 2, 3]);
    let (arrays, asm) = job_ids(&out, 0);
    let mut all = arrays.clone();
    all.push(asm.clone());
    wait_for(&all, Duration::from_secs(60));
    let ensemble = out.join("slurm_tiny.h5");
    assert!(ensemble.exists(), "no ensemble; logs:\n{}", log_of(&out));
    let lines = status_lines(&out);
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.contains("2/2 jobs finished, completed"))
            .count(),
        3,
        "{lines:#?}\n{}",
        log_of(&out)
    );
    assert!(
        lines
            .iter()
            .any(|l| l.contains(&format!("assembly job {asm}: completed"))),
        "{lines:#?}"
    );
    let local = tmp.path().join("local");
    run_local(&manifest, &local);
    let n = assert_same_data(&ensemble, &local.join("slurm_tiny.h5"));
    notice(&format!(
        "slurm: array {} + assembly {asm}: ensemble bitwise equal to the local run ({n} datasets), {:.1} s",
        arrays[0],
        t_start.elapsed().as_secs_f64()
    ));
    // A local `sweep run` on the cluster's directory assembles, recomputes nothing.
    let before = job_files(&out);
    let err = run_local(&manifest, &out);
    assert!(
        err.contains("0 jobs run now, 6 were already finished"),
        "{err}"
    );
    assert_eq!(job_files(&out), before);

    // --- 1b. split arrays (--max-array-size) with a throttle ----------------
    let out3 = tmp.path().join("split");
    let o3 = out3.to_str().unwrap();
    slurm(&[
        m,
        "--out",
        o3,
        "--submit",
        "--pack",
        "1",
        "--max-array-size",
        "4",
        "--array-limit",
        "2",
    ])
    .unwrap();
    let s3 = read_submissions(&out3).unwrap().submissions[0].clone();
    assert_eq!(
        s3.arrays
            .iter()
            .map(|a| a.shards.clone())
            .collect::<Vec<_>>(),
        vec![vec![1, 2, 3, 4], vec![5, 6]]
    );
    let (arrays3, asm3) = job_ids(&out3, 0);
    let show = Command::new("scontrol")
        .args(["show", "job", &arrays3[0]])
        .output()
        .unwrap();
    let show = String::from_utf8_lossy(&show.stdout).to_string();
    assert!(show.contains("ArrayTaskThrottle=2"), "{show}");
    let mut all3 = arrays3.clone();
    all3.push(asm3);
    wait_for(&all3, Duration::from_secs(60));
    assert_same_data(&out3.join("slurm_tiny.h5"), &local.join("slurm_tiny.h5"));
    notice(&format!(
        "slurm: split arrays {arrays3:?} (max array size 4, %2): ensemble bitwise equal to the local run"
    ));

    // --- 2. scancel one task mid-run, resubmit the rest ---------------------
    // Four elastic jobs of a few seconds each; two tasks of two jobs run side by side.
    let slow = tmp.path().join("slow.json");
    fs::write(
        &slow,
        r#"{"name":"slurm_slow","scene":"free_cooling","dim":2,"L":100,"phi":0.2,"r":1.0,"delta":0,"t_max":1500,"seeds":4}"#,
    )
    .unwrap();
    let out2 = tmp.path().join("cancel");
    let (m2, o2) = (slow.to_str().unwrap(), out2.to_str().unwrap());
    slurm(&[m2, "--out", o2, "--submit", "--pack", "2"]).unwrap();
    let sub1 = read_submissions(&out2).unwrap().submissions[0].clone();
    assert_eq!(sub1.arrays[0].shards, vec![1, 2]);
    let (arrays1, asm1) = job_ids(&out2, 0);
    let a1 = &arrays1[0];
    // Submitting again while the tasks are queued or running adds nothing:
    // their jobs are owned by live tasks.
    slurm(&[m2, "--out", o2, "--submit", "--pack", "2"]).unwrap();
    assert_eq!(read_submissions(&out2).unwrap().submissions.len(), 1);
    // Task 1 (shard 2/2) owns two jobs; cancel it once its first one is done.
    let list = sweep::slurm::read_job_list(&out2.join("slurm/tasks/001/2.txt")).unwrap();
    assert_eq!(list.len(), 2);
    let t0 = Instant::now();
    while !out2.join("jobs").join(format!("{}.job", list[0])).exists()
        && !out2.join("jobs").join(format!("{}.job", list[1])).exists()
    {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "task 1 finished nothing in 60 s; logs:\n{}",
            log_of(&out2)
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let st = Command::new("scancel")
        .arg(format!("{a1}_1"))
        .status()
        .unwrap();
    assert!(st.success());
    let mut all1 = arrays1.clone();
    all1.push(asm1.clone());
    wait_for(&all1, Duration::from_secs(90));
    let first = job_files(&out2);
    let missing: Vec<String> = read_submissions(&out2).unwrap().submissions[0].arrays[0]
        .shards
        .iter()
        .flat_map(|s| {
            sweep::slurm::read_job_list(&out2.join(format!("slurm/tasks/001/{s}.txt"))).unwrap()
        })
        .filter(|id| !first.contains_key(id))
        .collect();
    assert_eq!(
        missing.len(),
        1,
        "the cancelled task should have left exactly its second job (jobs too fast?); logs:\n{}",
        log_of(&out2)
    );
    assert!(!out2.join("slurm_slow.h5").exists());
    let lines = status_lines(&out2);
    let text = lines.join("\n");
    assert!(
        text.contains(&format!(
            "task {a1}_1 shard 2/2: 1/2 jobs finished, cancelled"
        )),
        "{text}"
    );
    assert!(
        text.contains(&format!(
            "task {a1}_0 shard 1/2: 2/2 jobs finished, completed"
        )),
        "{text}"
    );
    assert!(
        text.contains(&format!("assembly job {asm1}: failed")),
        "{text}"
    );
    assert!(text.contains("resubmit only those with"), "{text}");
    notice(&format!(
        "slurm: after scancel of {a1}_1:\n  {}",
        lines.join("\n  ")
    ));

    slurm(&[m2, "--out", o2, "--submit", "--pack", "2"]).unwrap();
    let sub2 = read_submissions(&out2).unwrap().submissions[1].clone();
    assert_eq!(sub2.id, "002");
    assert_eq!(sub2.jobs, 1);
    let owned: Vec<String> = sub2
        .arrays
        .iter()
        .flat_map(|a| a.shards.clone())
        .flat_map(|s| {
            sweep::slurm::read_job_list(&out2.join(format!("slurm/tasks/002/{s}.txt"))).unwrap()
        })
        .collect();
    assert_eq!(
        owned, missing,
        "the resubmission covers exactly the missing jobs"
    );
    let (arrays2, asm2) = job_ids(&out2, 1);
    let mut all2 = arrays2.clone();
    all2.push(asm2.clone());
    wait_for(&all2, Duration::from_secs(60));
    let after = job_files(&out2);
    assert_eq!(after.len(), 4, "logs:\n{}", log_of(&out2));
    for (id, meta) in &first {
        assert_eq!(
            after.get(id),
            Some(meta),
            "job file {id} was rewritten by the resubmission"
        );
    }
    assert!(
        out2.join("slurm_slow.h5").exists(),
        "logs:\n{}",
        log_of(&out2)
    );
    let lines = status_lines(&out2);
    assert!(
        lines
            .iter()
            .any(|l| l.contains(&format!("assembly job {asm2}: completed"))),
        "{lines:#?}"
    );
    assert!(
        !lines.iter().any(|l| l.contains("resubmit only")),
        "{lines:#?}"
    );
    let local2 = tmp.path().join("local2");
    run_local(&slow, &local2);
    assert_same_data(&out2.join("slurm_slow.h5"), &local2.join("slurm_slow.h5"));
    notice(&format!(
        "slurm: resubmission {} ran only {:?}; old job files untouched; ensemble bitwise equal to local; total {:.1} s",
        arrays2[0],
        missing,
        t_start.elapsed().as_secs_f64()
    ));
}
