//! Finite-size scaling (see `physics.md` section 9).
