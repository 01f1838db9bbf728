//! The default number of workers of `sweep run` (and the workers `sweep
//! check` assumes) honours `RAYON_NUM_THREADS`, then `SLURM_CPUS_PER_TASK`
//! (found by a user audit: both were ignored, so a cluster node's job ran a
//! thread per core of the node), refuses an unusable value by name before
//! any work, and `--jobs` takes precedence over both. Results are bitwise
//! identical for any worker count (`runner.rs`), so only speed is at stake.

mod common;

use assert_cmd::Command;
use common::{refused, s};

/// 4 tiny jobs (2 points x 2 seeds).
const TINY: &str = r#"{
  "name": "tiny", "scene": "free_cooling", "dim": 2, "L": [12, 16], "phi": 0.15,
  "r": 0.9, "delta": 1e-4, "t_max": 10, "samples": 5, "seeds": 2
}"#;

/// `sweep` with neither worker variable set (whatever the test's own
/// environment holds).
fn sweep() -> Command {
    let mut c = common::sweep();
    c.env_remove("RAYON_NUM_THREADS")
        .env_remove("SLURM_CPUS_PER_TASK");
    c
}

/// The summary line's "on N workers" of a run of TINY with `env` set.
fn workers_of_run(env: &[(&str, &str)], extra: &[&str]) -> Result<usize, String> {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m.json");
    std::fs::write(&m, TINY).unwrap();
    let out = tmp.path().join("out");
    let mut cmd = sweep();
    cmd.args(["run", s(&m), "--out", s(&out), "--plain"])
        .args(extra);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    if !o.status.success() {
        assert!(
            !out.exists(),
            "a refused run created {}:\n{err}",
            out.display()
        );
        return Err(err);
    }
    let n = err
        .lines()
        .find(|l| l.contains(" collisions in "))
        .and_then(|l| l.rsplit(" on ").next())
        .and_then(|t| t.split(" worker").next())
        .and_then(|t| t.trim().parse().ok())
        .unwrap_or_else(|| panic!("no worker count in:\n{err}"));
    Ok(n)
}

#[test]
fn rayon_num_threads_sets_the_default_workers_and_jobs_wins() {
    assert_eq!(workers_of_run(&[("RAYON_NUM_THREADS", "1")], &[]), Ok(1));
    assert_eq!(workers_of_run(&[("RAYON_NUM_THREADS", "3")], &[]), Ok(3));
    // Slurm's allocation, below RAYON_NUM_THREADS in precedence.
    assert_eq!(workers_of_run(&[("SLURM_CPUS_PER_TASK", "3")], &[]), Ok(3));
    assert_eq!(
        workers_of_run(
            &[("RAYON_NUM_THREADS", "1"), ("SLURM_CPUS_PER_TASK", "3")],
            &[]
        ),
        Ok(1)
    );
    // rayon's own meaning of 0: choose automatically, as if unset.
    assert_eq!(
        workers_of_run(
            &[("RAYON_NUM_THREADS", "0"), ("SLURM_CPUS_PER_TASK", "3")],
            &[]
        ),
        Ok(3)
    );
    // --jobs wins, and an environment it overrides is not read.
    assert_eq!(
        workers_of_run(&[("RAYON_NUM_THREADS", "3")], &["--jobs", "1"]),
        Ok(1)
    );
    assert_eq!(
        workers_of_run(&[("RAYON_NUM_THREADS", "many")], &["--jobs", "2"]),
        Ok(2)
    );
}

#[test]
fn an_unusable_worker_variable_is_refused_by_name_before_any_work() {
    for (var, value) in [
        ("RAYON_NUM_THREADS", "-1"),
        ("RAYON_NUM_THREADS", "four"),
        ("RAYON_NUM_THREADS", "2.5"),
        ("SLURM_CPUS_PER_TASK", "0"),
        ("SLURM_CPUS_PER_TASK", "x"),
    ] {
        let err = workers_of_run(&[(var, value)], &[]).expect_err(var);
        assert!(
            err.starts_with("Error: ")
                && err.contains(&format!("{var} = {value:?}"))
                && err.contains("a whole number of at least 1")
                && err.contains("--jobs"),
            "{var}={value}: {err}"
        );
        // `check` assumes the same workers, so it refuses the same value.
        let tmp = tempfile::tempdir().unwrap();
        let m = tmp.path().join("m.json");
        std::fs::write(&m, TINY).unwrap();
        let err = refused(
            sweep()
                .args(["check", s(&m), "--no-measure"])
                .env(var, value),
        );
        assert!(
            err.contains(&format!("{var} = {value:?}")),
            "check {var}={value}: {err}"
        );
    }
}

#[test]
fn check_assumes_the_workers_run_would_use() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m.json");
    std::fs::write(&m, TINY).unwrap();
    let o = sweep()
        .args(["check", s(&m), "--no-measure", "--json"])
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["workers"], 1, "{v}");
    assert_eq!(v["workers_from"], "RAYON_NUM_THREADS", "{v}");
    let o = sweep()
        .args(["check", s(&m), "--no-measure"])
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("on 1 worker (RAYON_NUM_THREADS)"), "{text}");
}

#[test]
fn run_help_says_where_the_default_comes_from() {
    let o = sweep().args(["run", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(
        help.contains("RAYON_NUM_THREADS") && help.contains("SLURM_CPUS_PER_TASK"),
        "{help}"
    );
}
