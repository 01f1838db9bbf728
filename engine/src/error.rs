//! Typed errors of the engine. Messages say what went wrong and what to do.

use thiserror::Error;

/// One parameter outside its allowed range.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("{field} = {value} is out of range: {allowed}")]
pub struct ParamError {
    /// The manifest key, e.g. `phi`.
    pub field: String,
    /// The offending value, as the user wrote it or as computed.
    pub value: String,
    /// The allowed range, in words, e.g. `0 < phi < 0.64 (random close packing in 3D)`.
    pub allowed: String,
}

impl ParamError {
    pub fn new(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: readable_number(value.to_string()),
            allowed: allowed.into(),
        }
    }
}

/// A number as `Display` writes it, in exponent form where that runs to
/// more than 16 digits (`L = 1e300` printed 301 of them).
pub fn readable_number(text: String) -> String {
    if text.parse::<i128>().is_ok() {
        // An integer as written, every digit (a count of 10^17 is exact).
        return text;
    }
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && text.len() > 16 && (x.abs() >= 1e16 || x.abs() < 1e-6) => {
            format!("{x:e}")
        }
        _ => text,
    }
}

#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EngineError {
    #[error("invalid parameters: {}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("; "))]
    InvalidParameters(Vec<ParamError>),

    #[error(
        "inelastic collapse at t = {time:.6e}: {collisions} collisions within a time {last_interval:.3e}, \
         far more than kinetic theory allows (last pair: particles {particles:?}); {remedy}"
    )]
    InelasticCollapse {
        time: f64,
        particles: Vec<usize>,
        collisions: u64,
        last_interval: f64,
        /// What to change (depends on whether the law has a cut-off).
        remedy: String,
    },

    #[error("could not place {n} particles at phi = {phi:.4}: {remedy}")]
    PackingFailed {
        n: usize,
        phi: f64,
        attempts: u64,
        remedy: String,
    },

    #[error("{what} needs about {needed_bytes} bytes but only {available_bytes} are available; {remedy}")]
    TooLarge {
        what: String,
        needed_bytes: u64,
        available_bytes: u64,
        remedy: String,
    },

    #[error("numerical instability at t = {time:.6e}: {what}; {remedy}")]
    Unstable {
        time: f64,
        what: String,
        remedy: String,
    },

    #[error("run cancelled at t = {time:.6e}")]
    Cancelled { time: f64 },

    #[error("checkpoint: {0}")]
    Checkpoint(String),
}

impl From<Vec<ParamError>> for EngineError {
    fn from(v: Vec<ParamError>) -> Self {
        EngineError::InvalidParameters(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_and_tiny_values_are_written_with_an_exponent() {
        assert_eq!(ParamError::new("L", 1e300, "").value, "1e300");
        assert_eq!(ParamError::new("delta", 1e-30, "").value, "1e-30");
        assert_eq!(
            ParamError::new("phi", 0.30000000000000004, "").value,
            "0.30000000000000004"
        );
        assert_eq!(ParamError::new("L", 220.0, "").value, "220");
        assert_eq!(
            ParamError::new("samples", 99999999999999999u64, "").value,
            "99999999999999999"
        );
        assert_eq!(
            ParamError::new("scene", "fre_cooling", "").value,
            "fre_cooling"
        );
    }
}
