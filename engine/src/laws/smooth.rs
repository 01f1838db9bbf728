//! Smooth inelastic collisions (physics.md section 2) with the
//! velocity-dependent restitution r(u) = (1 - r0) exp(-(u/delta)^sigma) + r0.

use super::CollisionLaw;
use crate::geometry::vector::{dot, sub, Vector};
use crate::spec::Restitution;

#[derive(Clone, Copy, Debug)]
pub struct Smooth {
    pub restitution: Restitution,
}

impl Smooth {
    pub fn new(restitution: Restitution) -> Self {
        Self { restitution }
    }

    /// The normal velocity change of particle i, `-(1 + r)/2 v_n`, for a
    /// normal relative velocity `v_n < 0`.
    #[inline(always)]
    pub fn normal_impulse(&self, v_n: f64) -> f64 {
        let r = self.restitution.at(v_n.abs());
        -0.5 * (1.0 + r) * v_n
    }
}

impl<const D: usize> CollisionLaw<D> for Smooth {
    const NEEDS_SPIN: bool = false;

    #[inline(always)]
    fn collide(
        &self,
        vi: &mut Vector<D>,
        vj: &mut Vector<D>,
        _wi: &mut [f64],
        _wj: &mut [f64],
        e: &Vector<D>,
    ) {
        let v_n = dot(&sub(vi, vj), e);
        let dv = self.normal_impulse(v_n);
        for k in 0..D {
            vi[k] += dv * e[k];
            vj[k] -= dv * e[k];
        }
    }

    fn allows_collapse(&self) -> bool {
        self.restitution.allows_collapse()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_elastic_exchanges_velocities() {
        let law = Smooth::new(Restitution::constant(1.0));
        let (mut a, mut b) = ([-1.0, 0.0], [1.0, 0.0]);
        CollisionLaw::<2>::collide(&law, &mut a, &mut b, &mut [], &mut [], &[1.0, 0.0]);
        assert_eq!((a, b), ([1.0, 0.0], [-1.0, 0.0]));
    }

    #[test]
    fn perfectly_inelastic_stops_normal_motion() {
        let law = Smooth::new(Restitution::constant(0.0));
        let (mut a, mut b) = ([-1.0, 0.5, 0.0], [1.0, 0.0, 0.0]);
        CollisionLaw::<3>::collide(&law, &mut a, &mut b, &mut [], &mut [], &[1.0, 0.0, 0.0]);
        assert_eq!(a[0], b[0]);
        assert_eq!(a[1], 0.5);
    }
}
