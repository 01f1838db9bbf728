//! The granular explosion (physics.md section 5): all particles at rest
//! except the impulse particles at the box centre. Resting particles cost
//! nothing: they have no events of their own and are only found by the
//! moving particles that hit them. A particle is active once it has
//! collided (the impulse particles from t = 0). Observables: R (mean
//! distance of the active particles from their centre of mass), Na, E
//! (where it changes: not with r = 1 and no hopping, where it is only
//! watched), Pr (radial momentum about the impulse point), collisions per active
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

use crate::checkpoint::{exactly, offer, Checkpoint, CheckpointSink};
use crate::edmd::Edmd;
use crate::error::EngineError;
use crate::geometry::vector::{norm2, Vector};
use crate::geometry::{CellGrid, PeriodicBox};
use crate::init::{random_positions_around, thermal_velocities};
use crate::laws::Smooth;
use crate::observe::explosion::observe;
use crate::output::{snapshot_indices, Progress, Realization, Series, Snapshot, StopReason};
use crate::particles::Particles;
use crate::random::Stream;
use crate::spec::{ExplosionSpec, SceneSpec};
use crate::theory;

pub fn run(
    spec: &ExplosionSpec,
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

/// Distance of an impulse particle from the centre: adjacent impulse
/// particles are a sqrt(2) = 1.06 apart, so none overlap.
const IMPULSE_OFFSET: f64 = 0.75;

/// Everything a run carries from one safe point to the next.
struct State<const D: usize> {
    sim: Edmd<D, Smooth>,
    /// R, Na, E, Pr, collisions per active particle, the same per unit
    /// front distance, scattering angle, hopped (so far).
    series: [Vec<f64>; 8],
    hopped: usize,
    /// The last interval's mean scattering angle (repeated by intervals
    /// without a collision).
    last_angle: f64,
    snapshots: Vec<Snapshot>,
}

/// Mean free time of a particle moving at v0 through the resting gas,
/// [`theory::impulse_mean_free_time`] at unit diameter: 1 / (n v0 s), s = 2d
/// in 2D, pi d^2 in 3D. (Until session 10 it was the silhouette of one
/// particle, d and pi d^2 / 4, so 2x and 4x too long; it sets only the
/// scale of the collapse checks.)
fn tau<const D: usize>(spec: &ExplosionSpec) -> f64 {
    theory::impulse_mean_free_time(D, spec.gas.number_density(), spec.v0, 1.0)
}

impl<const D: usize> State<D> {
    fn new(spec: &ExplosionSpec, seed: u64) -> Result<Self, EngineError> {
        let mut rng = Stream::new(seed);
        let n = spec.gas.n_particles();
        let bx = PeriodicBox::<D>::new(spec.gas.side);
        let centre = [0.5 * spec.gas.side; D];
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
        let mut sim = Edmd::new(bx, p, Smooth::new(spec.restitution), tau::<D>(spec));
        sim.scattering = Some(Default::default());
        Ok(Self {
            sim,
            series: Default::default(),
            hopped: 0,
            last_angle: 0.0,
            snapshots: vec![],
        })
    }

    fn checkpoint(&self, spec: &ExplosionSpec, seed: u64, next: usize) -> Checkpoint {
        let mut w = self
            .sim
            .checkpoint_writer(&SceneSpec::Explosion(*spec), seed, next);
        for v in &self.series {
            w.f64s(v);
        }
        w.len(self.hopped);
        w.f64(self.last_angle);
        w.len(self.snapshots.len());
        for sn in &self.snapshots {
            w.f64(sn.time);
            w.f64s(&sn.positions);
            w.bools(&sn.active);
        }
        w.u64(self.sim.active_collisions);
        w.finish()
    }

    /// The state `checkpoint` saved, and the index of its next sample.
    fn restore(
        spec: &ExplosionSpec,
        seed: u64,
        c: Checkpoint,
    ) -> Result<(Self, usize), EngineError> {
        let whole = SceneSpec::Explosion(*spec);
        let (mut sim, mut r, next) = Edmd::resume(
            &c,
            &whole,
            seed,
            spec.gas.side,
            Smooth::new(spec.restitution),
        )?;
        let mut series: [Vec<f64>; 8] = Default::default();
        for v in series.iter_mut() {
            *v = exactly(r.f64s()?, next, "explosion series")?;
        }
        let hopped = r.u64()? as usize;
        let last_angle = r.f64()?;
        let n_snap = r.len(8)?;
        let mut snapshots = Vec::with_capacity(n_snap);
        for _ in 0..n_snap {
            let time = r.f64()?;
            let positions = exactly(r.f64s()?, D * sim.len(), "snapshot")?;
            let active = exactly(r.bools()?, sim.len(), "snapshot activity")?;
            snapshots.push(Snapshot {
                time,
                dim: D,
                positions,
                active,
            });
        }
        if c.version() >= 3 {
            sim.active_collisions = r.u64()?;
        } else if spec.lambda > 0.0 {
            return Err(EngineError::Checkpoint(format!(
                "written by an older build (format version {}), which counted the ambient gas's own \
                 collisions in collisions_per_active; the count cannot be recovered",
                c.version()
            )));
        } else if spec.kappa.is_some() && !sim.cells_are(&hopping_squares(spec.gas.side)) {
            // Where the event cells are not the unit squares (dilute gases)
            // the older build counted the hopping rule's neighbours in the
            // cells: resuming would mix the two rules in one run (found by
            // a review).
            return Err(EngineError::Checkpoint(format!(
                "written by an older build (format version {}), whose hopping rule took the event \
                 loop's cells ({:.3} wide here) for the squares of side d",
                c.version(),
                sim.grid.width
            )));
        }
        r.finish()?;
        Ok((
            Self {
                sim,
                series,
                hopped,
                last_angle,
                snapshots,
            },
            next,
        ))
    }
}

fn run_d<const D: usize>(
    spec: &ExplosionSpec,
    seed: u64,
    progress: &dyn Progress,
    resume: Option<Checkpoint>,
    sink: &mut dyn CheckpointSink,
) -> Result<Realization, EngineError> {
    let n = spec.gas.n_particles();
    let side = spec.gas.side;
    let bx = PeriodicBox::<D>::new(side);
    let centre = [0.5 * side; D];
    let (mut st, first) = match resume {
        Some(c) => State::<D>::restore(spec, seed, c)?,
        None => (State::<D>::new(spec, seed)?, 0),
    };
    let limit = spec.boundary_distance();
    st.sim.front_limit = Some((centre, limit));
    st.sim.pause_at_sync = true;
    let mut notes = vec![];
    notes.extend(crate::spec::front_reach_note(
        spec.front_reach(),
        spec.v0 * spec.grid.t_max,
        limit,
    ));
    let times = spec.grid.times();
    let max_coll = spec.max_collisions.unwrap_or(u64::MAX);
    let mut stop = StopReason::Completed;
    let mut reached = first;
    let snapshot_at = snapshot_indices(times.len(), spec.snapshots);
    if spec.kappa.is_some() {
        st.sim.hook_every = Some(spec.n_check);
    }
    let mut neighbours = vec![];
    let squares = hopping_squares::<D>(side);
    for (k, &t) in times.iter().enumerate().skip(first) {
        while stop == StopReason::Completed && !st.sim.run_until(t, max_coll, progress)? {
            if std::mem::take(&mut st.sim.paused) {
                offer(sink, || st.checkpoint(spec, seed, k));
                continue;
            }
            if st.sim.hook_due {
                st.sim.hook_due = false;
                if let Some(kappa) = spec.kappa {
                    st.hopped += hop(&mut st.sim, kappa, &squares, &mut neighbours);
                }
                continue;
            }
            stop = if st.sim.front_reached {
                StopReason::FrontReachedBoundary
            } else {
                StopReason::CollisionLimit
            };
        }
        if stop != StopReason::Completed {
            break;
        }
        st.sim.synchronise(progress);
        if let Some(a) = st.sim.scattering.as_mut().and_then(|s| s.take_mean()) {
            st.last_angle = a;
        }
        let sim = &st.sim;
        let pos = sim.positions_now();
        let vel: Vec<Vector<D>> = sim.p.velocities().copied().collect();
        let f = observe(&bx, &centre, &pos, &vel, &sim.p.active);
        if snapshot_at.contains(&k) {
            st.snapshots.push(Snapshot {
                time: t,
                dim: D,
                positions: pos.iter().flatten().copied().collect(),
                active: sim.p.active.clone(),
            });
        }
        // Collisions with an active particle: at lambda > 0 the ambient
        // gas's own (elastic, type E with E) are not the blast's (until
        // session 13 they were counted, 50-100x the blast's at lambda = 0.3).
        let cpa = 2.0 * sim.active_collisions as f64 / f.n_active.max(1) as f64;
        for (v, x) in st.series.iter_mut().zip([
            f.radius,
            f.n_active as f64,
            f.kinetic_energy,
            f.radial_momentum,
            cpa,
            // R >= the impulse offset > 0 whenever a particle is active.
            cpa / f.radius.max(IMPULSE_OFFSET),
            st.last_angle,
            st.hopped as f64,
        ]) {
            v.push(x);
        }
        reached += 1;
        if stop == StopReason::Completed && k + 1 < times.len() {
            offer(sink, || st.checkpoint(spec, seed, k + 1));
        }
    }
    let State {
        sim,
        series: [rr, na, en, pr, cpa, cpd, angle, hopped_series],
        snapshots,
        ..
    } = st;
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
    ];
    if spec.conserves_energy() {
        // Constant: not stored, but still watched (a drift would be a bug).
        notes.push(ELASTIC_NOTE.into());
        notes.extend(energy_drift_note(&en));
    } else {
        series.push(Series {
            name: "E".into(),
            values: en,
        });
    }
    series.extend([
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
    ]);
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
        initial_collision_time: tau::<D>(spec),
        stop,
        notes,
    })
}

