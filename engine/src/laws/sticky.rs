//! Ballistic aggregation (physics.md section 4): colliding particles merge
//! into one sphere conserving mass, momentum, centre of mass, volume and,
//! with rotation, angular momentum including the orbital term of the pair.

use super::CollisionLaw;
use crate::geometry::vector::Vector;
use crate::laws::rough::cross_to_spin;

/// Marker law: the event loop merges instead of bouncing.
#[derive(Clone, Copy, Debug)]
pub struct Sticky {
    /// Track angular velocities (I = q m a^2).
    pub rotation: bool,
    /// Reduced moment of inertia q (1/2 disk, 2/5 sphere).
    pub q: f64,
}

impl<const D: usize> CollisionLaw<D> for Sticky {
    const NEEDS_SPIN: bool = true;
    const STICKY: bool = true;

    fn collide(
        &self,
        _: &mut Vector<D>,
        _: &mut Vector<D>,
        _: &mut [f64],
        _: &mut [f64],
        _: &Vector<D>,
    ) {
        unreachable!("sticky particles merge; the event loop never asks them to bounce")
    }

    fn allows_collapse(&self) -> bool {
        false
    }
}

/// One particle's mechanical state for a merge.
#[derive(Clone, Debug, PartialEq)]
pub struct Body<const D: usize> {
    pub pos: Vector<D>,
    pub vel: Vector<D>,
    pub mass: f64,
    pub radius: f64,
    /// Angular velocity (1 component in 2D, 3 in 3D), or empty.
    pub spin: Vec<f64>,
}

/// The aggregate of `a` and `b`, where `b.pos` is already the periodic image
/// nearest to `a.pos`.
pub fn merge<const D: usize>(a: &Body<D>, b: &Body<D>, q: f64) -> Body<D> {
    let m = a.mass + b.mass;
    let mut pos = [0.0; D];
    let mut vel = [0.0; D];
    for k in 0..D {
        pos[k] = (a.mass * a.pos[k] + b.mass * b.pos[k]) / m;
        vel[k] = (a.mass * a.vel[k] + b.mass * b.vel[k]) / m;
    }
    let radius = (a.radius.powi(D as i32) + b.radius.powi(D as i32)).powf(1.0 / D as f64);
    let mut spin = vec![];
    if !a.spin.is_empty() {
        let ia = q * a.mass * a.radius * a.radius;
        let ib = q * b.mass * b.radius * b.radius;
        let inew = q * m * radius * radius;
        let mu = a.mass * b.mass / m;
        let mut dr = [0.0; D];
        let mut dv = [0.0; D];
        for k in 0..D {
            dr[k] = a.pos[k] - b.pos[k];
            dv[k] = a.vel[k] - b.vel[k];
        }
        let mut orbital = [0.0; 3];
        cross_to_spin::<D>(&dr, &dv, &mut orbital);
        spin = (0..a.spin.len())
            .map(|k| (ia * a.spin[k] + ib * b.spin[k] + mu * orbital[k]) / inew)
            .collect();
    }
    Body {
        pos,
        vel,
        mass: m,
        radius,
        spin,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_merge_conserves_mass_momentum_volume() {
        let a = Body::<3> {
            pos: [0.0; 3],
            vel: [1.0, 0.0, 0.0],
            mass: 1.0,
            radius: 0.5,
            spin: vec![],
        };
        let b = Body::<3> {
            pos: [1.0, 0.0, 0.0],
            vel: [-3.0, 0.0, 0.0],
            mass: 3.0,
            radius: 0.5 * 3f64.cbrt(),
            spin: vec![],
        };
        let c = merge(&a, &b, 0.4);
        assert_eq!(c.mass, 4.0);
        assert_eq!(c.vel, [-2.0, 0.0, 0.0]);
        assert_eq!(c.pos, [0.75, 0.0, 0.0]);
        assert!((c.radius.powi(3) - 0.125 * 4.0).abs() < 1e-15);
    }
}
