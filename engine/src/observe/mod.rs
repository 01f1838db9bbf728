//! Pure computations of observables from a particle state (no scheduling):
//! the scenes call them at their sample times.

pub mod explosion;
