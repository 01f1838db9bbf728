//! Free cooling of a homogeneous granular gas: thermal start at T(0) = 1,
//! smooth or rough inelastic collisions, T(t) (and K(t) for rough particles)
//! sampled on the log-spaced grid.

use crate::edmd::Edmd;
use crate::error::EngineError;
use crate::geometry::PeriodicBox;
use crate::laws::{CollisionLaw, Rough, Smooth};
use crate::observe::energy::{rotational_temperature, translational_temperature};
use crate::output::{Progress, Realization, Series, StopReason};
use crate::random::Stream;
use crate::spec::{FreeCoolingSpec, LawSpec};
use crate::theory;

pub fn run(
    spec: &FreeCoolingSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
    // dim is 2 or 3 (validated): everything that is not 2D runs in 3D.
    match (spec.gas.dim, spec.law) {
        (2, LawSpec::Smooth(r)) => run_d::<2, _>(spec, Smooth::new(r), None, seed, progress),
        (
            2,
            LawSpec::Rough {
                restitution,
                beta,
                q,
            },
        ) => run_d::<2, _>(
            spec,
            Rough::new(restitution, beta, q),
            Some(q),
            seed,
            progress,
        ),
        (
            _,
            LawSpec::Rough {
                restitution,
                beta,
                q,
            },
        ) => run_d::<3, _>(
            spec,
            Rough::new(restitution, beta, q),
            Some(q),
            seed,
            progress,
        ),
        (_, LawSpec::Smooth(r)) => run_d::<3, _>(spec, Smooth::new(r), None, seed, progress),
    }
}

/// Enskog mean free time at T = 1 for this gas.
pub fn mean_free_time(spec: &FreeCoolingSpec) -> f64 {
    let g = &spec.gas;
    1.0 / theory::collision_frequency(g.dim, g.number_density(), g.realised_phi(), 1.0)
}

fn run_d<const D: usize, L: CollisionLaw<D>>(
    spec: &FreeCoolingSpec,
    law: L,
    q: Option<f64>,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
    let mut rng = Stream::new(seed);
    let n = spec.gas.n_particles();
    let bx = PeriodicBox::<D>::new(spec.gas.side);
    let mut notes = vec![];
    if law.allows_collapse() {
        notes.push(
            "delta = 0 with r < 1: inelastic collapse is possible and would stop the run".into(),
        );
    }
    let spin = q
        .filter(|_| L::NEEDS_SPIN)
        .map(|q| (q, spec.k0.unwrap_or(1.0)));
    let particles =
        super::start::thermal_gas::<D>(&mut rng, &bx, n, spec.gas.phi, spin, &mut notes)?;
    let mut sim = Edmd::new(bx, particles, law, mean_free_time(spec));
    let times = spec.grid.times();
    let mut temp = Vec::with_capacity(times.len());
    let mut rot = Vec::with_capacity(times.len());
    let mut cpp = Vec::with_capacity(times.len());
    let max_coll = spec.max_collisions.unwrap_or(u64::MAX);
    let mut stop = StopReason::Completed;
    let mut extras = super::extras::ExtrasRecorder::new(spec.extras, n);
    for &t in &times {
        // The t = 0 sample is the initial state (T(0) = 1 exactly), taken
        // before the collisions due at t = 0 that a lattice start can leave
        // (pairs at contact, approaching): found with phi = 0.5, r = 0 in 2D,
        // where T(0) read 0.9985.
        if t > 0.0 && !sim.run_until(t, max_coll, progress)? {
            // The state is no longer that of a sample time: the series end here.
            stop = StopReason::CollisionLimit;
            notes.push(format!(
                "max_collisions = {max_coll} reached at t = {:.4e}: series end at sample {} of {}",
                sim.time(),
                temp.len(),
                times.len()
            ));
            break;
        }
        sim.synchronise(progress);
        temp.push(translational_temperature(sim.p.velocities(), n));
        if let Some(q) = q {
            rot.push(rotational_temperature(&sim.p.spin, D, q, n));
        }
        cpp.push(2.0 * sim.collisions as f64 / n as f64);
        if spec.extras.clusters || spec.extras.velocity_distribution {
            let pos = if extras.needs_positions() {
                sim.positions_now()
            } else {
                vec![]
            };
            let vel: Vec<_> = sim.p.velocities().copied().collect();
            extras.record(spec.gas.side, &pos, &vel);
        }
    }
    let (extra_series, histograms) = extras.finish();
    let mut series = vec![Series {
        name: "T".into(),
        values: temp.clone(),
    }];
    if q.is_some() {
        // T = 0 happens only if every particle stops; K/T is then recorded as 0.
        let ratio = rot
            .iter()
            .zip(&temp)
            .map(|(k, t)| if *t > 0.0 { k / t } else { 0.0 })
            .collect();
        series.push(Series {
            name: "K".into(),
            values: rot,
        });
        series.push(Series {
            name: "K_over_T".into(),
            values: ratio,
        });
    }
    series.push(Series {
        name: "collisions_per_particle".into(),
        values: cpp,
    });
    series.extend(extra_series);
    let tau0 = if sim.first_collision_time > 0.0 {
        sim.first_collision_time
    } else if sim.collisions > 0 {
        sim.time() * n as f64 / (2.0 * sim.collisions as f64)
    } else {
        f64::INFINITY
    };
    Ok(Realization {
        time: times[..temp.len()].to_vec(),
        series,
        histograms,
        snapshots: vec![],
        n_particles: n,
        collisions: sim.collisions,
        events: sim.events,
        initial_collision_time: if tau0.is_finite() { tau0 } else { 0.0 },
        stop,
        notes,
    })
}
