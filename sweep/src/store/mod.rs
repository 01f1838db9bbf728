//! Everything persistent: the layout of a sweep directory, the per-job result
//! files, and the HDF5 ensemble file. This module owns every path, dataset
//! and attribute name; other modules use the constants and functions here.
//!
//! ## Sweep directory `DIR` (default `results/<name>/`)
//!
//! ```text
//! DIR/<name>.h5           the ensemble (assembled from the job files; rewritten whole)
//! DIR/jobs/<job-id>.job   one finished realization each (see `job`); the source of truth
//! DIR/jobs/<job-id>.failed the error of a job that failed (rerun next time)
//! DIR/checkpoints/<job-id>.ckpt the latest checkpoint of a running job (see
//!                         `checkpoint`); removed once its job file is written
//! DIR/sweep.json          which points (canonical parameters) and seeds DIR holds
//! DIR/manifest.json       the manifest of the latest run (for status and assemble)
//! DIR/.lock               flock: exclusive for run/assemble, shared for --shard runs
//! ```
//!
//! ## Ensemble file `DIR/<name>.h5`
//!
//! ```text
//! /                               attributes: layout ("granular-sweep/1"), name, scene,
//!                                 manifest (text), manifest_sha256, tool, tool_version,
//!                                 git_commit, git_dirty, rng_algorithm, n_points, point_ids
//! /provenance                     attributes that differ between runs of the same
//!                                 manifest: host, hosts (of the jobs), assembled_at,
//!                                 first_job_started, last_job_finished, cpu_seconds
//!                                 (sum of wall_seconds), resumed_jobs (realizations
//!                                 continued from a checkpoint)
//! /points/<point-id>/             one group per parameter point; attributes: every
//!                                 effective parameter (scene, dim, L, phi, r, delta,
//!                                 sigma [f64, or the string "inf"], t_max, ...), N,
//!                                 params_json, n_realizations, index, notes,
//!                                 stop_reasons (counts), realization_stops (one per
//!                                 realization, row order of `seeds`)
//!     time                        f64 [n_t]   natural units (m = d = 1, T(0) = 1)
//!     seeds                       u64 [n_r]   manifest seeds, ascending (row order below)
//!     engine_seeds                u64 [n_r]   the u64 the engine was seeded with
//!     collisions, events          u64 [n_r]
//!     initial_collision_time      f64 [n_r]
//!     wall_seconds                f64 [n_r]   (volatile: differs between runs; summed
//!                                 over the segments of a resumed realization)
//!     samples_reached             u64 [n_r]   samples each realization reached; `time`
//!                                 and every observable keep the smallest (see below)
//!     <obs>/mean, <obs>/stderr    f64 [n_t]   (attribute kind = "series")
//!     <obs>/realizations          f64 [n_r, n_t]
//!     <hist>/edges                f64 [n_b + 1] (attribute kind = "histogram")
//!     <hist>/mean, <hist>/stderr  f64 [n_t, n_b]
//!     <hist>/realizations         f64 [n_r, n_t, n_b]
//!     snapshots/seed_<s>/<kkkk>/  (explosions with `snapshots` > 0) attribute time;
//!         positions f64 [n, D], active u8 [n] (1 = moving); row k need
//!         not be the same particle in two snapshots (the event-driven
//!         engine re-sorts particles in memory): configurations, not tracks
//! ```
//!
//! **No NaN or infinity is ever written.** A realization whose run ended
//! before t_max (an explosion front at the boundary, an aggregate spanning
//! half the box, `max_collisions`) has series only up to the last sample it
//! really reached. A point keeps the samples that *every* realization
//! reached: `time`, `mean`, `stderr` and `realizations` are truncated there,
//! so the ensemble never averages over the survivors only (which would bias
//! late times towards the realizations that happened to last longest).
//! `samples_reached` and `realization_stops` record how far each got and
//! why; the job files keep each realization's full series. Aggregation
//! down to one particle is not an early end: nothing can change any more,
//! and the engine repeats that exact state to t_max. Observables that would
//! be 0/0 are defined in the engine: K_over_T = 0 when T = 0, kurtosis and
//! a2 = 0 (with an all-zero velocity histogram) when no particle moves
//! relative to the centre of mass, R = 0 with no active particle, cluster
//! ratios 0 with no cluster. A job whose record still holds a non-finite
//! value fails with a message naming the observable instead of being stored.
//!
//! Only the observables a scene produces are stored (e.g. `K` only for rough
//! particles). `stderr` is the sample standard deviation (n - 1) divided by
//! sqrt(n); with a single realization it is 0 (never NaN), and
//! `n_realizations` says how much to trust it.
//!
//! **Determinism.** Every dataset and attribute except the `/provenance`
//! group and the `wall_seconds` datasets is a pure function of the manifest
//! and the code: identical for any `--jobs`, for shards, and after a kill and
//! resume. [`VOLATILE`] lists what comparisons must skip. Object timestamps
//! are switched off so the HDF5 metadata is stable too.

