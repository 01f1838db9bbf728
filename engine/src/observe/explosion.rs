//! Observables of the explosion scenes (physics.md section 5), as pure
//! functions of a state: positions, velocities, and a mask of the active
//! particles (those that have moved: the impulse particles and every particle
//! that has collided). Shared by the hard-sphere and the viscoelastic
//! explosions. Unit masses.
//!
//! Positions are taken relative to the impulse point `centre` by minimum
//! image, so the results do not depend on where the box is cut, as long as
//! the disturbance has not reached the periodic boundary (distance `L / 2`).
//! Every sum runs in ascending particle index: identical input gives
//! bitwise-identical output.

use crate::geometry::vector::{dot, norm2, Vector};
use crate::geometry::PeriodicBox;

/// R, N_a, E and P_r of one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExplosionObservables {
    /// Radius of disturbance: mean distance of the active particles from
    /// their centre of mass (0 if none).
    pub radius: f64,
    /// Number of active particles N_a.
    pub n_active: usize,
    /// Kinetic energy of all particles, `sum v^2 / 2`.
    pub kinetic_energy: f64,
    /// Radial momentum about the impulse point, `sum_active v . d / |d|`,
    /// `d` the minimum-image displacement from `centre` (particles exactly at
    /// the centre contribute 0).
    pub radial_momentum: f64,
}

/// Displacements of the active particles from the impulse point.
fn displacements<'a, const D: usize>(
    bx: &'a PeriodicBox<D>,
    centre: &'a Vector<D>,
    x: &'a [Vector<D>],
    active: &'a [bool],
) -> impl Iterator<Item = (usize, Vector<D>)> + 'a {
    x.iter()
        .zip(active)
        .enumerate()
        .filter(|(_, (_, &a))| a)
        .map(move |(i, (p, _))| (i, bx.min_image(p, centre)))
}

/// Mean distance of the active particles from their centre of mass.
pub fn radius_of_disturbance<const D: usize>(
    bx: &PeriodicBox<D>,
    centre: &Vector<D>,
    x: &[Vector<D>],
    active: &[bool],
) -> f64 {
    let mut cm = [0.0; D];
    let mut n = 0usize;
    for (_, d) in displacements(bx, centre, x, active) {
        for k in 0..D {
            cm[k] += d[k];
        }
        n += 1;
    }
    if n == 0 {
        return 0.0;
    }
    for c in cm.iter_mut() {
        *c /= n as f64;
    }
    let mut s = 0.0;
    for (_, d) in displacements(bx, centre, x, active) {
        let mut r = [0.0; D];
        for k in 0..D {
            r[k] = d[k] - cm[k];
        }
        s += norm2(&r).sqrt();
    }
    s / n as f64
}

/// Kinetic energy `sum v^2 / 2` over all particles (unit masses).
pub fn kinetic_energy<const D: usize>(v: &[Vector<D>]) -> f64 {
    0.5 * v.iter().map(norm2).sum::<f64>()
}

/// Radial momentum `sum_active v . d / |d|` about the impulse point.
pub fn radial_momentum<const D: usize>(
    bx: &PeriodicBox<D>,
    centre: &Vector<D>,
    x: &[Vector<D>],
    v: &[Vector<D>],
    active: &[bool],
) -> f64 {
    let mut p = 0.0;
    for (i, d) in displacements(bx, centre, x, active) {
        let r = norm2(&d).sqrt();
        if r > 0.0 {
            p += dot(&v[i], &d) / r;
        }
    }
    p
}

/// All four observables at once.
pub fn observe<const D: usize>(
    bx: &PeriodicBox<D>,
    centre: &Vector<D>,
    x: &[Vector<D>],
    v: &[Vector<D>],
    active: &[bool],
) -> ExplosionObservables {
    assert_eq!(x.len(), v.len());
    assert_eq!(x.len(), active.len());
    ExplosionObservables {
        radius: radius_of_disturbance(bx, centre, x, active),
        n_active: active.iter().filter(|&&a| a).count(),
        kinetic_energy: kinetic_energy(v),
        radial_momentum: radial_momentum(bx, centre, x, v, active),
    }
}

