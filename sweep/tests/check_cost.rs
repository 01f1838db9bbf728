//! `sweep check` prices a job as its collisions at the measured rate plus
//! its set-up and sample times, and says under the cost how far the scene's
//! collision count holds. Found with 3D rough spheres at N = 190 986:
//! timing set-up and 2e5 collisions together made the rate 4-9x too low, so
//! a run to t = 5 was estimated at 36 s of CPU; it took 9.8 s.

mod common;

use common::sweep;

fn check_json(manifest: &str, extra: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.json");
    std::fs::write(&m, manifest).unwrap();
    let o = sweep()
        .args(["check", m.to_str().unwrap(), "--json"])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn short_runs_are_priced_by_their_set_up() {
    // 39 657 spheres to t = 0.001: about 90 collisions, 100 samples.
    let m = r#"{"name": "c", "scene": "free_cooling", "dim": 3, "L": 47, "phi": 0.2,
                "r": 0.9, "delta": 1e-4, "beta": 0.5, "seeds": 2, "t_max": 0.001}"#;
    let v = check_json(m, &[]);
    let num = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
    let (work, rate, overhead, cpu) = (
        num("expected_collisions"),
        num("collisions_per_second"),
        num("setup_and_sample_cpu_seconds"),
        num("cpu_seconds"),
    );
    assert!(v["rate_measured"].as_bool().unwrap());
    assert!((cpu - (work / rate + overhead)).abs() <= 1e-9 * cpu, "{v}");
    // The collisions are a small part of such a job.
    assert!(overhead > 10.0 * work / rate, "{v}");
    // The rate is that of `sweep bench` for the same gas, set-up excluded
    // (timed with its set-up it came out 4-9x lower; a factor 3 leaves room
    // for the host's drift between the two measurements).
    let o = sweep()
        .args([
            "bench", "--dim", "3", "--n", "39657", "--phi", "0.2", "--r", "0.9",
        ])
        .args([
            "--delta",
            "1e-4",
            "--beta",
            "0.5",
            "--collisions",
            "200000",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bench: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let bench_rate = bench["collisions_per_second"].as_f64().unwrap();
    assert!(
        rate > bench_rate / 3.0 && rate < 3.0 * bench_rate,
        "check {rate}, bench {bench_rate}"
    );
    // Without a measurement nothing is known of the set-up.
    let v = check_json(m, &["--no-measure"]);
    assert_eq!(v["setup_and_sample_cpu_seconds"].as_f64(), Some(0.0), "{v}");
}

/// Found with a 2D explosion: the note under the cost spoke of clustered
/// free-cooling gases, whatever the scene.
#[test]
fn the_note_under_the_cost_is_the_scenes_own() {
    for (scene, manifest, expected) in [
        (
            "explosion",
            r#"{"name": "e", "scene": "explosion", "L": 40, "r": 0.5, "t_max": 10, "seeds": 1}"#,
            "the front can reach",
        ),
        (
            "aggregation",
            r#"{"name": "a", "scene": "aggregation", "dim": 2, "L": 40, "phi": 0.1, "t_max": 10, "seeds": 1}"#,
            "N - 1 at most",
        ),
        (
            "free_cooling",
            r#"{"name": "f", "scene": "free_cooling", "dim": 2, "L": 40, "phi": 0.1, "r": 0.9, "t_max": 10, "seeds": 1}"#,
            "clustered gases collide far more",
        ),
    ] {
        let out = check_text(manifest, "8G");
        assert!(out.contains(expected), "{scene}: {out}");
        if scene != "free_cooling" {
            assert!(!out.contains("clustered"), "{scene}: {out}");
        }
    }
}

/// Found by a review: aggregation was priced at the gas rate assumed for
/// equal spheres (1e6/s), while growing aggregates collide about 5x slower
/// here, so the shipped aggregation campaigns were estimated at 2.4 s and
/// 3.2 s of CPU against 102 s and 34 s measured. The rate is now measured
/// on the manifest's own aggregation (the first half of one realization).
#[test]
fn aggregation_is_priced_at_its_own_measured_rate() {
    let m = r#"{"name": "a", "scene": "aggregation", "dim": 2, "L": 60, "phi": 0.1,
                "seeds": 2, "t_max": 1000}"#;
    let v = check_json(m, &[]);
    assert!(v["rate_measured"].as_bool().unwrap(), "{v}");
    let rate = v["collisions_per_second"].as_f64().unwrap();
    assert!(rate.is_finite() && rate > 0.0, "{v}");
    let v = check_json(m, &["--no-measure"]);
    assert!(!v["rate_measured"].as_bool().unwrap(), "{v}");
}

/// `sweep check`'s text for `manifest` with `SWEEP_MEMORY` set to `memory`.
fn check_text(manifest: &str, memory: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.json");
    std::fs::write(&m, manifest).unwrap();
    let o = sweep()
        .args(["check", m.to_str().unwrap(), "--no-measure"])
        .env("SWEEP_MEMORY", memory)
        // The cores below, not a worker count from the environment.
        .env_remove("RAYON_NUM_THREADS")
        .env_remove("SLURM_CPUS_PER_TASK")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// Found by a user audit: with room for one job at a time `check` said "up
/// to 1 such jobs at once" and gave the time on all cores.
#[test]
fn the_time_estimate_runs_as_many_jobs_as_fit_in_memory() {
    // Three jobs of about 127 MB (64 MB of it the shared baseline).
    let m = r#"{"name": "mem", "scene": "free_cooling", "dim": 2, "L": 1000, "phi": 0.2, "r": 0.9,
                "delta": 1e-4, "t_max": 100, "samples": 5, "seeds": 3}"#;
    let cost = |text: &str| -> (String, String) {
        let line = text
            .lines()
            .find(|l| l.starts_with("estimated cost: "))
            .unwrap_or_else(|| panic!("{text}"));
        let cpu = line
            .split(" = ")
            .last()
            .unwrap()
            .split(" CPU")
            .next()
            .unwrap();
        let wall = line
            .split(", about ")
            .nth(1)
            .unwrap()
            .split(" on ")
            .next()
            .unwrap();
        (cpu.to_string(), wall.to_string())
    };
    let one = check_text(m, "150M");
    assert!(
        one.contains("150 MiB = 157.3 MB available (SWEEP_MEMORY): up to 1 such job at once"),
        "{one}"
    );
    let (cpu, wall) = cost(&one);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cores > 1 {
        assert!(
            one.contains(", 1 job at a time (as many as fit in memory)"),
            "{one}"
        );
    }
    assert_eq!(wall, cpu, "{one}");
    // With room for all, the time is shared among the cores.
    let all = check_text(m, "8G");
    assert!(
        all.contains("up to ") && !all.contains("at a time (as many as fit"),
        "{all}"
    );
    if cores > 1 && cores <= 3 {
        assert_ne!(cost(&all).1, cpu, "{all}");
    }
}

/// `--json` carries the wall-time estimate of the text (found by a user
/// audit: only the text had it), the workers it assumes and why, and the
/// scene's caveat, flagged where the count can be far too low.
#[test]
fn the_json_has_the_wall_time_estimate_and_its_caveat() {
    let fc = r#"{"name": "c", "scene": "free_cooling", "dim": 2, "L": [12, 16], "phi": 0.15,
                 "r": 0.9, "delta": 1e-4, "t_max": 10, "seeds": 3}"#;
    let run_with = |env: &[(&str, &str)], args: &[&str]| {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.json");
        std::fs::write(&m, fc).unwrap();
        let mut c = sweep();
        c.args(["check", m.to_str().unwrap(), "--json", "--no-measure"])
            .args(args)
            .env_remove("RAYON_NUM_THREADS")
            .env_remove("SLURM_CPUS_PER_TASK")
            .env("SWEEP_MEMORY", "8G");
        for (k, v) in env {
            c.env(k, v);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let run = |env: &[(&str, &str)]| run_with(env, &[]);
    let v = run(&[("RAYON_NUM_THREADS", "4")]);
    let cpu = v["cpu_seconds"].as_f64().unwrap();
    assert_eq!(v["workers"], 4, "{v}");
    assert_eq!(v["workers_from"], "RAYON_NUM_THREADS", "{v}");
    assert!(v["workers_limited_by"].is_null(), "{v}");
    let wall = v["wall_seconds"].as_f64().unwrap_or_else(|| panic!("{v}"));
    assert!((wall - cpu / 4.0).abs() <= 1e-12 * cpu, "{v}");
    assert_eq!(v["may_underestimate"], true, "{v}");
    assert!(
        v["estimate_note"]
            .as_str()
            .is_some_and(|n| n.contains("clustered gases collide far more")),
        "{v}"
    );
    // 6 jobs: 8 workers would idle, so the estimate runs 6.
    let v = run(&[("RAYON_NUM_THREADS", "8")]);
    assert_eq!(v["workers"], 6, "{v}");
    assert_eq!(v["workers_limited_by"], "the plan has no more", "{v}");
    let v = run(&[]);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(v["workers_from"], "cores", "{v}");
    assert_eq!(v["workers"], cores.min(6), "{v}");
    // --jobs, as for `run`, overrides the variables.
    let v = run_with(&[("RAYON_NUM_THREADS", "4")], &["--jobs", "3"]);
    assert_eq!(v["workers"], 3, "{v}");
    assert_eq!(v["workers_from"], "--jobs", "{v}");
    let wall = v["wall_seconds"].as_f64().unwrap();
    assert!((wall - cpu / 3.0).abs() <= 1e-12 * cpu, "{v}");
}

/// `estimate_note` is the text's note, and `may_underestimate` holds where
/// the work can be far above the estimate (free cooling, explosions), not
/// where it is counted or bounded (aggregation, viscoelastic explosions).
#[test]
fn every_scene_has_its_note_and_flag_in_the_json() {
    let dir = tempfile::tempdir().unwrap();
    for (scene, manifest, flag) in [
        (
            "explosion",
            r#"{"name": "e", "scene": "explosion", "L": 40, "r": 0.5, "t_max": 10, "seeds": 1}"#,
            true,
        ),
        (
            "aggregation",
            r#"{"name": "a", "scene": "aggregation", "dim": 2, "L": 40, "phi": 0.1, "t_max": 10, "seeds": 1}"#,
            false,
        ),
        (
            "viscoelastic_explosion",
            r#"{"name": "v", "scene": "viscoelastic_explosion", "L": 30, "t_max": 1, "seeds": 1}"#,
            false,
        ),
    ] {
        let m = dir.path().join(format!("{scene}.json"));
        std::fs::write(&m, manifest).unwrap();
        let run = |json: bool| {
            let mut c = sweep();
            c.args(["check", m.to_str().unwrap(), "--no-measure"]);
            if json {
                c.arg("--json");
            }
            let o = c.output().unwrap();
            assert!(
                o.status.success(),
                "{scene}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            String::from_utf8_lossy(&o.stdout).to_string()
        };
        let v: serde_json::Value = serde_json::from_str(&run(true)).unwrap();
        assert_eq!(v["may_underestimate"], flag, "{scene}: {v}");
        let note = v["estimate_note"]
            .as_str()
            .unwrap_or_else(|| panic!("{scene}: {v}"));
        assert!(run(false).contains(&format!("({note}.")), "{scene}: {note}");
        assert!(v["wall_seconds"].as_f64().is_some(), "{scene}: {v}");
    }
}

/// A cut-off delta that Haff's law reaches before t_max is said (the
/// collisions go on, elastic, and the estimate can be many times too low;
/// an audit measured 61x at delta = 5); one that is not reached is not.
#[test]
fn a_cut_off_reached_before_t_max_is_said() {
    let m = r#"{"name": "cut", "scene": "free_cooling", "dim": 3, "L": 29.7, "phi": 0.02, "r": 0.7,
                "delta": [0.5, 5, 1e-4], "t_max": 20000, "samples": 20, "seeds": 1}"#;
    let text = check_text(m, "8G");
    assert!(
        text.contains("the thermal speed falls below delta before t_max at 2 of 3 points")
            && text.contains("(from t = 0.000e0)"),
        "{text}"
    );
    let v = check_json(m, &["--no-measure"]);
    let at: Vec<Option<f64>> = v["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["cut_off_reached_at"].as_f64())
        .collect();
    // delta = 1e-4 is not reached by t_max: null there only.
    assert_eq!(at.iter().filter(|t| t.is_none()).count(), 1, "{at:?}");
    assert!(at.contains(&Some(0.0)), "{at:?}");
}
