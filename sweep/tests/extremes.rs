//! Extreme cases (issue 10), driven through the real `sweep` binary on real
//! manifests. Every case must either complete with finite, validated output
//! or stop within bounded time with a specific error (non-zero exit, a
//! message naming the cause and a remedy); never hang, panic, or write NaN
//! or infinity. Every ensemble written is opened with h5py (when installed)
//! and with the crate's reader, and every float dataset and attribute must
//! be finite. Each case prints `CASE <name>: <outcome> in <s> s`; the table
//! in docs/extremes.md was made from them (`-- --nocapture`).
//!
//! The long-run energy drift (10^8 collisions) is an ignored engine test:
//! `engine/tests/long_run_drift.rs`.

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use sweep::store::{read_ensemble, Ensemble, PointData};

/// No case may take longer than this (a hang guard, far above any case's cost).
const TIMEOUT: Duration = Duration::from_secs(120);

struct Outcome {
    ok: bool,
    stderr: String,
    stdout: String,
    seconds: f64,
    out: PathBuf,
    _tmp: tempfile::TempDir,
}

impl Outcome {
    fn ensemble(&self, name: &str) -> Ensemble {
        let path = self.out.join(format!("{name}.h5"));
        assert_finite_h5(&path);
        let e = read_ensemble(&path).unwrap_or_else(|e| panic!("{e}"));
        for p in &e.points {
            assert_point_finite(p);
        }
        e
    }

    fn refused_with(&self, needles: &[&str]) {
        assert!(!self.ok, "accepted:\n{}", self.stderr);
        assert!(
            self.stderr.contains("Error: "),
            "no `Error: ` line:\n{}",
            self.stderr
        );
        assert!(!self.stderr.contains("panicked"), "panic:\n{}", self.stderr);
        for n in needles {
            assert!(
                self.stderr.contains(n),
                "expected `{n}` in:\n{}",
                self.stderr
            );
        }
    }

    fn completed(&self) {
        assert!(self.ok, "failed:\n{}", self.stderr);
    }
}

/// Runs `sweep <verb> MANIFEST [args]` (`--out DIR --jobs 1 --plain` for
/// run) with the environment `env`, bounded by [`TIMEOUT`].
fn sweep_env(
    case: &str,
    verb: &str,
    manifest: &str,
    args: &[&str],
    env: &[(&str, &str)],
) -> Outcome {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m.json");
    std::fs::write(&m, manifest).unwrap();
    let out = tmp.path().join("out");
    let mut cmd = Command::cargo_bin("sweep").unwrap();
    cmd.arg(verb).arg(&m);
    if verb == "run" {
        cmd.arg("--out").arg(&out).arg("--plain");
        if !args.contains(&"--jobs") {
            cmd.args(["--jobs", "1"]);
        }
    }
    cmd.args(args).timeout(TIMEOUT).env_remove("SWEEP_MEMORY");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let t0 = Instant::now();
    let o = cmd.output().unwrap();
    let seconds = t0.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(
        seconds < TIMEOUT.as_secs_f64() - 1.0,
        "{case}: killed after {seconds:.0} s (a hang?):\n{stderr}"
    );
    let outcome = if o.status.success() {
        "completed"
    } else {
        "refused"
    };
    eprintln!("CASE {case}: {outcome} in {seconds:.2} s");
    if !o.status.success() {
        eprintln!("CASE {case}: {}", stderr.lines().last().unwrap_or(""));
    }
    Outcome {
        ok: o.status.success(),
        stderr,
        stdout: String::from_utf8_lossy(&o.stdout).to_string(),
        seconds,
        out,
        _tmp: tmp,
    }
}

fn run(case: &str, manifest: &str) -> Outcome {
    sweep_env(case, "run", manifest, &[], &[])
}

fn check(case: &str, manifest: &str) -> Outcome {
    sweep_env(case, "check", manifest, &["--no-measure"], &[])
}

