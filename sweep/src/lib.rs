//! # sweep
//!
//! Expands JSON manifests into jobs, runs them in parallel, and writes
//! ensemble-averaged observables to HDF5.

pub mod accuracy;
pub mod fss;
pub mod plot;