/// Why an elastic explosion has no E series.
pub const ELASTIC_NOTE: &str =
    "every collision is elastic and no particle leaves: E(t) is constant and not stored";

/// Relative drift of a conserved energy beyond which round-off cannot be
/// the cause (measured: 2.3e-15 in the elastic explosion tests; a random
/// walk of 1e-16 per collision reaches about 3e-12 after 10^9).
const ENERGY_DRIFT_LIMIT: f64 = 1e-10;

/// A note when the energy `en` (one value per sample) that the dynamics
/// conserves drifted by more than round-off: a bug to report.
fn energy_drift_note(en: &[f64]) -> Option<String> {
    let e0 = *en.first()?;
    let (k, drift) = en
        .iter()
        .map(|e| ((e - e0) / e0).abs())
        .enumerate()
        .fold((0, 0.0), |b, (k, d)| if d > b.1 { (k, d) } else { b });
    (drift > ENERGY_DRIFT_LIMIT).then(|| {
        format!(
            "BUG: the energy of this elastic explosion drifted by {drift:.3e} (relative) by \
             sample {k}; every collision conserves it. Please report it with the manifest and seed"
        )
    })
}

/// The hopping rule's squares of side d: floor(L) per axis, as the
/// cluster boxes.
fn hopping_squares<const D: usize>(side: f64) -> CellGrid<D> {
    CellGrid::new(side, 1.0)
}

/// The hopping rule (physics.md section 5), applied to every moving
/// particle at once on the current state; returns how many left the plane.
fn hop<const D: usize>(
    sim: &mut Edmd<D, Smooth>,
    kappa: f64,
    squares: &CellGrid<D>,
    neighbours: &mut Vec<usize>,
) -> usize {
    let mut leaving = vec![];
    for &i in &sim.active_list {
        let i = i as usize;
        if sim.p.is_removed(i) || !sim.p.active[i] {
            continue;
        }
        sim.surrounding(i, squares, neighbours);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_drift_beyond_round_off_is_reported() {
        let steady = [2.0, 2.0 + 4e-15, 2.0 - 2e-14, 2.0];
        assert_eq!(energy_drift_note(&steady), None);
        let drifting = [2.0, 2.0, 2.0 + 1e-8, 2.0 - 4e-6];
        let note = energy_drift_note(&drifting).unwrap();
        assert!(
            note.contains("2.000e-6") && note.contains("sample 3"),
            "{note}"
        );
        assert_eq!(energy_drift_note(&[]), None);
    }
}