/// Every observable, histogram and per-realization float of a point is finite.
fn assert_point_finite(p: &PointData) {
    let floats = p
        .time
        .iter()
        .chain(&p.initial_collision_time)
        .chain(&p.wall_seconds);
    for x in floats {
        assert!(x.is_finite(), "point {}: non-finite metadata", p.id);
    }
    for o in &p.observables {
        for x in o
            .mean
            .iter()
            .chain(&o.stderr)
            .chain(o.realizations.iter().flatten())
        {
            assert!(x.is_finite(), "point {}: {} holds {x}", p.id, o.name);
        }
        assert!(o.realizations.iter().all(|r| r.len() == p.time.len()));
    }
    for h in &p.histograms {
        let all = h
            .edges
            .iter()
            .chain(h.mean.iter().flatten())
            .chain(h.stderr.iter().flatten())
            .chain(h.realizations.iter().flatten().flatten());
        for x in all {
            assert!(
                x.is_finite(),
                "point {}: histogram {} holds {x}",
                p.id,
                h.name
            );
        }
    }
    assert_eq!(p.samples_reached.len(), p.n_realizations());
    assert_eq!(
        p.samples_reached.iter().min().copied(),
        Some(p.time.len() as u64),
        "point {}: time axis is not the common prefix",
        p.id
    );
    assert_eq!(p.stops.len(), p.n_realizations());
}

/// h5py (a reader no one here wrote): every float dataset and attribute is finite.
fn assert_finite_h5(path: &Path) {
    const SCRIPT: &str = r#"
import sys
import h5py, numpy as np
bad, n = [], [0]
def visit(name, obj):
    if isinstance(obj, h5py.Dataset) and obj.dtype.kind == "f":
        n[0] += 1
        if not np.all(np.isfinite(obj[...])):
            bad.append(name)
    for k, v in obj.attrs.items():
        a = np.asarray(v)
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            bad.append(f"{name}@{k}")
with h5py.File(sys.argv[1], "r") as f:
    visit("/", f)
    f.visititems(visit)
if bad:
    sys.exit("non-finite: " + ", ".join(bad))
if n[0] == 0:
    sys.exit("no float dataset")
print(f"finite: {n[0]} float datasets")
"#;
    let have = std::process::Command::new("python3")
        .args(["-c", "import h5py"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        eprintln!("SKIPPED the h5py finiteness check: python3 with h5py not available");
        return;
    }
    let o = std::process::Command::new("python3")
        .args(["-c", SCRIPT])
        .arg(path)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}: {}{}",
        path.display(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn series<'a>(p: &'a PointData, name: &str) -> &'a [Vec<f64>] {
    &p.observable(name)
        .unwrap_or_else(|| panic!("no {name} in point {}", p.id))
        .realizations
}

fn max_relative_deviation(rows: &[Vec<f64>], reference: f64) -> f64 {
    rows.iter()
        .flatten()
        .map(|x| ((x - reference) / reference).abs())
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------
// Restitution.

#[test]
fn perfectly_inelastic_r_0_completes() {
    // Dilute 2D and 3D, and the dense 2D clusters that used to loop at one
    // instant on a round-off approach (engine/tests/issue_10_round_off_approach.rs).
    let o = run(
        "r = 0 (delta = 1e-4), 2D phi 0.2 / 3D phi 0.2 / 2D phi 0.5",
        r#"{"name": "r0", "scene": "free_cooling", "r": 0, "delta": 1e-4, "t_max": 200,
            "samples": 20, "seeds": 2,
            "points": [{"dim": 2, "L": 20, "phi": 0.2}, {"dim": 3, "L": 8, "phi": 0.2},
                       {"dim": 2, "L": 20, "phi": 0.5}]}"#,
    );
    o.completed();
    for p in &o.ensemble("r0").points {
        let t = &p.observable("T").unwrap().mean;
        assert!((t[0] - 1.0).abs() < 1e-12);
        assert!(t.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)), "T rose");
        assert!(*t.last().unwrap() < 0.1, "r = 0 barely cooled: {t:?}");
    }
}

