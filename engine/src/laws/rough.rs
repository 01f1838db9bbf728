//! Rough inelastic collisions (physics.md section 3): normal restitution
//! r(u) as for smooth particles plus a tangential restitution beta that
//! couples translation and rotation. Unit mass and diameter, reduced moment
//! of inertia q = I / (m d^2 / 4).

use super::CollisionLaw;
use crate::geometry::vector::{dot, Vector};
use crate::spec::Restitution;

#[derive(Clone, Copy, Debug)]
pub struct Rough {
    pub restitution: Restitution,
    /// Tangential restitution, -1 (smooth) ..= 1 (perfectly rough).
    pub beta: f64,
    /// Reduced moment of inertia.
    pub q: f64,
}

impl Rough {
    pub fn new(restitution: Restitution, beta: f64, q: f64) -> Self {
        Self {
            restitution,
            beta,
            q,
        }
    }

    /// eta = q (1 + beta) / (2q + 2): the fraction of the tangential slip
    /// velocity removed from each particle.
    pub fn eta(&self) -> f64 {
        self.q * (1.0 + self.beta) / (2.0 * self.q + 2.0)
    }
}

/// `w x e` for a spin given as 1 (2D) or 3 (3D) components.
#[inline(always)]
pub fn spin_cross<const D: usize>(w: &[f64], e: &Vector<D>) -> Vector<D> {
    let mut c = [0.0; D];
    if D == 2 {
        c[0] = -w[0] * e[1];
        c[1] = w[0] * e[0];
    } else {
        c[0] = w[1] * e[2] - w[2] * e[1];
        c[1] = w[2] * e[0] - w[0] * e[2];
        c[2] = w[0] * e[1] - w[1] * e[0];
    }
    c
}

/// `e x g` as a spin: the scalar `e_x g_y - e_y g_x` in 2D, a vector in 3D.
#[inline(always)]
pub fn cross_to_spin<const D: usize>(e: &Vector<D>, g: &Vector<D>, out: &mut [f64; 3]) {
    if D == 2 {
        out[0] = e[0] * g[1] - e[1] * g[0];
    } else {
        out[0] = e[1] * g[2] - e[2] * g[1];
        out[1] = e[2] * g[0] - e[0] * g[2];
        out[2] = e[0] * g[1] - e[1] * g[0];
    }
}

impl<const D: usize> CollisionLaw<D> for Rough {
    const NEEDS_SPIN: bool = true;

    #[inline(always)]
    fn collide(
        &self,
        vi: &mut Vector<D>,
        vj: &mut Vector<D>,
        wi: &mut [f64],
        wj: &mut [f64],
        e: &Vector<D>,
    ) {
        let s = crate::particles::spin_components(D);
        let wi_x_e = spin_cross::<D>(wi, e);
        let wj_x_e = spin_cross::<D>(wj, e);
        // Contact-point relative velocity g (d/2 = 1/2).
        let mut g = [0.0; D];
        for k in 0..D {
            g[k] = (vi[k] - 0.5 * wi_x_e[k]) - (vj[k] + 0.5 * wj_x_e[k]);
        }
        let g_n_len = dot(&g, e);
        let mut g_t = [0.0; D];
        for k in 0..D {
            g_t[k] = g[k] - g_n_len * e[k];
        }
        // The cut-off applies to the normal relative speed of the centres.
        let v_n = dot(&crate::geometry::vector::sub(vi, vj), e);
        let r = self.restitution.at(v_n.abs());
        // g . e equals v_n exactly in exact arithmetic (w x e is normal to e);
        // using v_n makes beta = -1 reproduce the smooth law bit for bit.
        let a = 0.5 * (1.0 + r) * v_n;
        let eta = self.eta();
        for k in 0..D {
            let dv = a * e[k] + eta * g_t[k];
            vi[k] -= dv;
            vj[k] += dv;
        }
        let mut exg = [0.0; 3];
        cross_to_spin::<D>(e, &g_t, &mut exg);
        let c = (1.0 + self.beta) / (self.q + 1.0); // d = 1
        for k in 0..s {
            wi[k] += c * exg[k];
            wj[k] += c * exg[k];
        }
    }

    fn allows_collapse(&self) -> bool {
        self.restitution.allows_collapse()
    }
}
