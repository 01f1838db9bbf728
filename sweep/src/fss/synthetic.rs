//! Synthetic ensembles with known exponents, for tests, demonstrations and
//! for checking an analysis set-up before spending CPU time.
//!
//! Every realization of size L is
//!
//!   T_s(t) = A L^{-z theta} f(t / L^z) exp(sigma g_s(t) - sigma^2 / 2),
//!   f(x) = x^{-theta} (1 + x^a)^{-(eta - theta) / a},
//!
//! so f ~ x^-theta for x << 1 and x^-eta for x >> 1; g_s is a unit
//! Gaussian AR(1) process along the time grid (correlation `correlation`
//! between neighbouring samples, as in a real trajectory) and the
//! log-normal factor has mean 1, so the ensemble mean is unbiased. The
//! noise amplitude is sigma = noise (L_min / L)^{noise_l_exponent}.

use std::collections::BTreeMap;

use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::data::{normalise_value, SizeSeries};

/// Parameters of a synthetic ensemble.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntheticSpec {
    pub theta: f64,
    pub z: f64,
    /// Late-time exponent of f.
    pub eta: f64,
    /// Sharpness of the crossover (larger is sharper).
    pub a: f64,
    pub amplitude: f64,
    pub sizes: Vec<f64>,
    pub n_seeds: usize,
    pub n_times: usize,
    /// Relative noise of one realization at the smallest L.
    pub noise: f64,
    pub noise_l_exponent: f64,
    /// Correlation of the noise between neighbouring samples, in [0, 1).
    pub correlation: f64,
    /// Sample times; default from 0.03 L_min^z to 30 L_max^z (log-spaced).
    pub t_range: Option<(f64, f64)>,
    pub seed: u64,
    /// Extra parameters copied into every series.
    pub params: BTreeMap<String, String>,
}

impl SyntheticSpec {
    pub fn new(theta: f64, z: f64) -> Self {
        SyntheticSpec {
            theta,
            z,
            eta: theta + 1.0,
            a: 2.0,
            amplitude: 1.0,
            sizes: vec![8.0, 16.0, 32.0, 64.0],
            n_seeds: 32,
            n_times: 60,
            noise: 0.3,
            noise_l_exponent: 0.5,
            correlation: 0.8,
            t_range: None,
            seed: 7,
            params: BTreeMap::new(),
        }
    }
}

/// The scaling function f(x) = x^-theta (1 + x^a)^(-(eta - theta)/a).
pub fn scaling_function(x: f64, theta: f64, eta: f64, a: f64) -> f64 {
    x.powf(-theta) * (1.0 + x.powf(a)).powf(-(eta - theta) / a)
}

fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    use rand_core::RngCore;
    let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One series per size, sorted as given.
pub fn generate(spec: &SyntheticSpec) -> Vec<SizeSeries> {
    let lmin = spec.sizes.iter().cloned().fold(f64::INFINITY, f64::min);
    let lmax = spec.sizes.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (t0, t1) = spec
        .t_range
        .unwrap_or((0.03 * lmin.powf(spec.z), 30.0 * lmax.powf(spec.z)));
    let n = spec.n_times.max(2);
    let time: Vec<f64> = (0..n)
        .map(|k| t0 * (t1 / t0).powf(k as f64 / (n - 1) as f64))
        .collect();
    let rho = spec.correlation.clamp(0.0, 0.999);
    spec.sizes
        .iter()
        .enumerate()
        .map(|(i, &l)| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(
                spec.seed.wrapping_mul(1000).wrapping_add(i as u64),
            );
            let sigma = spec.noise * (lmin / l).powf(spec.noise_l_exponent);
            let exact: Vec<f64> = time
                .iter()
                .map(|t| {
                    spec.amplitude
                        * l.powf(-spec.z * spec.theta)
                        * scaling_function(t / l.powf(spec.z), spec.theta, spec.eta, spec.a)
                })
                .collect();
            let realizations: Vec<Vec<f64>> = (0..spec.n_seeds)
                .map(|_| {
                    let mut g = gaussian(&mut rng);
                    exact
                        .iter()
                        .map(|m| {
                            let v = m * (sigma * g - sigma * sigma / 2.0).exp();
                            g = rho * g + (1.0 - rho * rho).sqrt() * gaussian(&mut rng);
                            v
                        })
                        .collect()
                })
                .collect();
            let mut params = spec.params.clone();
            params.insert("L".into(), normalise_value(&l.to_string()));
            SizeSeries::from_realizations(
                l,
                time.clone(),
                realizations,
                params,
                format!("synthetic L = {l}"),
            )
            .expect("consistent lengths")
        })
        .collect()
}
