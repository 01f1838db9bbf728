//! Velocity distribution and its non-Gaussian measures (physics.md section 7).
//!
//! All quantities use the **peculiar velocities** c_i = v_i - u, relative to
//! the mean velocity u = (1/N) sum v_i (unit masses), so a drift of the whole
//! gas changes nothing.
//!
//! * Scale: the per-component root mean square
//!   `v_rms = sqrt(<|c|^2> / D)` (= sqrt(T) for unit mass). A scaled component
//!   `x = c_a / v_rms` has unit variance, so for a Maxwellian its density is the
//!   standard normal `exp(-x^2/2) / sqrt(2 pi)`.
//! * Histogram of **one component**: the D components of every particle are
//!   pooled (D N samples; isotropy makes them equivalent and pooling divides
//!   the noise by D), binned on caller-given edges that every realization
//!   shares (see [`component_edges`], default -6..6 in 120 bins), normalised
//!   to a probability density over *all* samples:
//!   `density_i = count_i / (D N width_i)`. Samples outside the edges are
//!   counted in `outside`, so the histogram integrates to `1 - outside`.
//! * High-velocity tail: [`abs_component_density`] bins |x| on log-spaced
//!   edges ([`log_edges`]); it is the folded density (integrates to 1 over
//!   [0, inf)), i.e. `P(x) + P(-x)`, i.e. twice the signed density for a
//!   symmetric distribution.
//! * Kurtosis of the speed: `<|c|^4> / <|c|^2>^2 - (D + 2)/D`, zero for a
//!   Maxwellian (for which `<c^4>/<c^2>^2 = (D+2)/D`).
//! * Sonine coefficient: `a2 = (D / (D + 2)) <|c|^4> / <|c|^2>^2 - 1`, the
//!   coefficient of the second Sonine polynomial in the expansion of the
//!   scaled distribution about the Maxwellian (van Noije & Ernst, Granular
//!   Matter 1, 57 (1998); Brilliantov & Poeschel, *Kinetic Theory of Granular
//!   Gases*, OUP 2004). It is `a2 = kurtosis * D / (D + 2)`. In the
//!   homogeneous cooling state of smooth particles it should approach
//!   [`crate::theory::sonine_a2`] (physics.md section 8).
//!
//! Moments are sample moments with divisor N (the mean subtraction biases
//! them by O(1/N), negligible next to the statistical error O(1/sqrt N)).
//!
//! ```
//! use engine::observe::velocity::{component_edges, velocity_stats};
//! // Four particles with equal speeds: <v^4>/<v^2>^2 = 1, kurtosis = 1 - 2 = -1 in 2D.
//! let v = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];
//! let s = velocity_stats(&v, &component_edges(6.0, 120));
//! assert!((s.kurtosis + 1.0).abs() < 1e-12);
//! assert!((s.a2 + 0.5).abs() < 1e-12);
//! assert!((s.v_rms - 0.5f64.sqrt()).abs() < 1e-12);
//! ```

use crate::error::ParamError;

/// Velocity statistics of one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityStats {
    /// Probability density of one scaled component c_a / v_rms on the given
    /// edges (`edges.len() - 1` values; all D components pooled).
    pub density: Vec<f64>,
    /// Fraction of the D N scaled components outside the edges.
    pub outside: f64,
    /// `<|c|^4> / <|c|^2>^2 - (D + 2)/D` (0 for a Maxwellian).
    pub kurtosis: f64,
    /// Sonine coefficient `a2 = (D/(D+2)) <|c|^4>/<|c|^2>^2 - 1`.
    pub a2: f64,
    /// Per-component rms peculiar velocity, `sqrt(<|c|^2> / D)`.
    pub v_rms: f64,
    /// Mean velocity u that was subtracted.
    pub mean_velocity: Vec<f64>,
}