pub mod checkpoint;
pub mod dir;
pub mod h5;
pub mod job;

pub use dir::SweepDir;
pub use h5::{
    ensemble_seeds, missing_at_some, not_an_ensemble_file, observable_names, read_ensemble,
    require_ensemble_file, write_ensemble, Ensemble, HistogramData, Observable, PointData,
    SnapshotData,
};
pub use job::JobRecord;

/// Layout identifier written to the root attribute `layout`.
pub const LAYOUT: &str = "granular-sweep/1";

/// Group of the parameter points.
pub const POINTS: &str = "points";
/// Group of run-dependent provenance.
pub const PROVENANCE: &str = "provenance";

/// Names that are volatile (differ between runs of the same manifest).
pub const VOLATILE: &[&str] = &[PROVENANCE, "wall_seconds"];

/// Dataset and attribute names inside a point group.
pub mod names {
    pub const TIME: &str = "time";
    pub const SEEDS: &str = "seeds";
    pub const ENGINE_SEEDS: &str = "engine_seeds";
    pub const COLLISIONS: &str = "collisions";
    pub const EVENTS: &str = "events";
    pub const INITIAL_COLLISION_TIME: &str = "initial_collision_time";
    pub const WALL_SECONDS: &str = "wall_seconds";
    pub const MEAN: &str = "mean";
    pub const STDERR: &str = "stderr";
    pub const REALIZATIONS: &str = "realizations";
    pub const EDGES: &str = "edges";
    pub const KIND: &str = "kind";
    pub const KIND_SERIES: &str = "series";
    pub const KIND_HISTOGRAM: &str = "histogram";
    pub const PARAMS_JSON: &str = "params_json";
    pub const N_REALIZATIONS: &str = "n_realizations";
    pub const N_PARTICLES: &str = "N";
    pub const INDEX: &str = "index";
    pub const SAMPLES_REACHED: &str = "samples_reached";
    pub const REALIZATION_STOPS: &str = "realization_stops";
    pub const NOTES: &str = "notes";
    pub const STOP: &str = "stop_reasons";
    pub const SNAPSHOTS: &str = "snapshots";
    pub const SEED: &str = "seed";
    pub const SNAPSHOT_TIME: &str = "time";
    pub const POSITIONS: &str = "positions";
    pub const ACTIVE: &str = "active";
}

/// Root attribute names.
pub mod root {
    pub const LAYOUT: &str = "layout";
    pub const NAME: &str = "name";
    pub const SCENE: &str = "scene";
    pub const MANIFEST: &str = "manifest";
    pub const MANIFEST_SHA256: &str = "manifest_sha256";
    pub const TOOL: &str = "tool";
    pub const TOOL_VERSION: &str = "tool_version";
    pub const GIT_COMMIT: &str = "git_commit";
    pub const GIT_DIRTY: &str = "git_dirty";
    pub const RNG_ALGORITHM: &str = "rng_algorithm";
    pub const N_POINTS: &str = "n_points";
    pub const POINT_IDS: &str = "point_ids";
}

/// `/provenance` attribute names.
pub mod prov {
    pub const HOST: &str = "host";
    pub const HOSTS: &str = "hosts";
    pub const ASSEMBLED_AT: &str = "assembled_at";
    pub const FIRST_JOB_STARTED: &str = "first_job_started";
    pub const LAST_JOB_FINISHED: &str = "last_job_finished";
    pub const CPU_SECONDS: &str = "cpu_seconds";
    pub const RESUMED_JOBS: &str = "resumed_jobs";
}

/// `--scale-x foo^1: no point has a parameter foo; the points have: L, N,
/// r`: the refusal of an option (`given` as written) that names a parameter
/// `key` no point has, listing those they have (`known`, in order). Plot's
/// `--scale-x` and collapse's `--group-by` and `--ignore` say it alike.
pub fn no_such_parameter<'a>(
    option: &str,
    given: &str,
    key: &str,
    known: impl IntoIterator<Item = &'a str>,
) -> String {
    format!(
        "{option} {given}: no point has a parameter {key}; the points have: {}",
        known.into_iter().collect::<Vec<_>>().join(", ")
    )
}

/// The series stored with each histogram (engine/src/scenes/extras.rs and
/// aggregation.rs): its moments, which `fit`, `plot` and `collapse` take.
const HISTOGRAM_MOMENTS: &[(&str, &[&str])] = &[
    ("velocity_distribution", &["kurtosis", "a2"]),
    ("mass_distribution", &["M_max", "mean_mass"]),
    (
        "cluster_mass_distribution",
        &[
            "cluster_M_max",
            "cluster_mean_size",
            "cluster_weight_average_size",
        ],
    ),
];

