//! Finite-size scaling (`physics.md` section 9): estimate theta and z from
//! T(t, L) = L^{-z theta} f(t / L^z) by minimising an objective collapse
//! quality over (theta, z), with bootstrap errors over realizations.
//!
//! Module map:
//! * [`data`]: the in-memory input ([`SizeSeries`], one per system size)
//!   and grouping into series that differ only in L;
//! * [`reader`]: reads those from ensemble HDF5 files (the one place that
//!   knows path and attribute names), and writes files in the same layout;
//! * [`quality`]: the collapse-quality measure S (about 1 for a collapse
//!   within the errors);
//! * [`fit`]: minimisation of S, the direct power-law fit of T(t) and the
//!   late-time exponent eta;
//! * [`bootstrap`]: errors by resampling seeds, and sensitivity to the window;
//! * [`synthetic`]: ensembles with known exponents (tests, demonstrations);
//! * [`cli`]: the `sweep collapse` subcommand (arguments, tables, JSON, plots).
//!
//! The library entry point is [`analyse`]: one group of [`SizeSeries`] in,
//! a [`CollapseResult`] out.

pub mod bootstrap;
pub mod cli;
pub mod data;
pub mod fit;
pub mod quality;
pub mod reader;
pub mod synthetic;

pub use bootstrap::{analyse, AnalysisOptions, CollapseResult, WindowVariant};
pub use data::{group_series, Group, SizeSeries};
pub use fit::{CollapseOptions, Optimum};
pub use quality::{LogCurve, Quality};

/// Errors of the finite-size-scaling analysis; messages say what to change.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FssError {
    #[error("{0}")]
    MixedGroup(String),
    #[error("{0}")]
    DuplicateSize(String),
    #[error("a collapse needs at least 2 system sizes, got {n}{context}")]
    TooFewSizes { n: usize, context: String },
    #[error("{source_name}: {message}")]
    BadSeries {
        source_name: String,
        message: String,
    },
    #[error("{path}: {message}")]
    Read { path: String, message: String },
    /// A parameter name given to an option that no point has.
    #[error("{0}")]
    UnknownParameter(String),
    #[error("no collapse possible: {0}")]
    NoOverlap(String),
    #[error("{0}")]
    Plot(#[from] crate::plot::PlotError),
}
