//! The periodic (toroidal) box of side `L` in every direction, origin at 0.

use super::vector::Vector;

/// A cubic periodic box `[0, L)^D`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicBox<const D: usize> {
    /// Side length L (particle diameters), > 0.
    pub side: f64,
}

impl<const D: usize> PeriodicBox<D> {
    pub fn new(side: f64) -> Self {
        Self { side }
    }

    /// Volume L^D.
    pub fn volume(&self) -> f64 {
        self.side.powi(D as i32)
    }

    /// The displacement `a - b` reduced to the nearest periodic image.
    #[inline(always)]
    pub fn min_image(&self, a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
        let mut d = [0.0; D];
        for k in 0..D {
            d[k] = self.min_image_1(a[k] - b[k]);
        }
        d
    }

    /// One component reduced to `[-L/2, L/2]`.
    #[inline(always)]
    pub fn min_image_1(&self, mut x: f64) -> f64 {
        let l = self.side;
        if x > 0.5 * l {
            x -= l;
            if x > 0.5 * l {
                x -= l * (x / l + 0.5).floor();
            }
        } else if x < -0.5 * l {
            x += l;
            if x < -0.5 * l {
                x -= l * (x / l + 0.5).floor();
            }
        }
        x
    }

    /// The point mapped into `[0, L)^D`.
    #[inline]
    pub fn wrap(&self, p: &Vector<D>) -> Vector<D> {
        let mut q = *p;
        for x in q.iter_mut() {
            *x -= self.side * (*x / self.side).floor();
            if *x >= self.side {
                *x -= self.side;
            }
            if *x < 0.0 {
                *x = 0.0;
            }
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_and_wrap() {
        let b = PeriodicBox::<2>::new(10.0);
        assert_eq!(b.min_image(&[9.5, 0.5], &[0.5, 9.5]), [-1.0, 1.0]);
        assert_eq!(b.min_image_1(26.0), -4.0);
        assert_eq!(b.min_image_1(-26.0), 4.0);
        assert_eq!(b.wrap(&[-0.5, 10.5]), [9.5, 0.5]);
        let w = b.wrap(&[-1e-18, 0.0]);
        assert!(w[0] >= 0.0 && w[0] < 10.0);
    }
}