/// Velocity statistics of `vel` (unit masses) with the scaled-component
/// histogram on `edges`. With fewer than one particle or all velocities equal
/// (`v_rms = 0`), `density` is all zero, `outside` is 0 and `kurtosis`, `a2`
/// are NaN.
///
/// # Panics
/// If `edges` fails [`validate_edges`].
pub fn velocity_stats<const D: usize>(vel: &[[f64; D]], edges: &[f64]) -> VelocityStats {
    if let Err(e) = validate_edges(edges) {
        panic!("velocity_stats: {e}");
    }
    let m = Moments::of(vel);
    let mut hist = Histogram::new(edges);
    if m.v_rms > 0.0 {
        for v in vel {
            for a in 0..D {
                hist.add((v[a] - m.mean[a]) / m.v_rms);
            }
        }
    }
    let (density, outside) = hist.density();
    VelocityStats {
        density,
        outside,
        kurtosis: m.ratio - (D as f64 + 2.0) / D as f64,
        a2: D as f64 / (D as f64 + 2.0) * m.ratio - 1.0,
        v_rms: m.v_rms,
        mean_velocity: m.mean.to_vec(),
    }
}

/// Folded density of |c_a| / v_rms (all components pooled) on `edges`, for
/// the high-velocity tail; pair with [`log_edges`]. Returns `(density,
/// outside)` normalised as in [`velocity_stats`] (integrates to 1 over
/// [0, inf)).
///
/// # Panics
/// If `edges` fails [`validate_edges`].
pub fn abs_component_density<const D: usize>(vel: &[[f64; D]], edges: &[f64]) -> (Vec<f64>, f64) {
    if let Err(e) = validate_edges(edges) {
        panic!("abs_component_density: {e}");
    }
    let m = Moments::of(vel);
    let mut hist = Histogram::new(edges);
    if m.v_rms > 0.0 {
        for v in vel {
            for a in 0..D {
                hist.add(((v[a] - m.mean[a]) / m.v_rms).abs());
            }
        }
    }
    hist.density()
}

/// `n_bins` equal bins on `[-max, max]` (e.g. `component_edges(6.0, 120)`).
pub fn component_edges(max: f64, n_bins: usize) -> Vec<f64> {
    (0..=n_bins)
        .map(|i| -max + 2.0 * max * i as f64 / n_bins as f64)
        .collect()
}

/// Log-spaced edges from `min` to `max` (both > 0) with `bins_per_decade`
/// bins per decade, the last edge at or just above `max`
/// (e.g. `log_edges(0.01, 30.0, 10)` for the tail of |c|/v_rms).
pub fn log_edges(min: f64, max: f64, bins_per_decade: usize) -> Vec<f64> {
    let n = ((max / min).log10() * bins_per_decade as f64 - 1e-9)
        .ceil()
        .max(1.0) as usize;
    (0..=n)
        .map(|i| min * 10f64.powf(i as f64 / bins_per_decade as f64))
        .collect()
}

/// Histogram edges must be finite, strictly increasing and at least two.
pub fn validate_edges(edges: &[f64]) -> Result<(), ParamError> {
    if edges.len() < 2 {
        return Err(ParamError::new(
            "edges",
            format!("{} values", edges.len()),
            "at least two edges (one bin)",
        ));
    }
    if let Some(w) = edges
        .windows(2)
        .find(|w| !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]))
    {
        return Err(ParamError::new(
            "edges",
            format!("[.., {}, {}, ..]", w[0], w[1]),
            "finite and strictly increasing",
        ));
    }
    Ok(())
}

struct Moments<const D: usize> {
    mean: [f64; D],
    v_rms: f64,
    /// <|c|^4> / <|c|^2>^2 (NaN if <|c|^2> = 0).
    ratio: f64,
}

