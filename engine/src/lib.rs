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
//! assert_eq!(t[0], 1.0);
//! assert!(t[10] < 1.0);
//! ```

pub mod error;
pub mod geometry;
pub mod observe;
pub mod output;
pub mod soft;
pub mod spec;

pub use error::{EngineError, ParamError};
pub use output::{Progress, Realization};
pub use spec::SceneSpec;

/// Runs one realization of `spec` with the random stream seeded by `seed`
/// (Xoshiro256++). The same (spec, seed) gives bitwise-identical output.
pub fn run(spec: &SceneSpec, seed: u64, progress: &dyn Progress) -> Result<Realization, EngineError> {
    let errs = spec.validate();
    if !errs.is_empty() {
        return Err(EngineError::InvalidParameters(errs));
    }
    let _ = (seed, progress);
    todo!("engine core lands in the next commit")
}

/// Name of the random number generator, recorded in every output file.
pub const RNG_ALGORITHM: &str = "Xoshiro256++ (rand_xoshiro), seeded with seed_from_u64 (SplitMix64)";
