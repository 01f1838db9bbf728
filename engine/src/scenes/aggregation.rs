//! Ballistic aggregation (physics.md sections 4 and 7): a thermal gas whose
//! colliding particles merge, chain-aggregating at once with anything the
//! new aggregate overlaps. Observables are normalised by the initial N:
//! T, K (with rotation), the number of particles S, the mean and largest
//! mass, and the log-binned mass distribution N(m, t). The run stops cleanly
//! when one particle is left or an aggregate reaches half the box.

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
use crate::spec::AggregationSpec;
use crate::theory;

pub fn run(
    spec: &AggregationSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
    if spec.gas.dim == 2 {
        run_d::<2>(spec, seed, progress)
    } else {
        run_d::<3>(spec, seed, progress)
    }
}

/// Mass-distribution bins per decade.
const MASS_BINS_PER_DECADE: usize = 5;

fn run_d<const D: usize>(
    spec: &AggregationSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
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
    let g = &spec.gas;
    let tau = 1.0 / theory::collision_frequency(D, g.number_density(), g.realised_phi(), 1.0);
    let mut sim = Edmd::new(
        bx,
        p,
        Sticky {
            rotation: spec.rotation,
            q: spec.q,
        },
        tau,
    );
    sim.sticky_q = spec.q;
    let times = spec.grid.times();
    let (mut temp, mut rot, mut count, mut mmax, mut mmean) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut hist_values = vec![];
    let mut edges = vec![];
    let max_coll = spec.max_collisions.unwrap_or(u64::MAX);
    let mut stop = StopReason::Completed;
    let mut reached = 0;
    // The clusters of an aggregating gas are the aggregates themselves.
    let want = crate::spec::Extras {
        clusters: false,
        velocity_distribution: spec.extras.velocity_distribution,
    };
    let mut extras = super::extras::ExtrasRecorder::new(want, n);
    for &t in &times {
        if stop == StopReason::Completed && !sim.run_until(t, max_coll, progress)? {
            stop = if sim.alive <= 1 {
                StopReason::SingleParticle
            } else if sim.aggregate_spans {
                StopReason::AggregateSpansBox
            } else {
                StopReason::CollisionLimit
            };
        }
        // A single particle never changes again: its samples repeat its
        // exact state to t_max. Any other stop ends the series.
        match stop {
            StopReason::Completed => sim.synchronise(progress),
            StopReason::SingleParticle => {}
            _ => break,
        }
        let alive: Vec<usize> = (0..sim.p.len()).filter(|&k| !sim.p.is_removed(k)).collect();
        let t_sum: f64 = alive
            .iter()
            .map(|&k| sim.p.mass[k] * norm2(&sim.p.kin[k].vel))
            .sum();
        temp.push(t_sum / (D * n) as f64);
        if spec.rotation {
            let k_sum: f64 = alive
                .iter()
                .map(|&k| {
                    let inertia = spec.q * sim.p.mass[k] * sim.p.radius[k].powi(2);
                    inertia * sim.p.spin_of(k).iter().map(|w| w * w).sum::<f64>()
                })
                .sum();
            rot.push(k_sum / ((2 * D - 3) * n) as f64);
        }
        let masses: Vec<usize> = alive
            .iter()
            .map(|&k| sim.p.mass[k].round() as usize)
            .collect();
        count.push(alive.len() as f64);
        mmax.push(masses.iter().copied().max().unwrap_or(0) as f64);
        mmean.push(n as f64 / alive.len().max(1) as f64);
        let (e, d) = log_binned(&masses, MASS_BINS_PER_DECADE, n, n);
        edges = e;
        hist_values.push(d);
        if want.velocity_distribution {
            let vel: Vec<_> = alive.iter().map(|&k| sim.p.kin[k].vel).collect();
            extras.record::<D>(spec.gas.side, &[], &vel);
        }
        reached += 1;
    }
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
        initial_collision_time: tau,
        stop,
        notes,
    })
}
