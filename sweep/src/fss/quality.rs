//! The collapse-quality measure S(theta, z), in logarithmic variables.
//!
//! With the scaling form T(t, L) = L^{-z theta} f(t / L^z), every size L
//! gives points of the master curve at
//!
//!   u = ln x = ln t - z ln L,    v = ln y = ln T + z theta ln L,
//!
//! with error sigma_v = stderr / T (error propagation of the logarithm).
//! For every point i of curve p inside the x window and every other curve
//! q whose (collapsed) range covers u_i, curve q is interpolated linearly
//! in (u, v) at u_i, and the squared deviation is measured in units of the
//! combined error:
//!
//!   S = (1 / N_pairs) sum_{p, i, q != p} (v_{p,i} - v_q(u_i))^2 / (sigma_{p,i}^2 + sigma_q(u_i)^2)
//!
//! (Each term carries a weight that tapers linearly to zero across the
//! first and last sample interval of curve q and across one sample spacing
//! at the window edges, and S is the weighted mean: comparisons then enter
//! and leave continuously as z changes, so S has no jumps.)
//!
//! This is the pairwise variant of the Houdayer-Hartmann measure (and the
//! error-weighted form of Bhattacharjee and Seno's): S is about 1 when the
//! curves agree within their errors and grows quadratically with the
//! mismatch. sigma_q(u) is the error of the interpolated value: with
//! weight w between bracketing points a and b,
//! sigma^2 = (1-w)^2 sigma_a^2 + w^2 sigma_b^2 + 2 w (1-w) rho_ab sigma_a sigma_b,
//! rho_ab the correlation between the two times estimated from the
//! realizations (1, i.e. linear interpolation of sigma, with fewer than 8).
//! Assuming rho = 1 for weakly correlated neighbours overstated the error
//! between samples and biased z toward half-sample grid offsets.
//!
//! Points with T <= 0, non-finite values, t <= 0 or stderr <= 0 are left
//! out (a zero error would give an infinite weight). A point (theta, z)
//! where some curve has fewer than [`MIN_POINTS_PER_CURVE`] points
//! overlapping another curve in the window has S = infinity, so that the
//! minimiser cannot escape to exponents that merely pull the curves apart.

use super::data::SizeSeries;

/// Below this many overlapping points for any curve, S is infinite.
pub const MIN_POINTS_PER_CURVE: usize = 3;

/// One size in logarithmic variables, ready for repeated evaluation of S.
#[derive(Clone, Debug, PartialEq)]
pub struct LogCurve {
    pub l: f64,
    pub ln_l: f64,
    /// ln t, increasing.
    pub ln_t: Vec<f64>,
    /// ln T.
    pub ln_y: Vec<f64>,
    /// stderr / T.
    pub sigma: Vec<f64>,
    /// Correlation between the errors of neighbouring kept samples (k, k + 1),
    /// estimated from 8 or more realizations; empty otherwise (then 1 is
    /// assumed: fully correlated, the conservative choice).
    pub rho: Vec<f64>,
}

/// t_min <= t <= t_max, either bound optional: the times a collapse keeps.
pub fn in_time_window(t: f64, t_min: Option<f64>, t_max: Option<f64>) -> bool {
    t_min.is_none_or(|a| t >= a) && t_max.is_none_or(|b| t <= b)
}

/// The window of [`in_time_window`] as text: "all", "t >= a", "t <= b" or
/// "a <= t <= b".
pub fn time_window_text(t_min: Option<f64>, t_max: Option<f64>) -> String {
    match (t_min, t_max) {
        (None, None) => "all".to_string(),
        (Some(a), None) => format!("t >= {a}"),
        (None, Some(b)) => format!("t <= {b}"),
        (Some(a), Some(b)) => format!("{a} <= t <= {b}"),
    }
}

