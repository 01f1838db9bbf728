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
//! * [`init`], [`random`]: initial states from a seeded Xoshiro256++ stream.
//! * [`observe`]: observables as pure functions of a state.
//! * [`scenes`]: free cooling (and more), each a named scene with typed parameters.
//! * [`theory`]: kinetic-theory predictions (Enskog, Haff, Sonine).
//! * [`bench`]: collisions-per-second measurement.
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
pub mod edmd;
pub mod error;
pub mod events;
pub mod geometry;
pub mod init;
pub mod laws;
pub mod observe;
pub mod output;
pub mod particles;
pub mod random;
pub mod scenes;
pub mod soft;
pub mod spec;
pub mod theory;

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
    let errs = spec.validate();
    if !errs.is_empty() {
        return Err(EngineError::InvalidParameters(errs));
    }
    scenes::run(spec, seed, progress)
}

/// Name of the random number generator, recorded in every output file.
pub const RNG_ALGORITHM: &str =
    "Xoshiro256++ (rand_xoshiro), seeded with seed_from_u64 (SplitMix64)";
