//! Scenes: an initial condition, a dynamics and a sampling schedule, run
//! as one realization. The single `match` that turns a scene's law spec into
//! a concrete collision law lives here, so the event loop is monomorphised
//! for each law and dimension.
//!
//! Every scene keeps what it carries between safe points in one `State`
//! struct that can be saved into a [`Checkpoint`] and restored from one.

pub mod aggregation;
pub mod explosion;
pub mod extras;
pub mod free_cooling;
pub mod start;

use crate::checkpoint::{Checkpoint, CheckpointSink};
use crate::error::EngineError;
use crate::output::{Progress, Realization};
use crate::spec::SceneSpec;

/// Runs (or continues from `resume`) one realization, offering checkpoints to `sink`.
pub fn run(
    spec: &SceneSpec,
    seed: u64,
    progress: &dyn Progress,
    resume: Option<Checkpoint>,
    sink: &mut dyn CheckpointSink,
) -> Result<Realization, EngineError> {
    match spec {
        SceneSpec::FreeCooling(s) => free_cooling::run(s, seed, progress, resume, sink),
        SceneSpec::Aggregation(s) => aggregation::run(s, seed, progress, resume, sink),
        SceneSpec::Explosion(s) => explosion::run(s, seed, progress, resume, sink),
        SceneSpec::ViscoelasticExplosion(s) => {
            crate::soft::scene::run_resumable(s, seed, progress, resume, sink)
        }
    }
}
