//! Events: each particle holds its earliest predicted event (a collision
//! candidate and a cell crossing); the calendar orders particles by that time.
//! Stale collisions are recognised by per-particle collision counters and
//! re-predicted when they reach the top (lazy invalidation).

pub mod calendar;
pub mod predict;

pub use calendar::EventQueue;

/// No partner: no collision candidate.
pub const NO_PARTNER: u32 = u32::MAX;
