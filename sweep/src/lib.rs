//! # sweep
//!
//! Expands JSON manifests into jobs, runs them in parallel, and writes
//! ensemble-averaged observables to HDF5. The `sweep` binary is a thin
//! command-line layer over these modules:
//!
//! * [`manifest`]: raw JSON -> validated parameter points (two phases; the key table).
//! * [`plan`]: points x seeds -> jobs with canonical, content-derived ids and engine seeds.
//! * [`run`]: the rayon pool, the single writer thread, resume, shards, assembly.
//! * [`store`]: every path and HDF5 name: sweep directory, job files, the ensemble file and its reader.
//! * [`status`]: what is done, error against run time, seeds needed for a target error.
//! * [`stdout`]: what the binary prints on stdout ([`out!`], [`outln!`]): a closed pipe ends it quietly.
//! * [`stderr`]: progress lines, warnings and errors ([`errln!`]): a stderr that cannot take them loses them, never the run.
//! * [`export`]: CSV and JSON views of an ensemble file.
//! * [`exponents`]: `sweep fit`: power-law exponents over a time window, errors from the seeds.
//! * [`bench`]: the engine benchmark behind `sweep bench`.
//! * [`cost`]: kinetic-theory cost estimates for `sweep check` and scheduling.
//! * [`memory`]: memory per job against the machine's, decided before running.
//! * [`progress`]: progress bar or log lines on stderr.
//! * [`provenance`]: tool version, git commit, host, times.
//! * [`slurm`]: `sweep slurm`: job arrays of shards, follow-up assembly, the cluster view.
//! * [`fss`]: finite-size scaling collapse and fits.
//! * [`plot`]: the figure module (log-log curves with error bands, SVG and PNG).
//! * [`figures`]: `sweep plot`: an observable of every point of an ensemble file.
//! * [`args`]: clap parsers of whole-number options (`--jobs`, `--n`, ...): the option, the value and the range in the message.
//! * [`text`]: the wording of counts in messages ("1 job", "2 jobs").
//! * [`accuracy`]: `sweep accuracy`: viscoelastic head-on collisions, error against step and wall time.

pub mod accuracy;
pub mod args;
pub mod bck;
pub mod bench;
pub mod cost;
pub mod exponents;
pub mod export;
pub mod figures;
pub mod fss;
pub mod hugepages;
pub mod manifest;
pub mod memory;
pub mod plan;
pub mod plot;
pub mod progress;
pub mod provenance;
pub mod run;
pub mod slurm;
pub mod status;
pub mod stderr;
pub mod stdout;
pub mod store;
pub mod text;
