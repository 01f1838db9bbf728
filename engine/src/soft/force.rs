//! The viscoelastic contact force of Brilliantov, Spahn, Hertzsch and
//! Poeschel (PRE 53, 5382, 1996), physics.md section 6.
//!
//! Two unit-radius spheres (disks) touch when their centres are 2 apart. With
//! overlap `xi = 2 - |r_ij| > 0` and overlap rate `dxi/dt = -(v_i - v_j) . e`
//! (`e = r_ij / |r_ij|`, `r_ij = r_i - r_j` by minimum image) the normal force
//! on `i` is `F e` with
//!
//! ```text
//! F = max(rho xi^{3/2} + (3/2) A rho sqrt(xi) dxi/dt, 0)
//! ```
//!
//! The clamp keeps the force from becoming attractive in the unloading phase,
//! when the damping term outweighs the elastic one. With the clamp the
//! mechanical energy `E = sum m v^2 / 2 + sum (2/5) rho xi^{5/2}` never grows:
//! `dE/dt = -(3/2) A rho sqrt(xi) (dxi/dt)^2` while unclamped and
//! `rho xi^{3/2} dxi/dt < 0` while clamped. The runtime blow-up check relies
//! on this.

use crate::geometry::vector::{dot, norm2, Vector};

/// Particle radius (unit radius: the viscoelastic scene's length unit).
pub const RADIUS: f64 = 1.0;
/// Centre distance at contact, `2 * RADIUS`.
pub const CONTACT: f64 = 2.0 * RADIUS;
/// Particle mass.
pub const MASS: f64 = 1.0;
/// Reduced mass of a pair of equal particles, `m / 2`.
pub const M_EFF: f64 = MASS / 2.0;

/// Parameters of the contact law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viscoelastic {
    /// Elastic stiffness rho > 0 (force per overlap^{3/2}).
    pub rho: f64,
    /// Dissipative constant A >= 0 (a time); A = 0 is the elastic Hertz law.
    pub a_visc: f64,
}

/// The force on one particle of a pair, and the pair's overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce<const D: usize> {
    /// Force on `i` (the pair's force on `j` is its exact negative).
    pub force: Vector<D>,
    /// Overlap `xi > 0`.
    pub overlap: f64,
}

impl Viscoelastic {
    /// Magnitude of the (repulsive) normal force for overlap `xi > 0` and
    /// overlap rate `xi_dot` (positive while approaching).
    #[inline(always)]
    pub fn magnitude(&self, xi: f64, xi_dot: f64) -> f64 {
        // rho xi^{3/2} + (3/2) A rho sqrt(xi) xi_dot, factored to one sqrt.
        let f = self.rho * xi.sqrt() * (xi + 1.5 * self.a_visc * xi_dot);
        if f > 0.0 {
            f
        } else {
            0.0
        }
    }

    /// Elastic energy stored in a contact of overlap `xi`: `(2/5) rho xi^{5/2}`.
    #[inline]
    pub fn potential(&self, xi: f64) -> f64 {
        0.4 * self.rho * xi * xi * xi.sqrt()
    }

    /// The force on `i` from `j`, given `d = r_i - r_j` (minimum image) and
    /// `w = v_i - v_j`; `None` when the particles do not overlap.
    ///
    /// The computation is antisymmetric to the last bit: swapping `i` and `j`
    /// negates `d` and `w` exactly, so the returned force is the exact
    /// negative, and each particle can sum its own forces independently
    /// (no shared accumulators, deterministic in parallel).
    #[inline(always)]
    pub fn pair<const D: usize>(&self, d: &Vector<D>, w: &Vector<D>) -> Option<PairForce<D>> {
        let r2 = norm2(d);
        if r2 >= CONTACT * CONTACT {
            return None;
        }
        let r = r2.sqrt();
        let xi = CONTACT - r;
        let inv = 1.0 / r;
        let mut e = [0.0; D];
        for k in 0..D {
            e[k] = d[k] * inv;
        }
        let xi_dot = -dot(w, &e);
        let f = self.magnitude(xi, xi_dot);
        let mut force = [0.0; D];
        for k in 0..D {
            force[k] = f * e[k];
        }
        Some(PairForce { force, overlap: xi })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repulsive_antisymmetric_and_clamped() {
        let law = Viscoelastic {
            rho: 1e4,
            a_visc: 0.028,
        };
        let d = [1.9, 0.3];
        let w = [-0.7, 0.2];
        let a = law.pair(&d, &w).unwrap();
        let b = law.pair(&[-d[0], -d[1]], &[-w[0], -w[1]]).unwrap();
        assert_eq!(a.force[0], -b.force[0]);
        assert_eq!(a.force[1], -b.force[1]);
        assert!(dot(&a.force, &d) > 0.0, "repulsive");
        // Fast separation: the damping term dominates, the force is clamped to 0.
        let c = law.pair(&[1.999, 0.0], &[100.0, 0.0]).unwrap();
        assert_eq!(c.force, [0.0, 0.0]);
        assert!(law.pair(&[2.0, 0.0], &[0.0, 0.0]).is_none());
        // Elastic value: rho xi^{3/2}.
        let e = Viscoelastic {
            rho: 1e4,
            a_visc: 0.0,
        }
        .pair(&[1.99], &[0.0])
        .unwrap();
        assert!((e.force[0] - 1e4 * 0.01f64.powf(1.5)).abs() < 1e-12);
    }
}
