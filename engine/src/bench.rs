//! Throughput measurement: build a thermal state of N spheres and time a
//! fixed number of collisions, set-up excluded. Used by `sweep bench`.

use crate::edmd::Edmd;
use crate::error::EngineError;
use crate::geometry::PeriodicBox;
use crate::laws::{CollisionLaw, Rough, Smooth};
use crate::output::Silent;
use crate::random::Stream;
use crate::scenes::extras::ExtrasRecorder;
use crate::spec::{unit_sphere_volume, Extras, GasSpec, LawSpec};
use std::time::Instant;

#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    pub n: usize,
    /// Box side used: (N v_D / phi)^(1/D).
    pub side: f64,
    pub setup_seconds: f64,
    pub seconds: f64,
    /// One sample time after the run: a synchronisation (advance every
    /// particle, re-sort memory, rebuild the calendar) and the extras asked
    /// for (see [`run_with_extras`]).
    pub sample_seconds: f64,
    pub collisions: u64,
    pub events: u64,
    pub crossings: u64,
    /// Heap bytes per particle held by the dynamics (not the process peak).
    pub state_bytes_per_particle: usize,
    /// Whether the event loop asked for memory ahead (`Edmd::prefetch`: on
    /// where the state outgrows the L2 cache, so it depends on the machine).
    pub memory_hints: bool,
}

impl BenchReport {
    pub fn collisions_per_second(&self) -> f64 {
        self.collisions as f64 / self.seconds
    }
}

pub fn run(
    dim: usize,
    n: usize,
    phi: f64,
    law: LawSpec,
    collisions: u64,
) -> Result<BenchReport, EngineError> {
    run_with_extras(dim, n, phi, law, collisions, Extras::default())
}

/// [`run`], with `sample_seconds` also timing the optional observables
/// `extras` once on the final state (`sweep check` prices sample times so).
pub fn run_with_extras(
    dim: usize,
    n: usize,
    phi: f64,
    law: LawSpec,
    collisions: u64,
    extras: Extras,
) -> Result<BenchReport, EngineError> {
    let side = (n as f64 * unit_sphere_volume(dim) / phi).powf(1.0 / dim as f64);
    let mut errs = vec![];
    GasSpec { dim, side, phi }.validate(&mut errs);
    law.validate(&mut errs);
    if !errs.is_empty() {
        return Err(errs.into());
    }
    // What a scene would run (beta = -1: the smooth law, without spins).
    match (dim, law.as_run()) {
        (2, LawSpec::Smooth(r)) => {
            go::<2, _>(side, n, phi, Smooth::new(r), None, collisions, extras)
        }
        (
            2,
            LawSpec::Rough {
                restitution,
                beta,
                q,
            },
        ) => go::<2, _>(
            side,
            n,
            phi,
            Rough::new(restitution, beta, q),
            Some(q),
            collisions,
            extras,
        ),
        (_, LawSpec::Smooth(r)) => {
            go::<3, _>(side, n, phi, Smooth::new(r), None, collisions, extras)
        }
        (
            _,
            LawSpec::Rough {
                restitution,
                beta,
                q,
            },
        ) => go::<3, _>(
            side,
            n,
            phi,
            Rough::new(restitution, beta, q),
            Some(q),
            collisions,
            extras,
        ),
    }
}

/// A bench stops (with fewer collisions than asked for) once it has handled
/// this many events per collision asked for; a gas makes 2-3. A small
/// dissipative gas can freeze: found with 330 rough spheres (beta = 0.5,
/// phi = 0.1), whose temperature fell to 1e-33 while nearly every event
/// became a cell crossing, so the doubling of `t` never reached 2e5
/// collisions and `sweep check` hung.
pub const MAX_EVENTS_PER_COLLISION: u64 = 20;

