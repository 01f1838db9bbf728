//! What one realization hands back: sampled time series on the point's
//! shared time grid, optional histograms, and run statistics. Only the
//! observables a scene produces appear (no K for smooth particles).

use serde::{Deserialize, Serialize};

/// One observable sampled at every time of the grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Name used as the HDF5 group, e.g. `T`, `K`, `collisions_per_particle`.
    pub name: String,
    /// One value per sample time.
    pub values: Vec<f64>,
}

/// A histogram per sample time, on fixed bin edges shared by all realizations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    pub name: String,
    /// Bin edges, `n_bins + 1` values.
    pub edges: Vec<f64>,
    /// `counts[t][b]`: normalised density in bin b at sample t.
    pub values: Vec<Vec<f64>>,
}

/// Positions of every particle at one time with its activity flag (for
/// pictures of an explosion: moving versus resting particles).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub time: f64,
    pub dim: usize,
    /// `dim` coordinates per particle, wrapped into the box.
    pub positions: Vec<f64>,
    pub active: Vec<bool>,
}

/// The sample indices (into a grid of `n_times` times, t = 0 first) at which
/// `count` snapshots are kept: log-spaced like the grid, the last at t_max.
pub fn snapshot_indices(n_times: usize, count: usize) -> Vec<usize> {
    (1..=count)
        .map(|m| (m * n_times.saturating_sub(1)).div_ceil(count))
        .collect()
}

/// Why the run ended. A realization's series cover the sample times its
/// state really reached: every time for `Completed` and `SingleParticle`,
/// a prefix of the grid for the others (no stale or made-up values).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// Reached t_max.
    Completed,
    /// Hit the manifest's max_collisions before t_max; the series end at the
    /// last sample before that.
    CollisionLimit,
    /// An explosion front reached the periodic boundary; the series end at
    /// the last sample before that (they are shorter than the time grid).
    FrontReachedBoundary,
    /// Aggregation left a single particle. Nothing can change any more (no
    /// partner, constant velocity and spin), so the samples after it repeat
    /// its exact state to t_max: the series are complete.
    SingleParticle,
    /// An aggregate grew to half the box; the series end at the last sample before.
    AggregateSpansBox,
}

/// The result of one realization.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Realization {
    /// Sample times (identical for every seed of a point).
    pub time: Vec<f64>,
    pub series: Vec<Series>,
    pub histograms: Vec<Histogram>,
    /// Configurations at a few sample times, when the scene was asked for them.
    pub snapshots: Vec<Snapshot>,
    /// Number of particles at t = 0.
    pub n_particles: usize,
    /// Total binary collisions.
    pub collisions: u64,
    /// Total events processed (collisions, cell crossings, stale events).
    pub events: u64,
    /// The initial mean time between collisions of a particle (the unit
    /// users rescale time by), from kinetic theory, the same for every seed
    /// and sample grid. Free cooling and aggregation: the Enskog mean free
    /// time at T = 1 (see [`crate::scenes::free_cooling::mean_free_time`]).
    /// Explosions, hard and viscoelastic: the mean free time of an impulse
    /// particle in the resting gas, [`crate::theory::impulse_mean_free_time`].
    pub initial_collision_time: f64,
    pub stop: StopReason,
    /// Things the user should know (dense start by lattice, collapse risk).
    pub notes: Vec<String>,
}

impl Realization {
    pub fn series(&self, name: &str) -> Option<&[f64]> {
        self.series
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.values.as_slice())
    }
}

/// Receives progress from a running realization (for progress bars). The
/// engine calls it every few thousand collisions; it must be cheap.
pub trait Progress: Sync {
    fn collisions(&self, _n: u64) {}
    /// Returning true asks the run to stop with `EngineError::Cancelled`.
    fn cancelled(&self) -> bool {
        false
    }
}

/// A `Progress` that ignores everything.
pub struct Silent;
impl Progress for Silent {}