impl LogCurve {
    /// Keep the usable points of `s` with t_min <= t <= t_max.
    pub fn new(s: &SizeSeries, t_min: Option<f64>, t_max: Option<f64>) -> LogCurve {
        let mut c = LogCurve {
            l: s.l,
            ln_l: s.l.ln(),
            ln_t: Vec::new(),
            ln_y: Vec::new(),
            sigma: Vec::new(),
            rho: Vec::new(),
        };
        let mut kept = Vec::new();
        for i in 0..s.time.len() {
            let (t, y, e) = (s.time[i], s.mean[i], s.stderr[i]);
            let ok = t > 0.0
                && t.is_finite()
                && y > 0.0
                && y.is_finite()
                && e > 0.0
                && e.is_finite()
                && in_time_window(t, t_min, t_max);
            if ok {
                c.ln_t.push(t.ln());
                c.ln_y.push(y.ln());
                c.sigma.push(e / y);
                kept.push(i);
            }
        }
        // From fewer realizations a sample correlation is mostly noise
        // (from 3 it lies near +-1 as often as not, and -1 would shrink the
        // interpolated error to |sigma_a - sigma_b| / 2; session-14 review):
        // then the conservative 1. Clamping it at 0 instead biased z again
        // where the true correlation is 0.
        if s.realizations.len() >= MIN_REALIZATIONS_FOR_RHO {
            c.rho = kept
                .windows(2)
                .map(|k| correlation(&s.realizations, k[0], k[1]))
                .collect();
        }
        c
    }

    /// Error of the linear interpolation between kept samples k - 1 and k
    /// with weight w on k: the interpolated value is a weighted sum of two
    /// correlated means, so its variance is
    /// (1-w)^2 sa^2 + w^2 sb^2 + 2 w (1-w) rho sa sb. Interpolating the
    /// errors linearly (rho = 1) overstates it between samples, most for
    /// weakly correlated neighbours, and then S prefers z where the grids of
    /// two sizes are offset by half a sample: a bias of z.
    #[inline]
    fn sigma_between(&self, k: usize, w: f64) -> f64 {
        let (sa, sb) = (self.sigma[k - 1], self.sigma[k]);
        let rho = self.rho.get(k - 1).copied().unwrap_or(1.0);
        let var =
            (1.0 - w).powi(2) * sa * sa + w * w * sb * sb + 2.0 * w * (1.0 - w) * rho * sa * sb;
        var.max(0.0).sqrt()
    }

    /// Linear interpolation of (ln y, sigma) at ln t = `lt`, if inside the range.
    #[inline]
    pub fn interpolate(&self, lt: f64) -> Option<(f64, f64)> {
        let n = self.ln_t.len();
        if n < 2 || lt < self.ln_t[0] || lt > self.ln_t[n - 1] {
            return None;
        }
        // First index with ln_t > lt, clamped so that [k-1, k] brackets lt.
        let k = self.ln_t.partition_point(|&a| a <= lt).clamp(1, n - 1);
        let (a, b) = (self.ln_t[k - 1], self.ln_t[k]);
        let w = if b > a { (lt - a) / (b - a) } else { 0.0 };
        Some((
            self.ln_y[k - 1] + w * (self.ln_y[k] - self.ln_y[k - 1]),
            self.sigma_between(k, w),
        ))
    }

    /// Like [`LogCurve::interpolate`], with a weight that falls linearly to
    /// zero across the first and the last interval of the curve, so that
    /// comparisons enter and leave the measure continuously as the curves
    /// slide past each other (otherwise S jumps whenever a point crosses
    /// the end of another curve, which makes the minimum ragged).
    #[inline]
    pub fn interpolate_tapered(&self, lt: f64) -> Option<(f64, f64, f64)> {
        let n = self.ln_t.len();
        if n < 2 || lt < self.ln_t[0] || lt > self.ln_t[n - 1] {
            return None;
        }
        let k = self.ln_t.partition_point(|&a| a <= lt).clamp(1, n - 1);
        let (a, b) = (self.ln_t[k - 1], self.ln_t[k]);
        let w = if b > a { (lt - a) / (b - a) } else { 0.0 };
        let mut weight: f64 = 1.0;
        if k == 1 {
            weight = weight.min(w);
        }
        if k == n - 1 {
            weight = weight.min(1.0 - w);
        }
        Some((
            self.ln_y[k - 1] + w * (self.ln_y[k] - self.ln_y[k - 1]),
            self.sigma_between(k, w),
            weight,
        ))
    }

