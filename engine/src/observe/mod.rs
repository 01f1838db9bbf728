//! Observables: pure functions of a state, separate from when they are
//! sampled (the scenes own the schedule).

pub mod clusters;
pub mod energy;
pub mod explosion;
pub mod velocity;