#[test]
fn elastic_r_1_conserves_energy() {
    let o = run(
        "r = 1, 2D and 3D",
        r#"{"name": "r1", "scene": "free_cooling", "r": 1, "t_max": 200, "samples": 20, "seeds": 2,
            "points": [{"dim": 2, "L": 20, "phi": 0.3}, {"dim": 3, "L": 8, "phi": 0.3}]}"#,
    );
    o.completed();
    for p in &o.ensemble("r1").points {
        let dev = max_relative_deviation(series(p, "T"), 1.0);
        assert!(dev < 1e-10, "elastic T drifted by {dev}");
        assert!(p.collisions.iter().all(|&c| c > 10_000));
    }
}

#[test]
fn inelastic_collapse_is_detected_and_named() {
    let o = run(
        "r0 = 0.1, delta = 0 (collapse)",
        r#"{"name": "collapse", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.5, "r": 0.1,
            "delta": 0, "t_max": 10000, "samples": 20, "seeds": 1}"#,
    );
    o.refused_with(&[
        "inelastic collapse possible",
        "inelastic collapse at t =",
        "raise delta",
    ]);
    assert!(!o.out.join("collapse.h5").exists());
}

#[test]
fn very_small_and_very_large_sigma() {
    let o = run(
        "sigma = 0.2 and 50 (r0 = 0.1, delta = 1e-2)",
        r#"{"name": "sigma", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.3, "r": 0.1,
            "delta": 1e-2, "sigma": [0.2, 50], "t_max": 2000, "samples": 20, "seeds": 2}"#,
    );
    o.completed();
    let e = o.ensemble("sigma");
    let last: Vec<f64> = e
        .points
        .iter()
        .map(|p| *p.observable("T").unwrap().mean.last().unwrap())
        .collect();
    assert!(last.iter().all(|&t| t < 0.05 && t > 0.0), "{last:?}");
    for p in &e.points {
        let t = &p.observable("T").unwrap().mean;
        assert!(
            t.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)),
            "T rose: {t:?}"
        );
    }
}

#[test]
fn delta_above_every_relative_speed_is_elastic() {
    let o = run(
        "delta = 1e3 (above every speed), sigma inf and 50",
        r#"{"name": "bigdelta", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.3, "r": 0.1,
            "delta": 1000, "sigma": ["inf", 50], "t_max": 200, "samples": 20, "seeds": 2}"#,
    );
    o.completed();
    for p in &o.ensemble("bigdelta").points {
        let dev = max_relative_deviation(series(p, "T"), 1.0);
        assert!(
            dev < 1e-10,
            "sigma {:?}: T drifted by {dev}",
            p.params["sigma"]
        );
    }
}

// ---------------------------------------------------------------------------
// Rough particles.

#[test]
fn rough_beta_plus_and_minus_one_conserve_total_energy() {
    let o = run(
        "rough r = 1, beta = +1 / -1 / -0.999, 2D and 3D",
        r#"{"name": "rough", "scene": "free_cooling", "r": 1, "beta": [1, -1, -0.999],
            "t_max": 100, "samples": 20, "seeds": 2,
            "points": [{"dim": 2, "L": 14, "phi": 0.3}, {"dim": 3, "L": 7, "phi": 0.3}]}"#,
    );
    o.completed();
    for p in &o.ensemble("rough").points {
        let d = p.param_f64("dim").unwrap();
        let beta = p.param_f64("beta").unwrap();
        if beta == -1.0 {
            // Spins never change: run as smooth particles, no K stored; the
            // translational energy alone is conserved.
            assert!(p.observable("K").is_none() && p.notes.contains("beta = -1"));
            let t = series(p, "T");
            let dev = max_relative_deviation(t, t[0][0]);
            assert!(dev < 1e-10, "beta -1: T drifted by {dev}");
            continue;
        }
        let (t, k) = (series(p, "T"), series(p, "K"));
        // Energy per particle: D/2 T + (2D - 3)/2 K (physics.md section 7).
        let e: Vec<Vec<f64>> = t
            .iter()
            .zip(k)
            .map(|(t, k)| {
                t.iter()
                    .zip(k)
                    .map(|(t, k)| 0.5 * d * t + 0.5 * (2.0 * d - 3.0) * k)
                    .collect()
            })
            .collect();
        let dev = max_relative_deviation(&e, e[0][0]);
        if beta.abs() == 1.0 {
            assert!(dev < 1e-10, "beta {beta}: T + K drifted by {dev}");
        } else {
            // beta = -0.999 loses (1 - beta^2) of the tangential energy per collision.
            assert!(dev > 1e-4 && dev < 0.5, "beta {beta}: {dev}");
        }
        assert!(series(p, "K_over_T").iter().flatten().all(|x| *x >= 0.0));
    }
}