impl<const D: usize> Moments<D> {
    fn of(vel: &[[f64; D]]) -> Self {
        let n = vel.len() as f64;
        let mut mean = [0.0; D];
        for v in vel {
            for a in 0..D {
                mean[a] += v[a];
            }
        }
        if !vel.is_empty() {
            mean = mean.map(|x| x / n);
        }
        let (mut m2, mut m4) = (0.0, 0.0);
        for v in vel {
            let c2: f64 = (0..D).map(|a| (v[a] - mean[a]).powi(2)).sum();
            m2 += c2;
            m4 += c2 * c2;
        }
        let (m2, m4) = if vel.is_empty() {
            (0.0, 0.0)
        } else {
            (m2 / n, m4 / n)
        };
        let ratio = if m2 > 0.0 { m4 / (m2 * m2) } else { f64::NAN };
        Self {
            mean,
            v_rms: (m2 / D as f64).sqrt(),
            ratio,
        }
    }
}

struct Histogram<'a> {
    edges: &'a [f64],
    counts: Vec<u64>,
    total: u64,
}

impl<'a> Histogram<'a> {
    fn new(edges: &'a [f64]) -> Self {
        Self {
            edges,
            counts: vec![0; edges.len() - 1],
            total: 0,
        }
    }

    /// Bins are `[e_i, e_{i+1})`, the last one closed on the right.
    #[inline]
    fn add(&mut self, x: f64) {
        self.total += 1;
        let e = self.edges;
        let last = e.len() - 1;
        if x >= e[0] && x < e[last] {
            let i = e.partition_point(|&b| b <= x) - 1;
            self.counts[i] += 1;
        } else if x == e[last] {
            self.counts[last - 1] += 1;
        }
    }

