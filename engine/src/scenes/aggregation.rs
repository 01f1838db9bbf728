//! Ballistic aggregation (physics.md sections 4 and 7): a thermal gas whose
//! colliding particles merge, chain-aggregating at once with anything the
//! new aggregate overlaps. Observables are normalised by the initial N:
//! T, K (with rotation), the number of particles S, the mean and largest
//! mass, and the log-binned mass distribution N(m, t). The run stops cleanly
//! when one particle is left or an aggregate reaches half the box.

use super::extras::ExtrasRecorder;
use crate::checkpoint::{empty_or, exactly, offer, Checkpoint, CheckpointSink};
use crate::edmd::Edmd;
use crate::error::EngineError;
use crate::geometry::vector::norm2;
use crate::geometry::PeriodicBox;
use crate::init::{thermal_spins, thermal_velocities};
use crate::laws::Sticky;
use crate::observe::clusters::log_binned;
use crate::output::{Histogram, Progress, Realization, Series, StopReason};
use crate::particles::{spin_components, Particles};
use crate::random::Stream;
use crate::spec::{AggregationSpec, Extras, SceneSpec};
use crate::theory;

pub fn run(
    spec: &AggregationSpec,
    seed: u64,
    progress: &dyn Progress,
    resume: Option<Checkpoint>,
    sink: &mut dyn CheckpointSink,
) -> Result<Realization, EngineError> {
    if spec.gas.dim == 2 {
        run_d::<2>(spec, seed, progress, resume, sink)
    } else {
        run_d::<3>(spec, seed, progress, resume, sink)
    }
}

/// Mass-distribution bins per decade.
const MASS_BINS_PER_DECADE: usize = 5;

/// Everything a run carries from one safe point to the next.
struct State<const D: usize> {
    sim: Edmd<D, Sticky>,
    temp: Vec<f64>,
    rot: Vec<f64>,
    count: Vec<f64>,
    mmax: Vec<f64>,
    mmean: Vec<f64>,
    hist_values: Vec<Vec<f64>>,
    edges: Vec<f64>,
    extras: ExtrasRecorder,
    notes: Vec<String>,
}

fn law(spec: &AggregationSpec) -> Sticky {
    Sticky {
        rotation: spec.rotation,
        q: spec.q,
    }
}

/// Mean free time at T = 1 of the initial gas.
fn tau(spec: &AggregationSpec) -> f64 {
    let g = &spec.gas;
    1.0 / theory::collision_frequency(g.dim, g.number_density(), g.realised_phi(), 1.0)
}

/// The clusters of an aggregating gas are the aggregates themselves: only
/// the velocity distribution is recorded as an extra.
fn extras_wanted(spec: &AggregationSpec) -> Extras {
    Extras {
        clusters: false,
        velocity_distribution: spec.extras.velocity_distribution,
    }
}

impl<const D: usize> State<D> {
    fn new(spec: &AggregationSpec, seed: u64) -> Result<Self, EngineError> {
        let mut rng = Stream::new(seed);
        let n = spec.gas.n_particles();
        let bx = PeriodicBox::<D>::new(spec.gas.side);
        // Dense gases start from a melted lattice (as free cooling does); the
        // notes say so. Below the insertion limit this is random insertion.
        let mut notes = vec![];
        let pos = super::start::positions::<D>(&mut rng, &bx, n, spec.gas.phi, &mut notes)?;
        let vel = thermal_velocities::<D>(&mut rng, n, 1.0);
        let s = spin_components(D);
        // Without rotation no spin array exists at all: merges then skip the
        // angular-momentum bookkeeping.
        let spin = match (spec.rotation, spec.k0) {
            (true, Some(k0)) if k0 > 0.0 => thermal_spins(&mut rng, n, s, spec.q, k0),
            (true, _) => vec![0.0; n * s],
            (false, _) => vec![],
        };
        let mut p = Particles::new(pos, vel, spin);
        p.radius = vec![0.5; n];
        p.mass = vec![1.0; n];
        Ok(Self {
            sim: Edmd::new(bx, p, law(spec), tau(spec)),
            temp: vec![],
            rot: vec![],
            count: vec![],
            mmax: vec![],
            mmean: vec![],
            hist_values: vec![],
            edges: vec![],
            extras: ExtrasRecorder::new(extras_wanted(spec), n),
            notes,
        })
    }

    fn checkpoint(&self, spec: &AggregationSpec, seed: u64, next: usize) -> Checkpoint {
        let mut w = self
            .sim
            .checkpoint_writer(&SceneSpec::Aggregation(*spec), seed, next);
        for v in [&self.temp, &self.rot, &self.count, &self.mmax, &self.mmean] {
            w.f64s(v);
        }
        w.rows(&self.hist_values);
        w.f64s(&self.edges);
        self.extras.save(&mut w);
        w.strs(&self.notes);
        w.finish()
    }

    /// The state `checkpoint` saved, and the index of its next sample.
    fn restore(
        spec: &AggregationSpec,
        seed: u64,
        c: Checkpoint,
    ) -> Result<(Self, usize), EngineError> {
        let whole = SceneSpec::Aggregation(*spec);
        let (sim, mut r, next) = Edmd::resume(&c, &whole, seed, spec.gas.side, law(spec))?;
        let s = Self {
            sim,
            temp: exactly(r.f64s()?, next, "T")?,
            rot: empty_or(r.f64s()?, next, "K")?,
            count: exactly(r.f64s()?, next, "S")?,
            mmax: exactly(r.f64s()?, next, "M_max")?,
            mmean: exactly(r.f64s()?, next, "mean_mass")?,
            hist_values: exactly(r.rows()?, next, "mass distribution")?,
            edges: r.f64s()?,
            extras: ExtrasRecorder::restore(extras_wanted(spec), spec.gas.n_particles(), &mut r)?,
            notes: r.strs()?,
        };
        r.finish()?;
        Ok((s, next))
    }

