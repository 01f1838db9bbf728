//! Particle state as a structure of arrays. Positions are stored at each
//! particle's own last-update time (`time`), so moving particles are advanced
//! lazily: only the particles an event touches are updated. Spin, mass and
//! radius arrays exist only when a collision law or scene needs them, so a
//! smooth gas of equal spheres carries no rotational state at all.

use crate::geometry::vector::{add_scaled, Vector};

/// Number of angular-velocity components in D dimensions: 1 in 2D (a scalar
/// about z), 3 in 3D.
pub const fn spin_components(d: usize) -> usize {
    d * (d - 1) / 2
}

#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    /// Position at the particle's local time `time[i]`.
    pub pos: Vec<Vector<D>>,
    pub vel: Vec<Vector<D>>,
    /// Local time of `pos`, relative to the simulation's time origin.
    pub time: Vec<f64>,
    /// Angular velocities, `spin_components(D)` per particle; empty for smooth laws.
    pub spin: Vec<f64>,
}

impl<const D: usize> Particles<D> {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Position of particle `i` at time `t` (not wrapped into the box).
    #[inline(always)]
    pub fn position_at(&self, i: usize, t: f64) -> Vector<D> {
        add_scaled(&self.pos[i], t - self.time[i], &self.vel[i])
    }

    /// Moves particle `i` forward to time `t`.
    #[inline(always)]
    pub fn advance(&mut self, i: usize, t: f64) {
        self.pos[i] = self.position_at(i, t);
        self.time[i] = t;
    }

    /// Angular velocity of particle `i` (empty slice without spin).
    #[inline(always)]
    pub fn spin_of(&self, i: usize) -> &[f64] {
        let s = spin_components(D);
        if self.spin.is_empty() {
            &[]
        } else {
            &self.spin[i * s..(i + 1) * s]
        }
    }

    /// Bytes of heap memory per particle used by these arrays.
    pub fn bytes_per_particle(&self) -> usize {
        let n = self.len().max(1);
        (self.pos.capacity() * std::mem::size_of::<Vector<D>>()
            + self.vel.capacity() * std::mem::size_of::<Vector<D>>()
            + self.time.capacity() * 8
            + self.spin.capacity() * 8)
            / n
    }
}