#[test]
fn rough_perfectly_inelastic_dense_completes_or_stops_with_a_remedy() {
    // r = 0 with beta = -0.999 at phi = 0.5 can form touching clusters that
    // keep colliding (each touch transfers a finite tangential impulse,
    // whatever the normal speed). Whether one forms depends on the seed:
    // the run either completes, or stops within bounded time saying what
    // to change.
    let o = run(
        "rough r = 0, beta = -0.999, 2D phi 0.5 (touching clusters)",
        r#"{"name": "roughr0", "scene": "free_cooling", "dim": 2, "L": 12, "phi": 0.5, "r": 0,
            "beta": -0.999, "delta": 1e-4, "t_max": 100, "samples": 20, "seeds": 3}"#,
    );
    if o.ok {
        o.ensemble("roughr0");
    } else {
        o.refused_with(&[
            "inelastic collapse at t =",
            "raise r, raise delta or lower phi",
        ]);
    }
}

// ---------------------------------------------------------------------------
// Densities.

#[test]
fn very_dilute_gas() {
    let o = run(
        "phi = 1e-4 (2D L = 300: N = 11; 3D L = 300: N = 5157)",
        r#"{"name": "dilute", "scene": "free_cooling", "L": 300, "phi": 1e-4, "r": 0.5,
            "delta": 1e-4, "t_max": 1000, "samples": 20, "seeds": 2,
            "points": [{"dim": 2}, {"dim": 3}]}"#,
    );
    o.completed();
    let e = o.ensemble("dilute");
    assert_eq!(e.points[1].n_particles, 5157);
    assert!(e.points[1].collisions.iter().all(|&c| c > 1000));
}

/// Realizations of one point may judge their start differently (here 3D
/// phi = 0.45, just below freezing: some melted, some not yet); the point's
/// notes then say how many gave each (an audit read both verdicts in one
/// point's notes without knowing whose they were).
#[test]
fn notes_given_by_some_realizations_are_counted() {
    let o = run(
        "phi = 0.45 (3D, L = 12), 8 seeds from a lattice",
        r#"{"name": "d45", "scene": "free_cooling", "r": 1, "t_max": 1.6, "t_first": 0.1,
            "samples": 5, "seeds": 8, "dim": 3, "L": 12, "phi": 0.45}"#,
    );
    o.completed();
    let notes = o.ensemble("d45").points[0].notes.clone();
    let counts: Vec<usize> = notes
        .lines()
        .filter_map(|l| l.strip_suffix(" of 8 realizations]"))
        .map(|l| l.rsplit('[').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(counts.len(), 2, "{notes}");
    assert_eq!(counts.iter().sum::<usize>(), 8, "{notes}");
    assert!(
        notes.contains("melted by 20") && notes.contains("not yet"),
        "{notes}"
    );
}

