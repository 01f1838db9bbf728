//! Free cooling of a homogeneous granular gas: thermal start at T(0) = 1,
//! smooth or rough inelastic collisions, T(t) (and K(t) for rough particles)
//! sampled on the log-spaced grid.

use super::extras::ExtrasRecorder;
use crate::checkpoint::{empty_or, exactly, offer, Checkpoint, CheckpointSink};
use crate::edmd::Edmd;
use crate::error::EngineError;
use crate::geometry::PeriodicBox;
use crate::laws::{CollisionLaw, Rough, Smooth};
use crate::observe::energy::{rotational_temperature, translational_temperature};
use crate::output::{Progress, Realization, Series, StopReason};
use crate::random::Stream;
use crate::spec::{FreeCoolingSpec, LawSpec, SceneSpec};
use crate::theory;

pub fn run(
    spec: &FreeCoolingSpec,
    seed: u64,
    progress: &dyn Progress,
    resume: Option<Checkpoint>,
    sink: &mut dyn CheckpointSink,
) -> Result<Realization, EngineError> {
    let go = Run {
        spec,
        seed,
        progress,
        resume,
    };
    // dim is 2 or 3 (validated): everything that is not 2D runs in 3D.
    // beta = -1 runs as smooth particles (see `LawSpec::couples_rotation`).
    match (spec.gas.dim, spec.law.as_run()) {
        (2, LawSpec::Smooth(r)) => go.with::<2, _>(Smooth::new(r), None, sink),
        (
            2,
            LawSpec::Rough {
                restitution,
                beta,
                q,
            },
        ) => go.with::<2, _>(Rough::new(restitution, beta, q), Some(q), sink),
        (
            _,
            LawSpec::Rough {
                restitution,
                beta,
                q,
            },
        ) => go.with::<3, _>(Rough::new(restitution, beta, q), Some(q), sink),
        (_, LawSpec::Smooth(r)) => go.with::<3, _>(Smooth::new(r), None, sink),
    }
}

/// Enskog mean free time at T = 1 for this gas: the initial collision time
/// it records. Not measured: an inelastic gas cools while its particles
/// collide once, which stretched the measured time by about 2-10 % at
/// r = 0.9-0.5 (12 % at 0.3) in a dilute 2D gas (builds before session 15; found by a user
/// audit), and its collision rate at a given T changes within the first
/// collision per particle (at r = 0.1, 3 % within the first quarter),
/// so no short measurement is independent of r. Users who want the
/// measured rate have `collisions_per_particle`.
pub fn mean_free_time(spec: &FreeCoolingSpec) -> f64 {
    let g = &spec.gas;
    1.0 / theory::collision_frequency(g.dim, g.number_density(), g.realised_phi(), 1.0)
}

/// The arguments of one run, before the law picks the dimension and type.
struct Run<'a> {
    spec: &'a FreeCoolingSpec,
    seed: u64,
    progress: &'a dyn Progress,
    resume: Option<Checkpoint>,
}

/// Everything a run carries from one safe point to the next.
struct State<const D: usize, L: CollisionLaw<D>> {
    sim: Edmd<D, L>,
    temp: Vec<f64>,
    rot: Vec<f64>,
    cpp: Vec<f64>,
    extras: ExtrasRecorder,
    notes: Vec<String>,
}

impl<const D: usize, L: CollisionLaw<D>> State<D, L> {
    fn new(spec: &FreeCoolingSpec, law: L, q: Option<f64>, seed: u64) -> Result<Self, EngineError> {
        let mut rng = Stream::new(seed);
        let n = spec.gas.n_particles();
        let bx = PeriodicBox::<D>::new(spec.gas.side);
        let mut notes = vec![];
        if law.allows_collapse() {
            notes.push(
                "delta = 0 with r < 1: inelastic collapse is possible and would stop the run"
                    .into(),
            );
        }
        if spec.law.rotation_decoupled() {
            notes.push(
                "beta = -1: rotation is decoupled (K = K0 for ever), run as smooth particles; \
                 K and K_over_T are not stored"
                    .into(),
            );
        }
        let spin = q
            .filter(|_| L::NEEDS_SPIN)
            .map(|q| (q, spec.k0.unwrap_or(1.0)));
        let particles =
            super::start::thermal_gas::<D>(&mut rng, &bx, n, spec.gas.phi, spin, &mut notes)?;
        Ok(Self {
            sim: Edmd::new(bx, particles, law, mean_free_time(spec)),
            temp: vec![],
            rot: vec![],
            cpp: vec![],
            extras: ExtrasRecorder::new(spec.extras, n),
            notes,
        })
    }

    fn checkpoint(&self, spec: &FreeCoolingSpec, seed: u64, next: usize) -> Checkpoint {
        let mut w = self
            .sim
            .checkpoint_writer(&SceneSpec::FreeCooling(*spec), seed, next);
        w.f64s(&self.temp);
        w.f64s(&self.rot);
        w.f64s(&self.cpp);
        self.extras.save(&mut w);
        w.strs(&self.notes);
        w.finish()
    }

