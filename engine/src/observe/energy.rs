//! Granular temperatures (physics.md section 7), normalised by the initial
//! particle number `n0`.

use crate::geometry::vector::{norm2, Vector};

/// T = (2/D) (1/N0) sum m v^2 / 2 for unit masses.
pub fn translational_temperature<'a, const D: usize>(
    vel: impl Iterator<Item = &'a Vector<D>>,
    n0: usize,
) -> f64 {
    vel.map(norm2).sum::<f64>() / (D * n0) as f64
}

/// K = (2/(2D-3)) (1/N0) sum I w^2 / 2 with I = q/4 (unit mass and diameter).
pub fn rotational_temperature(spin: &[f64], dim: usize, q: f64, n0: usize) -> f64 {
    let inertia = q / 4.0;
    spin.iter().map(|w| inertia * w * w).sum::<f64>() / ((2 * dim - 3) * n0) as f64
}

/// Total momentum (unit masses).
pub fn momentum<'a, const D: usize>(vel: impl Iterator<Item = &'a Vector<D>>) -> Vector<D> {
    let mut p = [0.0; D];
    for v in vel {
        for k in 0..D {
            p[k] += v[k];
        }
    }
    p
}
