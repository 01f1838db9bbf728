//! The granular explosion (physics.md section 5): all particles at rest
//! except the impulse particles at the box centre. Resting particles cost
//! nothing: they have no events of their own and are only found by the
//! moving particles that hit them. A particle is active once it has
//! collided (the impulse particles from t = 0). Observables: R (mean
//! distance of the active particles from their centre of mass), Na, E,
//! Pr (radial momentum about the impulse point), collisions per active
//! particle, and collisions per active particle per unit front distance
//! (the former over R: the front has travelled R; in a power-law regime
//! R ~ t^a, C ~ t^c this is a/c times the differential rate
//! (1/N_a) dC/dR, so both have the same exponent). The run stops cleanly if
//! the front reaches the boundary. `scattering_angle` is the mean, over the
//! collisions of each sampling interval that involve an active particle, of
//! the deflection (angle between velocity before and after) of every
//! particle that was moving before the collision (a particle at rest has no
//! direction); an interval without one repeats the previous interval's value
//! (0 before the first collision).
//!
//! Ambient-temperature variant (lambda > 0): the other particles move
//! (type E); E-E collisions are elastic and "active" means type I.

use crate::edmd::Edmd;
use crate::error::EngineError;
use crate::geometry::vector::{norm2, Vector};
use crate::geometry::PeriodicBox;
use crate::init::{random_positions_around, thermal_velocities};
use crate::laws::Smooth;
use crate::observe::explosion::observe;
use crate::output::{snapshot_indices, Progress, Realization, Series, Snapshot, StopReason};
use crate::particles::Particles;
use crate::random::Stream;
use crate::spec::ExplosionSpec;

pub fn run(
    spec: &ExplosionSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
    if spec.gas.dim == 2 {
        run_d::<2>(spec, seed, progress)
    } else {
        run_d::<3>(spec, seed, progress)
    }
}

/// Distance of an impulse particle from the centre: adjacent impulse
/// particles are a sqrt(2) = 1.06 apart, so none overlap.
const IMPULSE_OFFSET: f64 = 0.75;