#[test]
fn dense_starts_from_a_lattice() {
    let o = run(
        "phi = 0.55 (3D, L = 8) and 0.8 (2D, L = 16) from a lattice",
        r#"{"name": "dense", "scene": "free_cooling", "r": 0.9, "delta": 1e-4, "t_max": 10,
            "samples": 10, "seeds": 2,
            "points": [{"dim": 3, "L": 8, "phi": 0.55}, {"dim": 2, "L": 16, "phi": 0.8}]}"#,
    );
    o.completed();
    for p in &o.ensemble("dense").points {
        assert!(p.notes.contains("started from a lattice"), "{}", p.notes);
    }
    // A lattice cannot hold this N in this box: refused up front, naming phi.
    let o = check(
        "phi = 0.63 in 3D, L = 8 (no lattice fits)",
        r#"{"name": "nolattice", "scene": "free_cooling", "dim": 3, "L": 8, "phi": 0.63,
            "r": 0.9, "delta": 1e-4, "t_max": 10, "seeds": 1}"#,
    );
    o.refused_with(&[
        "phi = 0.63 is not allowed",
        "N = 616",
        "lower phi or change L",
    ]);
}

#[test]
fn above_close_packing_is_refused_naming_phi() {
    let o = check(
        "phi above close packing (0.83 in 2D, 0.65 in 3D)",
        r#"{"name": "cp", "scene": "free_cooling", "r": 0.9, "delta": 1e-4, "t_max": 10, "seeds": 1,
            "points": [{"dim": 2, "L": 10, "phi": 0.83}, {"dim": 3, "L": 10, "phi": 0.65}]}"#,
    );
    o.refused_with(&[
        "phi = 0.83 is not allowed: 0 < phi < 0.82 (random close packing in 2D)",
        "phi = 0.65 is not allowed: 0 < phi < 0.64 (random close packing in 3D)",
        "nothing was run",
    ]);
}

// ---------------------------------------------------------------------------
// Box sizes.

#[test]
fn tiny_boxes_with_two_particles() {
    // L below three cell widths: one cell, every periodic image tried
    // (engine/tests/issue_10_tiny_box_images.rs).
    let o = run(
        "N = 2 in L = 2.5 (2D, 3D) and L = 2.9 (2D), r = 1 and 0.5",
        r#"{"name": "tiny", "scene": "free_cooling", "r": [1, 0.5], "delta": 1e-4, "t_max": 100,
            "samples": 20, "seeds": 2, "clusters": true, "velocity_distribution": true,
            "points": [{"dim": 2, "L": 2.5, "phi": 0.25}, {"dim": 3, "L": 2.5, "phi": 0.067},
                       {"dim": 2, "L": 2.9, "phi": 0.2}]}"#,
    );
    o.completed();
    for p in &o.ensemble("tiny").points {
        assert_eq!(p.n_particles, 2);
        // Elastic: the Sinai-billiard rate, ~1-2 collisions per unit time
        // here (before the fix: none after the first).
        let elastic = p.param_f64("r") == Some(1.0);
        let least = if elastic { 40 } else { 2 };
        assert!(
            p.collisions.iter().all(|&c| c > least),
            "{:?} {:?}",
            p.params,
            p.collisions
        );
        if elastic {
            assert!(max_relative_deviation(series(p, "T"), 1.0) < 1e-10);
        }
    }
}