fn go<const D: usize, L: CollisionLaw<D>>(
    side: f64,
    n: usize,
    phi: f64,
    law: L,
    q: Option<f64>,
    collisions: u64,
    extras: Extras,
) -> Result<BenchReport, EngineError> {
    let start = Instant::now();
    let mut rng = Stream::new(12345);
    let bx = PeriodicBox::<D>::new(side);
    let mut notes = vec![];
    let spin = q.map(|q| (q, 1.0));
    let p = crate::scenes::start::thermal_gas::<D>(&mut rng, &bx, n, phi, spin, &mut notes)?;
    let mut sim = Edmd::new(bx, p, law, 1e-3);
    let setup_seconds = start.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let mut t = 1.0;
    let max_events = MAX_EVENTS_PER_COLLISION * collisions.max(1000);
    while sim.collisions < collisions && sim.events < max_events {
        if !sim.run_until(t, collisions, &Silent)? {
            break;
        }
        t *= 2.0;
        if sim.collisions == 0 && t > 1e12 {
            break;
        }
    }
    let seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    sim.synchronise(&Silent);
    ExtrasRecorder::new(extras, n).record_from(side, &sim);
    let sample_seconds = t1.elapsed().as_secs_f64();
    Ok(BenchReport {
        n,
        side,
        setup_seconds,
        seconds,
        sample_seconds,
        collisions: sim.collisions,
        events: sim.events,
        crossings: sim.crossings,
        state_bytes_per_particle: sim.bytes_per_particle(),
        memory_hints: sim.prefetch,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Restitution;

    /// Found by a review: `sweep bench --r 1.5` ran energy-gaining
    /// collisions into an "inelastic collapse" whose remedy was "raise r",
    /// and `--beta 3` ran until killed; the law is now checked as a
    /// manifest's is.
    #[test]
    fn an_out_of_range_law_is_refused() {
        let smooth = |r0| {
            LawSpec::Smooth(Restitution {
                r0,
                delta: 0.0,
                sigma: f64::INFINITY,
            })
        };
        let err = run(2, 1000, 0.2, smooth(1.5), 100).unwrap_err().to_string();
        assert!(err.contains("r = 1.5"), "{err}");
        let rough = LawSpec::Rough {
            restitution: Restitution {
                r0: 1.0,
                delta: 0.0,
                sigma: f64::INFINITY,
            },
            beta: 3.0,
            q: 0.5,
        };
        let err = run(2, 1000, 0.2, rough, 100).unwrap_err().to_string();
        assert!(err.contains("beta = 3"), "{err}");
        assert!(run(2, 1000, 0.2, smooth(0.9), 100).is_ok());
    }

    /// A small rough gas that cools for ever (T ~ 1e-33 long before 2e5
    /// collisions; only free flights are left) ends the bench at the event
    /// limit with the collisions it made, instead of doubling `t` for ever.
    #[test]
    fn a_freezing_gas_stops_at_the_event_limit() {
        let law = LawSpec::Rough {
            restitution: Restitution {
                r0: 1.0,
                delta: 0.0,
                sigma: f64::INFINITY,
            },
            beta: 0.5,
            q: 0.5,
        };
        let asked = 200_000;
        let rep = run(2, 200, 0.1, law, asked).unwrap();
        assert!(rep.collisions > 1000 && rep.collisions < asked, "{rep:?}");
        let limit = MAX_EVENTS_PER_COLLISION * asked;
        assert!(rep.events >= limit && rep.events < 3 * limit, "{rep:?}");
    }

    /// A thermal gas makes its collisions well within the limit.
    #[test]
    fn a_thermal_gas_makes_every_collision_asked_for() {
        let law = LawSpec::Smooth(Restitution {
            r0: 0.9,
            delta: 1e-4,
            sigma: f64::INFINITY,
        });
        let rep = run(3, 2000, 0.2, law, 50_000).unwrap();
        assert_eq!(rep.collisions, 50_000);
        assert!(rep.events < 4 * rep.collisions, "{rep:?}");
    }
}