    /// Mean spacing of ln t.
    pub fn spacing(&self) -> f64 {
        let n = self.ln_t.len();
        if n < 2 {
            return 1.0;
        }
        (self.ln_t[n - 1] - self.ln_t[0]) / (n - 1) as f64
    }
}

/// Realizations needed to estimate the correlation of neighbouring samples.
const MIN_REALIZATIONS_FOR_RHO: usize = 8;

/// Pearson correlation across realizations of the values at times a and b
/// (1 when undefined: the old, conservative assumption).
fn correlation(rs: &[Vec<f64>], a: usize, b: usize) -> f64 {
    let n = rs.len() as f64;
    let (ma, mb) = (
        rs.iter().map(|r| r[a]).sum::<f64>() / n,
        rs.iter().map(|r| r[b]).sum::<f64>() / n,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for r in rs {
        let (da, db) = (r[a] - ma, r[b] - mb);
        sab += da * db;
        saa += da * da;
        sbb += db * db;
    }
    let c = sab / (saa * sbb).sqrt();
    if c.is_finite() {
        c.clamp(-1.0, 1.0)
    } else {
        1.0
    }
}

/// Window of the scaling variable x = t / L^z used by the measure.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct XWindow {
    pub x_min: Option<f64>,
    pub x_max: Option<f64>,
}

impl XWindow {
    /// True when at least one end is set.
    pub fn is_bounded(&self) -> bool {
        self.x_min.is_some() || self.x_max.is_some()
    }
    fn bounds(&self) -> (f64, f64) {
        (
            self.x_min
                .filter(|v| *v > 0.0)
                .map_or(f64::NEG_INFINITY, f64::ln),
            self.x_max
                .filter(|v| *v > 0.0)
                .map_or(f64::INFINITY, f64::ln),
        )
    }
}

/// Value of the measure and how many comparisons it rests on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// S; infinity when the curves do not overlap enough.
    pub s: f64,
    pub n_pairs: usize,
}

/// S(theta, z) for `curves` in the window `w`; see the module documentation.
pub fn quality(curves: &[LogCurve], theta: f64, z: f64, w: XWindow) -> Quality {
    quality_selected(curves, theta, z, w, z)
}

/// S(theta, z) where the points compared are those with t / L^{z_sel} in
/// the window `w` (anchored at `z_sel`, not at the z being tested). With a
/// window that moves with z, a small z maps any x window onto the early,
/// L-independent regime, where every z "collapses"; holding the selection
/// fixed (and choosing `z_sel` self-consistently, see
/// [`crate::fss::fit::minimise`]) avoids that degenerate minimum.
pub fn quality_selected(
    curves: &[LogCurve],
    theta: f64,
    z: f64,
    w: XWindow,
    z_sel: f64,
) -> Quality {
    let (u_lo, u_hi) = w.bounds();
    let mut sum = 0.0;
    let mut weights = 0.0;
    let mut n_pairs = 0usize;
    let mut starved = false;
    for (p, cp) in curves.iter().enumerate() {
        let shift_u = z * cp.ln_l;
        let shift_sel = z_sel * cp.ln_l;
        let shift_v = z * theta * cp.ln_l;
        // Window edges are tapered over one sample spacing, like the curve ends.
        let taper = cp.spacing();
        let mut used = 0usize;
        for i in 0..cp.ln_t.len() {
            let u = cp.ln_t[i] - shift_u;
            let us = cp.ln_t[i] - shift_sel;
            if us < u_lo || us > u_hi {
                continue;
            }
            let w_win = ((us - u_lo) / taper).min((u_hi - us) / taper).min(1.0);
            let v = cp.ln_y[i] + shift_v;
            let mut any = false;
            for (q, cq) in curves.iter().enumerate() {
                if q == p {
                    continue;
                }
                if let Some((lv, sq, wq)) = cq.interpolate_tapered(u + z * cq.ln_l) {
                    let wt = wq * w_win;
                    if wt <= 0.0 {
                        continue;
                    }
                    let vq = lv + z * theta * cq.ln_l;
                    let var = cp.sigma[i] * cp.sigma[i] + sq * sq;
                    sum += wt * (v - vq) * (v - vq) / var;
                    weights += wt;
                    n_pairs += 1;
                    any = true;
                }
            }
            if any {
                used += 1;
            }
        }
        if used < MIN_POINTS_PER_CURVE {
            starved = true;
        }
    }
    if starved || weights <= 0.0 {
        return Quality {
            s: f64::INFINITY,
            n_pairs,
        };
    }
    Quality {
        s: sum / weights,
        n_pairs,
    }
}