/// N = 10^7, 2.2 x 10^9 and 10^10 in 3D: the memory is decided before any
/// work, and only what fits is accepted.
#[test]
fn huge_boxes_are_decided_up_front() {
    const M: &str = r#"{"name": "huge", "scene": "free_cooling", "dim": 3, "L": LL, "phi": 0.2,
        "r": 0.9, "delta": 1e-4, "t_max": 1, "seeds": 2}"#;
    // 10^10 particles: beyond 32-bit indices, and the memory is named.
    for verb in ["check", "run"] {
        let o = sweep_env(
            &format!("N = 1e10 in 3D ({verb})"),
            verb,
            &M.replace("LL", "2970"),
            if verb == "check" {
                &["--no-measure"]
            } else {
                &[]
            },
            &[],
        );
        o.refused_with(&["L = 2970 is not allowed", "N = 1.001e10", "TB of memory"]);
        assert!(o.seconds < 10.0, "not refused up front: {} s", o.seconds);
        assert!(!o.out.exists(), "a refused run created its directory");
    }
    // 2.2 x 10^9 particles: indexable, but ~550 GB do not fit in 24 GiB.
    let o = sweep_env(
        "N = 2.2e9 in 3D, 24 GiB",
        "run",
        &M.replace("LL", "1800"),
        &[],
        &[("SWEEP_MEMORY", "24G")],
    );
    o.refused_with(&[
        "not enough memory; nothing was run",
        "N = 2.228e9 particles need about",
        "GB per job",
        // As written (G = GiB), then in the unit of the estimate.
        "only 24 GiB = 25.8 GB is available (SWEEP_MEMORY)",
    ]);
    assert!(!o.out.exists());
    // 10^7 particles: about 2.5 GB per job, which fits in 24 GiB: accepted.
    let o = sweep_env(
        "N = 1e7 in 3D, 24 GiB (check)",
        "check",
        &M.replace("LL", "294"),
        &["--no-measure", "--json"],
        &[("SWEEP_MEMORY", "24G")],
    );
    o.completed();
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    let need = v["memory_bytes_largest_job"].as_f64().unwrap();
    assert!((2.0e9..3.5e9).contains(&need), "{need}");
    assert_eq!(v["points"][0]["N"], 9706739);
    // ... but not in 1 GiB: refused before any work.
    let o = sweep_env(
        "N = 1e7 in 3D, 1 GiB (run)",
        "run",
        &M.replace("LL", "294"),
        &[],
        &[("SWEEP_MEMORY", "1G")],
    );
    o.refused_with(&[
        "not enough memory",
        "N = 9.707e6 particles",
        "1 GiB = 1.1 GB is available",
    ]);
    assert!(o.seconds < 10.0 && !o.out.exists());
}

#[test]
fn jobs_that_fit_one_by_one_run_one_by_one() {
    // Two jobs of ~127 MB each (64 MB of it the process's baseline, shared)
    // with 150 MiB available: one at a time.
    let o = sweep_env(
        "2 jobs of 127 MB, 150 MiB available, --jobs 2",
        "run",
        r#"{"name": "mem", "scene": "free_cooling", "dim": 2, "L": 1000, "phi": 0.2, "r": 0.9,
            "delta": 1e-4, "t_max": 0.05, "samples": 5, "seeds": 2}"#,
        &["--jobs", "2"],
        &[("SWEEP_MEMORY", "150M")],
    );
    o.completed();
    assert!(
        o.stderr
            .contains("running at most 1 job at once instead of 2: a job needs up to"),
        "{}",
        o.stderr
    );
    o.ensemble("mem");
}

// ---------------------------------------------------------------------------
// Early ends: aggregation, explosions, collision limits.

#[test]
fn aggregation_down_to_a_single_particle() {
    let o = run(
        "aggregation to one particle (2D, N = 5)",
        r#"{"name": "agg1", "scene": "aggregation", "dim": 2, "L": 6, "phi": 0.1, "t_max": 1e4,
            "samples": 30, "seeds": 3, "velocity_distribution": true, "rotation": [false, true]}"#,
    );
    o.completed();
    for p in &o.ensemble("agg1").points {
        // The single particle's state is frozen: the series run to t_max.
        assert_eq!(p.time.len(), 31);
        assert!(
            p.stops.iter().all(|s| s == "SingleParticle"),
            "{:?}",
            p.stops
        );
        let s = series(p, "S");
        assert!(s.iter().all(|r| *r.last().unwrap() == 1.0));
        // At rest (zero total momentum): T is exactly 0, not round-off,
        // so that `sweep fit` names it instead of fitting it.
        let t = series(p, "T");
        assert!(t.iter().all(|r| *r.last().unwrap() == 0.0), "{t:?}");
        assert!(
            p.notes.contains("a single particle was left"),
            "{}",
            p.notes
        );
    }
}

