//! Optional O(N)-per-sample observables a manifest can ask for: cluster
//! statistics (boxes of side d, union-find) and the velocity distribution
//! with the kurtosis and Sonine coefficient a2 of the speed. Collected per
//! sample time into series and histograms on edges shared by all
//! realizations of a point.

use crate::checkpoint::{Reader, Writer};
use crate::error::EngineError;
use crate::geometry::vector::Vector;
use crate::observe::clusters::{boxes_per_axis, cluster_list, log_binned, summarize};
use crate::observe::velocity::{component_edges, velocity_stats};
use crate::output::{Histogram, Series};
use crate::spec::Extras;

/// Velocity histogram: one component over v_rms, from -6 to 6 in 120 bins.
const VELOCITY_RANGE: f64 = 6.0;
const VELOCITY_BINS: usize = 120;
/// Cluster-mass histogram bins per decade.
const MASS_BINS_PER_DECADE: usize = 5;

pub struct ExtrasRecorder {
    want: Extras,
    n0: usize,
    largest: Vec<f64>,
    mean_size: Vec<f64>,
    weight_average: Vec<f64>,
    n_clusters: Vec<f64>,
    mass_edges: Vec<f64>,
    mass_density: Vec<Vec<f64>>,
    kurtosis: Vec<f64>,
    a2: Vec<f64>,
    vel_edges: Vec<f64>,
    vel_density: Vec<Vec<f64>>,
}

impl ExtrasRecorder {
    pub fn new(want: Extras, n0: usize) -> Self {
        Self {
            want,
            n0,
            largest: vec![],
            mean_size: vec![],
            weight_average: vec![],
            n_clusters: vec![],
            mass_edges: vec![],
            mass_density: vec![],
            kurtosis: vec![],
            a2: vec![],
            vel_edges: component_edges(VELOCITY_RANGE, VELOCITY_BINS),
            vel_density: vec![],
        }
    }

    /// Whether positions are needed at samples (clusters).
    pub fn needs_positions(&self) -> bool {
        self.want.clusters
    }

    /// Records a sample of `sim` at its current time: nothing (and nothing
    /// gathered) when no extra was asked for.
    pub fn record_from<const D: usize, L: crate::laws::CollisionLaw<D>>(
        &mut self,
        side: f64,
        sim: &crate::edmd::Edmd<D, L>,
    ) {
        if !(self.want.clusters || self.want.velocity_distribution) {
            return;
        }
        let pos = if self.needs_positions() {
            sim.positions_now()
        } else {
            vec![]
        };
        let vel: Vec<_> = sim.p.velocities().copied().collect();
        self.record(side, &pos, &vel);
    }

    pub fn record<const D: usize>(&mut self, side: f64, pos: &[Vector<D>], vel: &[Vector<D>]) {
        if self.want.clusters {
            let list = cluster_list(side, pos);
            let stats = summarize(&list, boxes_per_axis(side));
            self.largest.push(stats.largest as f64);
            self.mean_size.push(stats.mean_size);
            self.weight_average.push(stats.weight_average_size);
            self.n_clusters.push(stats.n_clusters as f64);
            let masses: Vec<usize> = list.iter().map(|c| c.mass).collect();
            let (edges, density) = log_binned(&masses, MASS_BINS_PER_DECADE, self.n0, self.n0);
            self.mass_edges = edges;
            self.mass_density.push(density);
        }
        if self.want.velocity_distribution {
            let v = velocity_stats(vel, &self.vel_edges);
            // Degenerate (all equal) velocities have no distribution: record 0, not NaN.
            self.kurtosis.push(if v.kurtosis.is_finite() {
                v.kurtosis
            } else {
                0.0
            });
            self.a2.push(if v.a2.is_finite() { v.a2 } else { 0.0 });
            self.vel_density.push(v.density);
        }
    }

    /// Appends what was recorded so far to a checkpoint.
    pub(crate) fn save(&self, w: &mut Writer) {
        for v in [
            &self.largest,
            &self.mean_size,
            &self.weight_average,
            &self.n_clusters,
            &self.mass_edges,
            &self.kurtosis,
            &self.a2,
        ] {
            w.f64s(v);
        }
        w.rows(&self.mass_density);
        w.rows(&self.vel_density);
    }

    /// A recorder for `want` holding what [`ExtrasRecorder::save`] wrote.
    pub(crate) fn restore(want: Extras, n0: usize, r: &mut Reader) -> Result<Self, EngineError> {
        let mut s = Self::new(want, n0);
        for v in [
            &mut s.largest,
            &mut s.mean_size,
            &mut s.weight_average,
            &mut s.n_clusters,
            &mut s.mass_edges,
            &mut s.kurtosis,
            &mut s.a2,
        ] {
            *v = r.f64s()?;
        }
        s.mass_density = r.rows()?;
        s.vel_density = r.rows()?;
        Ok(s)
    }

    pub fn finish(self) -> (Vec<Series>, Vec<Histogram>) {
        let mut series = vec![];
        let mut hist = vec![];
        let s = |name: &str, values: Vec<f64>| Series {
            name: name.into(),
            values,
        };
        if self.want.clusters {
            series.push(s("cluster_M_max", self.largest));
            series.push(s("cluster_mean_size", self.mean_size));
            series.push(s("cluster_weight_average_size", self.weight_average));
            series.push(s("n_clusters", self.n_clusters));
            hist.push(Histogram {
                name: "cluster_mass_distribution".into(),
                edges: self.mass_edges,
                values: self.mass_density,
            });
        }
        if self.want.velocity_distribution {
            series.push(s("kurtosis", self.kurtosis));
            series.push(s("a2", self.a2));
            hist.push(Histogram {
                name: "velocity_distribution".into(),
                edges: self.vel_edges,
                values: self.vel_density,
            });
        }
        (series, hist)
    }
}
