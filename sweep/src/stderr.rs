//! Everything the `sweep` library and binary print on stderr (progress
//! lines, warnings, the final error) goes through [`errln!`] instead of
//! `eprintln!`, which panics when the write fails. Those lines are for a
//! person watching; losing them must never cost the run. Found with
//! `sweep run m.json 2>&1 | head -1`: the first progress line after `head`
//! exited panicked, and the sweep died (status 101) before it wrote its
//! HDF5 file; with stderr on a full device it died before any job. The same
//! happens to a campaign piped into `tee` when the terminal running `tee`
//! closes. Now the lines are dropped and the sweep finishes.
//!
//! [`errln!`]: crate::errln

use std::fmt;
use std::io::{self, Write};

/// Writes `args` to stderr, ignoring a failure: what [`errln!`](crate::errln)
/// expands to.
pub fn write(args: fmt::Arguments) {
    let _ = io::stderr().lock().write_fmt(args);
}

/// `eprintln!` that never panics: a line stderr cannot take is dropped.
#[macro_export]
macro_rules! errln {
    () => {
        $crate::stderr::write(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::stderr::write(format_args!("{}\n", format_args!($($arg)*)))
    };
}