#[test]
fn aggregation_to_an_aggregate_spanning_half_the_box() {
    let o = run(
        "aggregation to an aggregate > L/2 (3D, L = 12, phi = 0.25)",
        r#"{"name": "agg2", "scene": "aggregation", "dim": 3, "L": 12, "phi": 0.25, "t_max": 1e3,
            "samples": 30, "seeds": 3, "rotation": true}"#,
    );
    o.completed();
    let e = o.ensemble("agg2");
    let p = &e.points[0];
    assert!(
        p.stops.iter().all(|s| s == "AggregateSpansBox"),
        "{:?}",
        p.stops
    );
    assert!(p.time.len() < 31);
    assert!(p.samples_reached.iter().any(|&n| n as usize > p.time.len()));
}

#[test]
fn explosion_front_reaching_the_boundary() {
    let o = run(
        "explosion front at the boundary (2D L = 20, 3D L = 14)",
        r#"{"name": "front", "scene": "explosion", "r": [1, 0.5], "t_max": 1000, "samples": 20,
            "seeds": 2, "points": [{"dim": 2, "L": 20}, {"dim": 3, "L": 14}]}"#,
    );
    o.completed();
    for p in &o.ensemble("front").points {
        assert!(
            p.stops.iter().all(|s| s == "FrontReachedBoundary"),
            "{:?}",
            p.stops
        );
        assert!(p.time.len() < 21 && p.time.len() >= 2, "{:?}", p.time);
        let r = &p.observable("R").unwrap().mean;
        assert!(r.iter().all(|&x| x >= 0.0));
    }
}

/// The reviewer's case: the viscoelastic explosion in a box far too small
/// for t_max. `check` warns, the run stops at the boundary like the hard
/// explosion (it used to go on to t_max with a note), and the point keeps
/// the samples every realization reached.
#[test]
fn viscoelastic_front_reaching_the_boundary() {
    let manifest = r#"{"name": "visc3", "scene": "viscoelastic_explosion", "dim": 2, "L": 50,
        "phi": 0.2, "t_max": 1000, "t_first": 0.5, "samples": 20, "seeds": 2}"#;
    let o = check("viscoelastic front at the boundary: check", manifest);
    o.completed();
    assert!(
        o.stderr
            .contains("warning: viscoelastic explosion with L = 50: the front can get")
            && o.stderr.contains("stops cleanly there"),
        "{}",
        o.stderr
    );
    let o = run(
        "viscoelastic front at the boundary (2D L = 50, t_max = 1000)",
        manifest,
    );
    o.completed();
    let e = o.ensemble("visc3");
    let p = &e.points[0];
    assert!(
        p.stops.iter().all(|s| s == "FrontReachedBoundary"),
        "{:?}",
        p.stops
    );
    assert!(p.time.len() < 21 && p.time.len() >= 2, "{:?}", p.time);
    assert!(*p.time.last().unwrap() < 100.0, "{:?}", p.time);
    let n_t = p.time.len() as u64;
    assert_eq!(p.samples_reached.iter().min(), Some(&n_t));
    for name in ["R", "Na", "E", "Pr"] {
        let obs = p.observable(name).unwrap();
        assert_eq!(obs.mean.len(), p.time.len(), "{name}");
        assert!(obs.realizations.iter().all(|r| r.len() == p.time.len()));
    }
    // R grows while the front is inside (it fell at the end when the
    // periodic images met).
    let r = &p.observable("R").unwrap().mean;
    assert!(r.windows(2).all(|w| w[1] >= w[0]), "{r:?}");
    assert!(
        p.notes.contains("the front reached the boundary at t = "),
        "{}",
        p.notes
    );
}

#[test]
fn collision_limit_ends_the_series() {
    let o = run(
        "max_collisions = 2000 (free cooling)",
        r#"{"name": "limit", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.3, "r": 0.9,
            "delta": 1e-4, "t_max": 1000, "samples": 30, "seeds": 2, "max_collisions": 2000}"#,
    );
    o.completed();
    let e = o.ensemble("limit");
    let p = &e.points[0];
    assert!(p.stops.iter().all(|s| s == "CollisionLimit"));
    assert!(p.time.len() < 31 && *p.time.last().unwrap() < 1000.0);
    assert!(p.collisions.iter().all(|&c| c == 2000));
}