/// What `fit`, `plot` and `collapse` (`command`) say of `histogram` asked
/// for as a series, in a file whose points store the series `stored`: "is
/// a histogram per sample time ...", the advice naming the histogram's
/// moments that are there (it suggested `M_max`, an aggregation series, in a file
/// with `cluster_M_max`; found by a user audit), or else every series.
pub fn histogram_is_not_a_series_in<'a>(
    command: &str,
    histogram: &str,
    stored: impl IntoIterator<Item = &'a str>,
) -> String {
    let stored: std::collections::BTreeSet<&str> = stored.into_iter().collect();
    let moments: Vec<&str> = HISTOGRAM_MOMENTS
        .iter()
        .filter(|(h, _)| *h == histogram)
        .flat_map(|(_, m)| m.iter().copied())
        .filter(|m| stored.contains(m))
        .collect();
    let quoted = |names: Vec<&str>| {
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let advice = if !moments.is_empty() {
        format!("a series such as its moments instead ({})", quoted(moments))
    } else if !stored.is_empty() {
        format!(
            "one of the file's series instead ({})",
            quoted(stored.into_iter().collect())
        )
    } else {
        "a series instead".to_string()
    };
    format!(
        "is a histogram per sample time (a distribution, not a time series): {command} {advice}, \
         or read it with `sweep export FILE --json`"
    )
}

/// Mean, standard error and count of `rows` (each one realization), column
/// by column, summing in row order (deterministic). Rows may be shorter than
/// others (a realization that stopped early, e.g. an explosion front that
/// reached the boundary): column j uses the rows that reach it. With one
/// contributing row stderr is 0, never NaN.
pub fn mean_stderr(rows: &[&[f64]]) -> (Vec<f64>, Vec<f64>) {
    let (m, s, _) = mean_stderr_count(rows);
    (m, s)
}

/// [`mean_stderr`] plus the number of rows contributing to each column.
pub fn mean_stderr_count(rows: &[&[f64]]) -> (Vec<f64>, Vec<f64>, Vec<u64>) {
    let m = rows.iter().map(|r| r.len()).max().unwrap_or(0);
    let mut mean = vec![0.0; m];
    let mut se = vec![0.0; m];
    let mut count = vec![0u64; m];
    for j in 0..m {
        let mut s = 0.0;
        let mut n = 0usize;
        for r in rows.iter().filter(|r| r.len() > j) {
            s += r[j];
            n += 1;
        }
        let mu = s / n as f64;
        mean[j] = mu;
        count[j] = n as u64;
        if n > 1 {
            let mut ss = 0.0;
            for r in rows.iter().filter(|r| r.len() > j) {
                ss += (r[j] - mu) * (r[j] - mu);
            }
            se[j] = (ss / (n - 1) as f64).sqrt() / (n as f64).sqrt();
        }
    }
    (mean, se, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A user audit: the hint named `M_max` (aggregation's) in a file that
    /// stores `cluster_M_max`.
    #[test]
    fn the_histogram_hint_names_the_moments_the_file_stores() {
        let stored = ["T", "cluster_M_max", "cluster_mean_size", "n_clusters"];
        let h = histogram_is_not_a_series_in("plot", "cluster_mass_distribution", stored);
        assert!(
            h.contains("its moments instead (`cluster_M_max`, `cluster_mean_size`)"),
            "{h}"
        );
        assert!(!h.contains("`M_max`") && !h.contains("kurtosis"), "{h}");
        let h = histogram_is_not_a_series_in("collapse", "mass_distribution", ["M_max", "S"]);
        assert!(
            h.contains("collapse a series such as its moments instead (`M_max`)"),
            "{h}"
        );
        // None of its moments stored: the series there are.
        let h = histogram_is_not_a_series_in("fit", "velocity_distribution", ["T"]);
        assert!(h.contains("one of the file's series instead (`T`)"), "{h}");
    }

    #[test]
    fn stderr_definition() {
        let a = [1.0, 10.0];
        let b = [3.0, 10.0];
        let (m, s) = mean_stderr(&[&a, &b]);
        assert_eq!(m, vec![2.0, 10.0]);
        // sample sd = sqrt(2), / sqrt(2) = 1
        assert!((s[0] - 1.0).abs() < 1e-15);
        assert_eq!(s[1], 0.0);
        let (_, s1) = mean_stderr(&[&a]);
        assert_eq!(s1, vec![0.0, 0.0]);
        // A shorter realization contributes only where it exists.
        let c = [5.0];
        let (m, s, n) = mean_stderr_count(&[&a, &b, &c]);
        assert_eq!(m, vec![3.0, 10.0]);
        assert_eq!(n, vec![3, 2]);
        assert!((s[0] - (4.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }
}