    fn density(&self) -> (Vec<f64>, f64) {
        if self.total == 0 {
            return (vec![0.0; self.counts.len()], 0.0);
        }
        let n = self.total as f64;
        let inside: u64 = self.counts.iter().sum();
        let d = self
            .counts
            .iter()
            .zip(self.edges.windows(2))
            .map(|(&c, w)| c as f64 / (n * (w[1] - w[0])))
            .collect();
        (d, (self.total - inside) as f64 / n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Stream;

    /// Standard error of R = <X^2>/<X>^2, X = |c|^2, for a Maxwellian in D
    /// dimensions (delta method; X/sigma^2 is chi-squared with D degrees of
    /// freedom, raw moments D, D(D+2), D(D+2)(D+4), D(D+2)(D+4)(D+6)).
    fn ratio_std_error(d: f64, n: usize) -> f64 {
        let m1 = d;
        let m2 = d * (d + 2.0);
        let m3 = m2 * (d + 4.0);
        let m4 = m3 * (d + 6.0);
        let var = (m4 - m2 * m2) / m1.powi(4) - 4.0 * m2 * (m3 - m1 * m2) / m1.powi(5)
            + 4.0 * m2 * m2 * (m2 - m1 * m1) / m1.powi(6);
        (var / n as f64).sqrt()
    }

    fn gaussian<const D: usize>(n: usize, seed: u64, drift: f64) -> Vec<[f64; D]> {
        let mut s = Stream::new(seed);
        (0..n)
            .map(|_| std::array::from_fn(|a| 0.7 * s.gaussian() + drift * (a + 1) as f64))
            .collect()
    }

    fn maxwellian_check<const D: usize>(seed: u64) {
        let n = 100_000;
        let v = gaussian::<D>(n, seed, 3.0);
        let edges = component_edges(6.0, 120);
        let s = velocity_stats(&v, &edges);
        let se = ratio_std_error(D as f64, n);
        assert!(
            s.kurtosis.abs() < 4.0 * se,
            "D={D}: kurtosis {} (se {se})",
            s.kurtosis
        );
        let se_a2 = se * D as f64 / (D as f64 + 2.0);
        assert!(s.a2.abs() < 4.0 * se_a2, "D={D}: a2 {} (se {se_a2})", s.a2);
        assert!((s.v_rms - 0.7).abs() < 0.01);
        for a in 0..D {
            assert!((s.mean_velocity[a] - 3.0 * (a + 1) as f64).abs() < 0.01);
        }
        // Histogram against the standard normal, bin by bin within 5 binomial sigma.
        let samples = (D * n) as f64;
        for (i, w) in edges.windows(2).enumerate() {
            let x = 0.5 * (w[0] + w[1]);
            let width = w[1] - w[0];
            let p = (-x * x / 2.0).exp() / (2.0 * std::f64::consts::PI).sqrt() * width;
            let sigma = (p * (1.0 - p) / samples).sqrt() / width;
            let want = p / width;
            let tol = 5.0 * sigma + 0.01 * want + 1e-6;
            assert!(
                (s.density[i] - want).abs() < tol,
                "D={D}: bin {x}: {} vs {want}",
                s.density[i]
            );
        }
        let integral: f64 = s.density.iter().sum::<f64>() * 0.1 + s.outside;
        assert!((integral - 1.0).abs() < 1e-12);
    }

    #[test]
    fn maxwellian_2d_and_3d() {
        maxwellian_check::<2>(11);
        maxwellian_check::<3>(12);
    }

    #[test]
    fn equal_speeds_have_analytic_kurtosis() {
        // |c| = const: <c^4>/<c^2>^2 = 1, kurtosis = -2/D, a2 = -2/(D+2).
        // Random directions with the mean removed exactly by symmetry (+c, -c pairs).
        let mut s = Stream::new(3);
        let mut v = Vec::new();
        for _ in 0..500 {
            let mut g: [f64; 3] = std::array::from_fn(|_| s.gaussian());
            let r = g.iter().map(|x| x * x).sum::<f64>().sqrt();
            g = g.map(|x| 2.5 * x / r + 1.0); // drift 1 along every axis
            v.push(g);
            v.push([2.0 - g[0], 2.0 - g[1], 2.0 - g[2]]);
        }
        let st = velocity_stats(&v, &component_edges(6.0, 120));
        assert!((st.kurtosis + 2.0 / 3.0).abs() < 1e-10, "{}", st.kurtosis);
        assert!((st.a2 + 2.0 / 5.0).abs() < 1e-10);
        assert!((st.v_rms - 2.5 / 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn uniform_cube_has_analytic_kurtosis() {
        // Components uniform on [-1, 1]: <c^2> = D/3, <c^4> = D/5 + D(D-1)/9, so
        // <c^4>/<c^2>^2 = (D + 4/5)/D; kurtosis = -0.6 in 2D, -0.4 in 3D.
        // Midpoint lattice of n^D points (error O(1/n^2)).
        let n = 200;
        let x = |i: usize| -1.0 + (2 * i + 1) as f64 / n as f64;
        let v2: Vec<[f64; 2]> = (0..n * n).map(|k| [x(k % n), x(k / n)]).collect();
        let s = velocity_stats(&v2, &component_edges(6.0, 120));
        assert!((s.kurtosis + 0.6).abs() < 1e-3, "{}", s.kurtosis);
        // Random uniform components: the scaled component is uniform on
        // [-sqrt 3, sqrt 3], density 1/(2 sqrt 3); 5 binomial sigma per bin
        // plus 1% for the sampled scale.
        let mut rng = Stream::new(21);
        let n_random = 100_000;
        let u: Vec<[f64; 2]> = (0..n_random)
            .map(|_| [2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0])
            .collect();
        let edges = component_edges(1.5, 30);
        let s = velocity_stats(&u, &edges);
        let want = 0.5 / 3f64.sqrt();
        let p = want * 0.1;
        let sigma = (p * (1.0 - p) / (2 * n_random) as f64).sqrt() / 0.1;
        for d in &s.density {
            assert!(
                (d - want).abs() < 5.0 * sigma + 0.01 * want,
                "{d} vs {want}"
            );
        }
        let m = 40;
        let x = |i: usize| -1.0 + (2 * i + 1) as f64 / m as f64;
        let v3: Vec<[f64; 3]> = (0..m * m * m)
            .map(|k| [x(k % m), x(k / m % m), x(k / (m * m))])
            .collect();
        let s = velocity_stats(&v3, &component_edges(6.0, 120));
        assert!((s.kurtosis + 0.4).abs() < 2e-3, "{}", s.kurtosis);
        assert!((s.a2 - (0.6 * (3.8 / 3.0) - 1.0)).abs() < 2e-3);
    }

    #[test]
    fn invariant_under_drift_and_scale() {
        let v = gaussian::<2>(1000, 5, 0.0);
        let w: Vec<[f64; 2]> = v
            .iter()
            .map(|p| [7.0 * p[0] - 4.0, 7.0 * p[1] + 9.0])
            .collect();
        let e = component_edges(6.0, 120);
        let (a, b) = (velocity_stats(&v, &e), velocity_stats(&w, &e));
        assert!((a.kurtosis - b.kurtosis).abs() < 1e-9);
        assert!((a.a2 - b.a2).abs() < 1e-9);
        assert!((7.0 * a.v_rms - b.v_rms).abs() < 1e-9);
        // Bins may differ by a sample landing on an edge after round-off.
        let diff: f64 = a
            .density
            .iter()
            .zip(&b.density)
            .map(|(x, y)| (x - y).abs())
            .sum();
        assert!(diff * 0.1 <= 2.0 / 2000.0 + 1e-12);
    }

    #[test]
    fn tail_histogram_is_folded_density() {
        let n = 50_000;
        let v = gaussian::<3>(n, 9, 0.0);
        let edges = log_edges(0.01, 10.0, 5);
        assert_eq!(edges.len(), 16);
        assert!((edges[15] - 10.0).abs() < 1e-9);
        let (dens, outside) = abs_component_density(&v, &edges);
        // Integral plus the part below 0.01 (about 0.008) and above 10 (none).
        let integral: f64 = dens
            .iter()
            .zip(edges.windows(2))
            .map(|(d, w)| d * (w[1] - w[0]))
            .sum();
        assert!((integral + outside - 1.0).abs() < 1e-12);
        assert!((outside - 0.008).abs() < 0.003, "{outside}");
        // Bin [1, 1.585): folded normal density ~ 2 phi(x) integrated.
        let i = edges.iter().position(|&e| (e - 1.0).abs() < 1e-9).unwrap();
        let erf_diff = 0.5 * (libm_erf(edges[i + 1] / 2f64.sqrt()) - libm_erf(1.0 / 2f64.sqrt()));
        let want = 2.0 * erf_diff / (edges[i + 1] - edges[i]);
        assert!(
            (dens[i] - want).abs() < 0.03 * want,
            "{} vs {want}",
            dens[i]
        );
    }

    /// erf by Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7), enough for tests.
    fn libm_erf(x: f64) -> f64 {
        let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
        let y = 1.0
            - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736)
                * t
                + 0.254_829_592)
                * t
                * (-x * x).exp();
        y.copysign(x)
    }

    #[test]
    fn degenerate_inputs() {
        let e = component_edges(6.0, 12);
        let s = velocity_stats::<2>(&[], &e);
        assert!(s.kurtosis.is_nan() && s.density.iter().all(|&d| d == 0.0));
        let s = velocity_stats(&[[1.0, 2.0], [1.0, 2.0]], &e);
        assert_eq!(s.v_rms, 0.0);
        assert!(s.a2.is_nan());
        assert!(validate_edges(&[0.0]).is_err());
        assert!(validate_edges(&[0.0, 1.0, 1.0]).is_err());
        assert!(validate_edges(&[0.0, f64::NAN]).is_err());
        assert!(validate_edges(&e).is_ok());
    }

    #[test]
    fn right_edge_is_included() {
        // Two particles +-1 in 1D-like 2D: components +-1 and 0; v_rms = sqrt(1/2),
        // scaled x-components +-sqrt 2.
        let v = [[1.0, 0.0], [-1.0, 0.0]];
        let r = 2f64.sqrt();
        let s = velocity_stats(&v, &[-r, 0.0, r]);
        assert_eq!(s.outside, 0.0);
        // Four samples: -r, +r (x) and 0, 0 (y): [-r, 0) holds 1, [0, r] holds 3.
        assert!((s.density[0] - 1.0 / (4.0 * r)).abs() < 1e-12);
        assert!((s.density[1] - 3.0 / (4.0 * r)).abs() < 1e-12);
    }
}
