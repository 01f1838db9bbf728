//! Scenes: an initial condition, a dynamics and a sampling schedule, run
//! as one realization. The single `match` that turns a scene's law spec into
//! a concrete collision law lives here, so the event loop is monomorphised
//! for each law and dimension.

pub mod aggregation;
pub mod explosion;
pub mod extras;
pub mod free_cooling;
pub mod start;

use crate::error::EngineError;
use crate::output::{Progress, Realization};
use crate::spec::SceneSpec;

pub fn run(
    spec: &SceneSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
    match spec {
        SceneSpec::FreeCooling(s) => free_cooling::run(s, seed, progress),
        SceneSpec::Aggregation(s) => aggregation::run(s, seed, progress),
        SceneSpec::Explosion(s) => explosion::run(s, seed, progress),
        SceneSpec::ViscoelasticExplosion(s) => crate::soft::run(s, seed, progress),
    }
}