/// Angle in `[0, pi]` between a particle's velocity before and after a
/// collision (its deflection), or None when either velocity is zero (a
/// particle at rest has no direction). `atan2(|a x b|, a . b)` rather than
/// `acos`, which loses precision near 0 and pi.
pub fn deflection<const D: usize>(before: &Vector<D>, after: &Vector<D>) -> Option<f64> {
    let (b2, a2) = (norm2(before), norm2(after));
    if b2 == 0.0 || a2 == 0.0 {
        return None;
    }
    let c = dot(before, after);
    Some((b2 * a2 - c * c).max(0.0).sqrt().atan2(c))
}

/// Running sum of the deflections of moving particles in collisions
/// (the explosion's mean scattering angle per sampling interval).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScatteringTally {
    /// Sum of the deflections recorded since the last [`Self::take_mean`].
    pub sum: f64,
    /// How many were recorded.
    pub count: u64,
}

impl ScatteringTally {
    /// Records the deflection of one particle; a particle at rest before
    /// (or after) the collision is skipped.
    #[inline]
    pub fn add<const D: usize>(&mut self, before: &Vector<D>, after: &Vector<D>) {
        if let Some(a) = deflection(before, after) {
            self.sum += a;
            self.count += 1;
        }
    }

    /// The mean deflection since the last call (None if nothing was
    /// recorded), and a reset.
    pub fn take_mean(&mut self) -> Option<f64> {
        let m = (self.count > 0).then(|| self.sum / self.count as f64);
        *self = Self::default();
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_across_the_boundary() {
        // Four particles on a ring of radius 2 around a centre near the box
        // corner: minimum images must put them back on the ring.
        let bx = PeriodicBox::<2>::new(10.0);
        let c = [0.5, 0.5];
        let x = [[2.5, 0.5], [8.5, 0.5], [0.5, 2.5], [0.5, 8.5], [5.0, 5.0]];
        let v = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [0.0, 0.0]];
        let active = [true, true, true, true, false];
        let o = observe(&bx, &c, &x, &v, &active);
        assert!((o.radius - 2.0).abs() < 1e-12, "{o:?}");
        assert_eq!(o.n_active, 4);
        assert_eq!(o.kinetic_energy, 2.0);
        assert!((o.radial_momentum - 4.0).abs() < 1e-12);
        // Inward motion counts negative.
        let vin: Vec<_> = v.iter().map(|w| [-w[0], -w[1]]).collect();
        assert!((radial_momentum(&bx, &c, &x, &vin, &active) + 4.0).abs() < 1e-12);
        assert_eq!(radius_of_disturbance(&bx, &c, &x, &[false; 5]), 0.0);
    }

    #[test]
    fn deflection_of_simple_pairs() {
        let pi = std::f64::consts::PI;
        assert_eq!(deflection(&[1.0, 0.0], &[0.0, 0.0]), None);
        assert_eq!(deflection(&[0.0, 0.0], &[1.0, 0.0]), None);
        assert!(deflection(&[2.0, 0.0], &[0.5, 0.0]).unwrap().abs() < 1e-15);
        assert!((deflection(&[1.0, 0.0], &[0.0, 3.0]).unwrap() - pi / 2.0).abs() < 1e-15);
        assert!((deflection(&[1.0, 0.0, 0.0], &[-1.0, 0.0, 0.0]).unwrap() - pi).abs() < 1e-15);
        let mut t = ScatteringTally::default();
        t.add(&[1.0, 0.0], &[0.0, 1.0]);
        t.add(&[0.0, 0.0], &[0.0, 1.0]);
        t.add(&[1.0, 0.0], &[1.0, 0.0]);
        assert_eq!(t.count, 2);
        assert!((t.take_mean().unwrap() - pi / 4.0).abs() < 1e-15);
        assert_eq!(t.take_mean(), None);
    }
}
