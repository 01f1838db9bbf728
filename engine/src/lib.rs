//! # granular-engine
//!
//! Runs one realization of a granular-gas scene and returns sampled
//! observables. No file formats, no command line: the `sweep` crate owns those.
//!
//! Module map:
//! * [`geometry`]: vectors over a const generic dimension, the periodic box, the cell grid.
//! * [`spec`]: typed, validated parameters of every scene (what manifests map onto).
//! * [`output`]: what a realization returns (series on a log-spaced time grid).
//! * [`error`]: typed errors whose messages name the cause and the remedy.
//! * [`particles`]: structure-of-arrays state, advanced lazily.
//! * [`events`]: pair and cell-crossing prediction, the event calendar.
//! * [`laws`]: collision laws (smooth, rough) behind one trait.
//! * [`edmd`]: the event loop, generic over dimension and law.
//! * [`checkpoint`]: the state of a running realization as self-verifying
//!   bytes, to stop a long run and continue it bitwise identically.
//! * [`init`], [`random`]: initial states from a seeded Xoshiro256++ stream.
//! * [`observe`]: observables as pure functions of a state.
//! * [`scenes`]: free cooling (and more), each a named scene with typed parameters.
//! * [`theory`]: kinetic-theory predictions (Enskog, Haff, Sonine).
//! * [`bench`]: collisions-per-second measurement.
//! * [`prefetch`]: cache-line hints for the event loop (the engine's one `unsafe`).
//! * [`soft`]: force-based MD of viscoelastic particles (no event queue).
//!
//! ```
//! use engine::spec::*;
//! let spec = SceneSpec::FreeCooling(FreeCoolingSpec {
//!     gas: GasSpec { dim: 2, side: 20.0, phi: 0.1 },
//!     law: LawSpec::Smooth(Restitution { r0: 0.9, delta: 1e-4, sigma: f64::INFINITY }),
//!     k0: None,
//!     grid: SampleGrid { t_max: 5.0, t_first: 0.1, samples: 10 },
//!     max_collisions: None,
//!     extras: Extras::default(),
//! });
//! let out = engine::run(&spec, 42, &engine::output::Silent).unwrap();
//! let t = out.series("T").unwrap();
//! assert!((t[0] - 1.0).abs() < 1e-12);
//! assert!(t[10] < 1.0);
//! ```

pub mod bench;
pub mod checkpoint;
pub mod edmd;
pub mod error;
pub mod events;
pub mod geometry;
pub mod init;
pub mod laws;
pub mod observe;
pub mod output;
pub mod particles;
pub mod prefetch;
pub mod random;
pub mod scenes;
pub mod soft;
pub mod spec;
pub mod theory;

pub use checkpoint::{Checkpoint, CheckpointSink, NoCheckpoints};
pub use error::{EngineError, ParamError};
pub use output::{Progress, Realization};
pub use spec::SceneSpec;

/// Runs one realization of `spec` with the random stream seeded by `seed`
/// (Xoshiro256++). The same (spec, seed) gives bitwise-identical output.
pub fn run(
    spec: &SceneSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
    run_resumable(spec, seed, progress, None, &mut NoCheckpoints)
}

/// [`run`] that offers checkpoints to `sink` (at every sample and at safe
/// points in between, see [`checkpoint`]) and, given `resume`, continues
/// from a checkpoint a run of the same (spec, seed) took (its bytes are
/// dropped once the state is restored). The result is
/// bitwise identical to [`run`]'s, however often the run was stopped and
/// resumed. A checkpoint of another spec or seed is refused with
/// [`EngineError::Checkpoint`] (start again without it).
///
/// ```
/// use engine::spec::*;
/// use engine::{Checkpoint, CheckpointSink};
/// /// Keeps the latest checkpoint in memory.
/// struct Latest(Option<Checkpoint>);
/// impl CheckpointSink for Latest {
///     fn due(&mut self) -> bool { true }
///     fn save(&mut self, c: Checkpoint) { self.0 = Some(c) }
/// }
/// let spec = SceneSpec::FreeCooling(FreeCoolingSpec {
///     gas: GasSpec { dim: 2, side: 20.0, phi: 0.1 },
///     law: LawSpec::Smooth(Restitution { r0: 0.9, delta: 1e-4, sigma: f64::INFINITY }),
///     k0: None,
///     grid: SampleGrid { t_max: 5.0, t_first: 0.1, samples: 10 },
///     max_collisions: None,
///     extras: Extras::default(),
/// });
/// let whole = engine::run(&spec, 42, &engine::output::Silent).unwrap();
/// let mut sink = Latest(None);
/// engine::run_resumable(&spec, 42, &engine::output::Silent, None, &mut sink).unwrap();
/// // Bytes as read back from a file, then the rest of the run from there.
/// let c = Checkpoint::from_bytes(sink.0.unwrap().into_bytes()).unwrap();
/// let resumed = engine::run_resumable(&spec, 42, &engine::output::Silent, Some(c), &mut engine::NoCheckpoints).unwrap();
/// assert_eq!(format!("{whole:?}"), format!("{resumed:?}"));
/// ```
pub fn run_resumable(
    spec: &SceneSpec,
    seed: u64,
    progress: &dyn Progress,
    resume: Option<Checkpoint>,
    sink: &mut dyn CheckpointSink,
) -> Result<Realization, EngineError> {
    let errs = spec.validate();
    if !errs.is_empty() {
        return Err(EngineError::InvalidParameters(errs));
    }
    scenes::run(spec, seed, progress, resume, sink)
}

/// Name of the random number generator, recorded in every output file.
pub const RNG_ALGORITHM: &str =
    "Xoshiro256++ (rand_xoshiro), seeded with seed_from_u64 (SplitMix64)";