/// The range of x = t / L^z covered by at least two curves (the union of
/// pairwise overlaps), clipped to the window; None if there is none.
pub fn overlap_range(curves: &[LogCurve], z: f64, w: XWindow) -> Option<(f64, f64)> {
    let (u_lo, u_hi) = w.bounds();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let range = |c: &LogCurve| {
        let n = c.ln_t.len();
        (n >= 2).then(|| (c.ln_t[0] - z * c.ln_l, c.ln_t[n - 1] - z * c.ln_l))
    };
    for (p, a) in curves.iter().enumerate() {
        for b in curves.iter().skip(p + 1) {
            if let (Some(ra), Some(rb)) = (range(a), range(b)) {
                let (l, h) = (ra.0.max(rb.0).max(u_lo), ra.1.min(rb.1).min(u_hi));
                if h > l {
                    lo = lo.min(l);
                    hi = hi.max(h);
                }
            }
        }
    }
    (hi > lo).then(|| (lo.exp(), hi.exp()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn exact(l: f64, theta: f64, z: f64, rel_err: f64) -> SizeSeries {
        let time: Vec<f64> = (0..60).map(|k| 10f64.powf(-1.0 + k as f64 * 0.1)).collect();
        let mean: Vec<f64> = time
            .iter()
            .map(|t| {
                let x = t / l.powf(z);
                l.powf(-z * theta) * x.powf(-theta) * (1.0 + x * x).powf(-0.5)
            })
            .collect();
        let stderr = mean.iter().map(|m| m * rel_err).collect();
        SizeSeries {
            l,
            time,
            mean,
            stderr,
            realizations: vec![],
            params: BTreeMap::new(),
            source: String::new(),
        }
    }

    #[test]
    fn perfect_collapse_has_zero_quality_and_wrong_exponents_do_not() {
        let curves: Vec<LogCurve> = [4.0, 8.0, 16.0]
            .iter()
            .map(|&l| LogCurve::new(&exact(l, 1.0, 1.5, 0.01), None, None))
            .collect();
        let q = quality(&curves, 1.0, 1.5, XWindow::default());
        assert!(q.s < 1e-2, "{q:?}");
        assert!(q.n_pairs > 50);
        assert!(quality(&curves, 1.1, 1.5, XWindow::default()).s > 1.0);
        assert!(quality(&curves, 1.0, 1.7, XWindow::default()).s > 1.0);
    }

    #[test]
    fn interpolation_brackets() {
        let c = LogCurve {
            l: 1.0,
            ln_l: 0.0,
            ln_t: vec![0.0, 1.0, 2.0],
            ln_y: vec![0.0, 2.0, 4.0],
            sigma: vec![1.0, 1.0, 3.0],
            rho: vec![],
        };
        assert_eq!(c.interpolate(1.5), Some((3.0, 2.0)));
        assert_eq!(c.interpolate(2.0), Some((4.0, 3.0)));
        assert_eq!(c.interpolate(0.0), Some((0.0, 1.0)));
        assert_eq!(c.interpolate(2.1), None);
    }
}