fn run_d<const D: usize>(
    spec: &ExplosionSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
    let mut rng = Stream::new(seed);
    let n = spec.gas.n_particles();
    let side = spec.gas.side;
    let bx = PeriodicBox::<D>::new(side);
    let centre = [0.5 * side; D];
    let mut fixed = vec![];
    let mut vel = vec![];
    for a in 0..D {
        for s in [1.0, -1.0] {
            let mut x = centre;
            x[a] += s * IMPULSE_OFFSET;
            let mut v = [0.0; D];
            v[a] = s * spec.v0;
            fixed.push(x);
            vel.push(v);
        }
    }
    let n_impulse = fixed.len();
    let pos = random_positions_around(&mut rng, &bx, fixed, n)?;
    if spec.lambda > 0.0 {
        // Ambient gas: <|v|^2> = (lambda v0)^2 exactly, zero mean momentum.
        let ambient = thermal_velocities::<D>(
            &mut rng,
            n - n_impulse,
            (spec.lambda * spec.v0).powi(2) / D as f64,
        );
        vel.extend(ambient);
    } else {
        vel.resize(n, [0.0; D]);
    }
    let mut p = Particles::new(pos, vel, vec![]);
    p.active = (0..n).map(|k| k < n_impulse).collect();
    // Mean free time of a particle moving at v0 through the resting gas.
    let tau = 1.0
        / (spec.gas.number_density()
            * spec.v0
            * if D == 2 {
                1.0
            } else {
                std::f64::consts::PI / 4.0
            });
    let mut sim = Edmd::new(bx, p, Smooth::new(spec.restitution), tau);
    let limit = 0.5 * side - 1.5;
    sim.front_limit = Some((centre, limit));
    sim.scattering = Some(Default::default());
    let mut notes = vec![];
    if spec.v0 * spec.grid.t_max > limit {
        notes.push(format!(
            "v0 t_max = {} exceeds the distance to the boundary ({limit:.1}): the run stops cleanly \
             if the front gets there (the series then end early)",
            spec.v0 * spec.grid.t_max
        ));
    }
    let times = spec.grid.times();
    let (mut rr, mut na, mut en, mut pr, mut cpa, mut cpd, mut angle) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut last_angle = 0.0;
    let max_coll = spec.max_collisions.unwrap_or(u64::MAX);
    let mut stop = StopReason::Completed;
    let mut reached = 0;
    let snapshot_at = snapshot_indices(times.len(), spec.snapshots);
    let mut snapshots = vec![];
    if spec.kappa.is_some() {
        sim.hook_every = Some(spec.n_check);
    }
    let mut hopped = 0usize;
    let mut hopped_series = vec![];
    let mut neighbours = vec![];
    for (k, &t) in times.iter().enumerate() {
        while stop == StopReason::Completed && !sim.run_until(t, max_coll, progress)? {
            if sim.hook_due {
                sim.hook_due = false;
                if let Some(kappa) = spec.kappa {
                    hopped += hop(&mut sim, kappa, &mut neighbours);
                }
                continue;
            }
            stop = if sim.front_reached {
                StopReason::FrontReachedBoundary
            } else {
                StopReason::CollisionLimit
            };
        }
        if stop != StopReason::Completed {
            break;
        }
        sim.synchronise(progress);
        let pos = sim.positions_now();
        let vel: Vec<Vector<D>> = sim.p.velocities().copied().collect();
        let f = observe(&bx, &centre, &pos, &vel, &sim.p.active);
        if snapshot_at.contains(&k) {
            snapshots.push(Snapshot {
                time: t,
                dim: D,
                positions: pos.iter().flatten().copied().collect(),
                active: sim.p.active.clone(),
            });
        }
        rr.push(f.radius);
        na.push(f.n_active as f64);
        en.push(f.kinetic_energy);
        pr.push(f.radial_momentum);
        let per_active = 2.0 * sim.collisions as f64 / f.n_active.max(1) as f64;
        cpa.push(per_active);
        // R >= the impulse offset > 0 whenever a particle is active.
        cpd.push(per_active / f.radius.max(IMPULSE_OFFSET));
        if let Some(a) = sim.scattering.as_mut().and_then(|s| s.take_mean()) {
            last_angle = a;
        }
        angle.push(last_angle);
        hopped_series.push(hopped as f64);
        reached += 1;
    }
    if stop != StopReason::Completed {
        let why = if stop == StopReason::FrontReachedBoundary {
            "the front reached the boundary".to_string()
        } else {
            format!("max_collisions = {max_coll} reached")
        };
        notes.push(format!(
            "{why} at t = {:.4e}: series end at sample {reached} of {}",
            sim.time(),
            times.len()
        ));
    }
    let mut series = vec![
        Series {
            name: "R".into(),
            values: rr,
        },
        Series {
            name: "Na".into(),
            values: na,
        },
        Series {
            name: "E".into(),
            values: en,
        },
        Series {
            name: "Pr".into(),
            values: pr,
        },
        Series {
            name: "collisions_per_active".into(),
            values: cpa,
        },
        Series {
            name: "collisions_per_active_per_R".into(),
            values: cpd,
        },
        Series {
            name: "scattering_angle".into(),
            values: angle,
        },
    ];
    if spec.kappa.is_some() {
        series.push(Series {
            name: "hopped".into(),
            values: hopped_series,
        });
    }
    Ok(Realization {
        time: times[..reached].to_vec(),
        series,
        histograms: vec![],
        snapshots,
        n_particles: n,
        collisions: sim.collisions,
        events: sim.events,
        initial_collision_time: tau,
        stop,
        notes,
    })
}

/// The hopping rule (physics.md section 5), applied to every moving
/// particle at once on the current state; returns how many left the plane.
fn hop<const D: usize>(
    sim: &mut Edmd<D, Smooth>,
    kappa: f64,
    neighbours: &mut Vec<usize>,
) -> usize {
    let mut leaving = vec![];
    for &i in &sim.active_list {
        let i = i as usize;
        if sim.p.is_removed(i) || !sim.p.active[i] {
            continue;
        }
        sim.surrounding(i, neighbours);
        if neighbours.len() < 8 {
            continue;
        }
        let mut vcm = sim.p.kin[i].vel;
        for &j in neighbours.iter() {
            for a in 0..D {
                vcm[a] += sim.p.kin[j].vel[a];
            }
        }
        for c in vcm.iter_mut() {
            *c /= (neighbours.len() + 1) as f64;
        }
        let speed = norm2(&vcm).sqrt();
        if speed == 0.0 {
            continue;
        }
        let vi = sim.p.kin[i].vel;
        let rel: f64 = (0..D).map(|a| (vi[a] - vcm[a]) * vcm[a]).sum::<f64>() / speed;
        if rel > kappa * speed {
            leaving.push(i);
        }
    }
    for &i in &leaving {
        sim.remove(i);
    }
    leaving.len()
}
