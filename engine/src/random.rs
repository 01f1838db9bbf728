//! The random stream of a realization: Xoshiro256++ seeded from one u64
//! (through SplitMix64, `seed_from_u64`). Uniform and Gaussian variates are
//! derived here by fixed formulas so results do not depend on the version of
//! any distribution crate.

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

pub struct Stream {
    rng: Xoshiro256PlusPlus,
    spare: Option<f64>,
}

impl Stream {
    pub fn new(seed: u64) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            spare: None,
        }
    }

    /// Uniform on [0, 1) with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n - 1)
    }

    /// Standard normal variate (Box-Muller, both values used).
    pub fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        let rad = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(rad * s);
        rad * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_moments() {
        let mut s = Stream::new(7);
        let n = 200_000;
        let (mut m1, mut m2, mut m4) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = s.gaussian();
            m1 += z;
            m2 += z * z;
            m4 += z * z * z * z;
        }
        let (m1, m2, m4) = (m1 / n as f64, m2 / n as f64, m4 / n as f64);
        assert!(m1.abs() < 0.01);
        assert!((m2 - 1.0).abs() < 0.01);
        assert!((m4 - 3.0).abs() < 0.06);
    }

    #[test]
    fn reproducible() {
        let a: Vec<f64> = (0..5)
            .map({
                let mut s = Stream::new(1);
                move |_| s.uniform()
            })
            .collect();
        let mut s = Stream::new(1);
        assert!(a.iter().all(|&x| x == s.uniform()));
    }
}