// ---------------------------------------------------------------------------
// Viscoelastic stiffness.

#[test]
fn stiff_viscoelastic_step_is_refused_and_a_safe_one_is_stable() {
    let o = check(
        "viscoelastic rho = 1e8, h = 0.05",
        r#"{"name": "ve", "scene": "viscoelastic_explosion", "L": 20, "rho": 1e8, "h": 0.05,
            "t_max": 10, "seeds": 1}"#,
    );
    o.refused_with(&[
        "h = 0.05 is not allowed: h <= 1.041e-5 (a safe step)",
        "contact time t_c = 1.5388e-3",
        "use h = 1.0e-5 or smaller",
    ]);
    let o = run(
        "viscoelastic rho = 1e8, h = 1e-5",
        r#"{"name": "ve", "scene": "viscoelastic_explosion", "L": 20, "phi": 0.4, "rho": 1e8,
            "h": 1e-5, "t_max": 1, "samples": 10, "seeds": 2}"#,
    );
    o.completed();
    let e = o.ensemble("ve");
    let p = &e.points[0];
    // Dissipative contacts: E never grows (stable), and the impulse did collide.
    for en in series(p, "E") {
        assert!(en.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9)), "{en:?}");
        assert!(*en.last().unwrap() > 0.5 * en[0], "{en:?}");
    }
    assert!(
        p.collisions.iter().all(|&c| c > 0),
        "no contact: {:?}",
        p.collisions
    );
}

// ---------------------------------------------------------------------------
// Manifest values.

#[test]
fn non_finite_and_non_numeric_values_are_refused_naming_the_field() {
    let base = r#"{"name": "v", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.2,
        "r": RR, "delta": 1e-4, "t_max": TT, "seeds": 1}"#;
    let cases: &[(&str, &str, &str)] = &[
        ("\"0.5\"", "10", "r = \"0.5\" is not allowed: a number"),
        ("\"nan\"", "10", "r = \"nan\" is not allowed: a number"),
        ("null", "10", "r = null is not allowed: a number"),
        ("true", "10", "r = true is not allowed: a number"),
        ("{}", "10", "r = {} is not allowed: a number"),
        ("[]", "10", "r = [] is not allowed"),
        ("[0.5, null]", "10", "r = null is not allowed"),
        (
            "NaN",
            "10",
            "r = NaN is not allowed: a finite number (NaN is not a JSON number)",
        ),
        (
            "-Infinity",
            "10",
            "r = -Infinity is not allowed: a finite number",
        ),
        (
            "1e999",
            "10",
            "r = 1e999 is not allowed: a finite number (1e999 is beyond the largest",
        ),
        (
            "0.5",
            "1e999",
            "t_max = 1e999 is not allowed: a finite number",
        ),
        ("0.5", "\"inf\"", "t_max = \"inf\" is not allowed: a number"),
        ("0.5", "0", "t_max = 0 is not allowed: t_max > 0 (finite)"),
        ("0.5", "-1", "t_max = -1 is not allowed: t_max > 0 (finite)"),
    ];
    let t0 = Instant::now();
    for (r, t, want) in cases {
        let m = base.replace("RR", r).replace("TT", t);
        for verb in ["check", "run"] {
            let o = sweep_env(
                &format!("r = {r}, t_max = {t} ({verb})"),
                verb,
                &m,
                &[],
                &[],
            );
            o.refused_with(&[want, "nothing was run"]);
            assert!(!o.out.exists(), "a refused run created its directory");
        }
    }
    eprintln!(
        "CASE non-finite and non-numeric values: {} cases refused in {:.2} s",
        cases.len(),
        t0.elapsed().as_secs_f64()
    );
}