    /// Records the observables of the current state.
    fn record(&mut self, spec: &AggregationSpec) {
        let n = spec.gas.n_particles();
        let sim = &self.sim;
        let alive: Vec<usize> = (0..sim.p.len()).filter(|&k| !sim.p.is_removed(k)).collect();
        // The total momentum is zero, so a single particle left is at rest:
        // its velocity is round-off (found by an audit: T = 1.3e-34 at the
        // end of a 2D run, which `sweep fit` took for a real value and
        // averaged into a per-seed slope of -11.9). Its spin is physical
        // (the aggregate's angular momentum) and stays in K.
        let t_sum: f64 = if alive.len() == 1 {
            0.0
        } else {
            alive
                .iter()
                .map(|&k| sim.p.mass[k] * norm2(&sim.p.kin[k].vel))
                .sum()
        };
        self.temp.push(t_sum / (D * n) as f64);
        if spec.rotation {
            let k_sum: f64 = alive
                .iter()
                .map(|&k| {
                    let inertia = spec.q * sim.p.mass[k] * sim.p.radius[k].powi(2);
                    inertia * sim.p.spin_of(k).iter().map(|w| w * w).sum::<f64>()
                })
                .sum();
            self.rot.push(k_sum / ((2 * D - 3) * n) as f64);
        }
        let masses: Vec<usize> = alive
            .iter()
            .map(|&k| sim.p.mass[k].round() as usize)
            .collect();
        self.count.push(alive.len() as f64);
        self.mmax
            .push(masses.iter().copied().max().unwrap_or(0) as f64);
        self.mmean.push(n as f64 / alive.len().max(1) as f64);
        let (e, d) = log_binned(&masses, MASS_BINS_PER_DECADE, n, n);
        self.edges = e;
        self.hist_values.push(d);
        if spec.extras.velocity_distribution {
            let vel: Vec<_> = alive.iter().map(|&k| sim.p.kin[k].vel).collect();
            self.extras.record::<D>(spec.gas.side, &[], &vel);
        }
    }
}

fn run_d<const D: usize>(
    spec: &AggregationSpec,
    seed: u64,
    progress: &dyn Progress,
    resume: Option<Checkpoint>,
    sink: &mut dyn CheckpointSink,
) -> Result<Realization, EngineError> {
    let n = spec.gas.n_particles();
    let (mut st, first) = match resume {
        Some(c) => State::<D>::restore(spec, seed, c)?,
        None => (State::<D>::new(spec, seed)?, 0),
    };
    st.sim.sticky_q = spec.q;
    st.sim.pause_at_sync = true;
    let times = spec.grid.times();
    let max_coll = spec.max_collisions.unwrap_or(u64::MAX);
    let mut stop = StopReason::Completed;
    let mut reached = first;
    for (k, &t) in times.iter().enumerate().skip(first) {
        while stop == StopReason::Completed && !st.sim.run_until(t, max_coll, progress)? {
            if std::mem::take(&mut st.sim.paused) {
                offer(sink, || st.checkpoint(spec, seed, k));
                continue;
            }
            stop = if st.sim.alive <= 1 {
                StopReason::SingleParticle
            } else if st.sim.aggregate_spans {
                StopReason::AggregateSpansBox
            } else {
                StopReason::CollisionLimit
            };
        }
        // A single particle never changes again: its samples repeat its
        // exact state to t_max. Any other stop ends the series.
        match stop {
            StopReason::Completed => st.sim.synchronise(progress),
            StopReason::SingleParticle => {}
            _ => break,
        }
        st.record(spec);
        reached += 1;
        if stop == StopReason::Completed && k + 1 < times.len() {
            offer(sink, || st.checkpoint(spec, seed, k + 1));
        }
    }
    let State {
        sim,
        temp,
        rot,
        count,
        mmax,
        mmean,
        hist_values,
        edges,
        extras,
        mut notes,
    } = st;
    if reached < times.len() {
        notes.push(format!(
            "stopped at t = {:.4e} ({:?}): series end at sample {reached} of {}",
            sim.time(),
            stop,
            times.len()
        ));
    } else if stop == StopReason::SingleParticle {
        notes.push(format!(
            "a single particle was left at t = {:.4e}: later samples repeat its state, which no \
             longer changes",
            sim.time()
        ));
    }
    let mut series = vec![Series {
        name: "T".into(),
        values: temp,
    }];
    if spec.rotation {
        series.push(Series {
            name: "K".into(),
            values: rot,
        });
    }
    series.push(Series {
        name: "S".into(),
        values: count,
    });
    series.push(Series {
        name: "M_max".into(),
        values: mmax,
    });
    series.push(Series {
        name: "mean_mass".into(),
        values: mmean,
    });
    let (extra_series, mut histograms) = extras.finish();
    series.extend(extra_series);
    histograms.insert(
        0,
        Histogram {
            name: "mass_distribution".into(),
            edges,
            values: hist_values,
        },
    );
    Ok(Realization {
        time: times[..reached].to_vec(),
        series,
        histograms,
        snapshots: vec![],
        n_particles: n,
        collisions: sim.collisions,
        events: sim.events,
        initial_collision_time: tau(spec),
        stop,
        notes,
    })
}