    /// The state `checkpoint` saved, and the index of its next sample.
    fn restore(
        spec: &FreeCoolingSpec,
        law: L,
        seed: u64,
        c: Checkpoint,
    ) -> Result<(Self, usize), EngineError> {
        let whole = SceneSpec::FreeCooling(*spec);
        let (mut sim, mut r, next) = Edmd::resume(&c, &whole, seed, spec.gas.side, law)?;
        let temp = exactly(r.f64s()?, next, "T")?;
        let mut rot = empty_or(r.f64s()?, next, "K")?;
        if !L::NEEDS_SPIN {
            // A beta = -1 checkpoint of a build that ran it with the rough
            // law (before session 9): the same trajectory bit for bit, but
            // its spins and K are no longer kept.
            sim.p.spin = vec![];
            rot.clear();
        }
        let s = Self {
            sim,
            temp,
            rot,
            cpp: exactly(r.f64s()?, next, "collisions per particle")?,
            extras: ExtrasRecorder::restore(spec.extras, spec.gas.n_particles(), &mut r)?,
            notes: r.strs()?,
        };
        r.finish()?;
        Ok((s, next))
    }
}

impl Run<'_> {
    fn with<const D: usize, L: CollisionLaw<D>>(
        self,
        law: L,
        q: Option<f64>,
        sink: &mut dyn CheckpointSink,
    ) -> Result<Realization, EngineError> {
        let Run {
            spec,
            seed,
            progress,
            resume,
        } = self;
        let (mut st, first) = match resume {
            Some(c) => State::restore(spec, law, seed, c)?,
            None => (State::new(spec, law, q, seed)?, 0),
        };
        st.sim.pause_at_sync = true;
        let n = spec.gas.n_particles();
        let times = spec.grid.times();
        let max_coll = spec.max_collisions.unwrap_or(u64::MAX);
        let mut stop = StopReason::Completed;
        for (k, &t) in times.iter().enumerate().skip(first) {
            // The t = 0 sample is the initial state (T(0) = 1 exactly), taken
            // before the collisions due at t = 0 that a lattice start can leave
            // (pairs at contact, approaching): found with phi = 0.5, r = 0 in 2D,
            // where T(0) read 0.9985.
            while t > 0.0
                && stop == StopReason::Completed
                && !st.sim.run_until(t, max_coll, progress)?
            {
                if std::mem::take(&mut st.sim.paused) {
                    offer(sink, || st.checkpoint(spec, seed, k));
                } else {
                    stop = StopReason::CollisionLimit;
                }
            }
            if stop != StopReason::Completed {
                // The state is no longer that of a sample time: the series end here.
                st.notes.push(format!(
                    "max_collisions = {max_coll} reached at t = {:.4e}: series end at sample {} of {}",
                    st.sim.time(),
                    st.temp.len(),
                    times.len()
                ));
                break;
            }
            st.sim.synchronise(progress);
            let sim = &st.sim;
            st.temp
                .push(translational_temperature(sim.p.velocities(), n));
            if let Some(q) = q {
                st.rot.push(rotational_temperature(&sim.p.spin, D, q, n));
            }
            st.cpp.push(2.0 * sim.collisions as f64 / n as f64);
            st.extras.record_from(spec.gas.side, sim);
            if stop == StopReason::Completed && k + 1 < times.len() {
                offer(sink, || st.checkpoint(spec, seed, k + 1));
            }
        }
        let State {
            sim,
            temp,
            rot,
            cpp,
            extras,
            notes,
        } = st;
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
        Ok(Realization {
            time: times[..temp.len()].to_vec(),
            series,
            histograms,
            snapshots: vec![],
            n_particles: n,
            collisions: sim.collisions,
            events: sim.events,
            initial_collision_time: mean_free_time(spec),
            stop,
            notes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::NoCheckpoints;
    use crate::output::Silent;
    use crate::spec::{Extras, GasSpec, Restitution, SampleGrid};

    /// Keeps the checkpoint offered at the `k`-th safe point.
    struct At(usize, Option<Checkpoint>);
    impl CheckpointSink for At {
        fn due(&mut self) -> bool {
            self.0 = self.0.saturating_sub(1);
            self.0 == 0 && self.1.is_none()
        }
        fn save(&mut self, c: Checkpoint) {
            self.1 = Some(c);
        }
    }

    /// Builds before session 9 ran beta = -1 with the rough law and saved
    /// its spins and K: such a checkpoint resumes into the smooth run of
    /// this build and ends exactly where a fresh run does.
    #[test]
    fn a_rough_law_checkpoint_of_beta_minus_one_resumes_as_smooth() {
        let restitution = Restitution::constant(0.8);
        let spec = FreeCoolingSpec {
            gas: GasSpec {
                dim: 2,
                side: 30.0,
                phi: 0.2,
            },
            law: LawSpec::Rough {
                restitution,
                beta: -1.0,
                q: 0.5,
            },
            k0: None,
            grid: SampleGrid {
                t_max: 20.0,
                t_first: 0.1,
                samples: 12,
            },
            max_collisions: None,
            extras: Extras::default(),
        };
        let go = |resume| Run {
            spec: &spec,
            seed: 7,
            progress: &Silent,
            resume,
        };
        let mut old = At(6, None);
        let rough = go(None).with::<2, _>(Rough::new(restitution, -1.0, 0.5), Some(0.5), &mut old);
        assert!(rough.unwrap().series.iter().any(|s| s.name == "K"));
        let c = old.1.expect("a checkpoint");
        let fresh = run(&spec, 7, &Silent, None, &mut NoCheckpoints).unwrap();
        // Twice: the resumed run's own checkpoints must be valid too.
        let mut again = At(2, None);
        let resumed = run(&spec, 7, &Silent, Some(c), &mut again).unwrap();
        assert_eq!(resumed.series("T"), fresh.series("T"));
        assert!(resumed.series("K").is_none());
        assert!(again.1.is_some());
        let twice = run(&spec, 7, &Silent, again.1, &mut NoCheckpoints).unwrap();
        assert_eq!(twice.series("T"), fresh.series("T"));
    }
}
