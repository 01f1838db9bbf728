//! Fits: the (theta, z) that minimise the collapse quality S (a grid over
//! the allowed range, then Nelder-Mead from the best grid point; fully
//! deterministic), the direct power-law fit of T(t) in the scaling regime
//! x << 1, and the late-time exponent eta of f(x) ~ x^-eta for x >> 1.
//! Both power laws are weighted least squares of straight lines in log-log.

use super::quality::{quality_selected, LogCurve, XWindow};
use super::FssError;

/// What to minimise over, and where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollapseOptions {
    /// Use only samples with t_min <= t <= t_max.
    pub t_min: Option<f64>,
    pub t_max: Option<f64>,
    /// Window of x = t / L^z in which S is measured.
    pub window: XWindow,
    /// Hold theta (or z) at this value and fit the other exponent only.
    pub fix_theta: Option<f64>,
    pub fix_z: Option<f64>,
    /// Search range of theta (default -3 to 5, so growing observables,
    /// theta < 0, work too). The minimiser stays inside.
    pub theta_range: (f64, f64),
    /// Search range of z (default 0.1 to 6). The minimiser stays inside;
    /// an optimum on the edge is reported as a warning.
    pub z_range: (f64, f64),
    /// The z at which the x window selects the points compared. None: find
    /// it self-consistently (the selection at the fitted z is the one the
    /// fit used); the bootstrap then holds it fixed.
    pub window_z: Option<f64>,
}

impl Default for CollapseOptions {
    fn default() -> Self {
        CollapseOptions {
            t_min: None,
            t_max: None,
            window: XWindow::default(),
            fix_theta: None,
            fix_z: None,
            theta_range: (-3.0, 5.0),
            z_range: (0.1, 6.0),
            window_z: None,
        }
    }
}

/// The minimum of S.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Optimum {
    pub theta: f64,
    pub z: f64,
    /// S at the optimum.
    pub quality: f64,
    pub n_pairs: usize,
    /// The z at which the x window selected the points (equal to `z` for a
    /// converged self-consistent window; irrelevant without a window).
    pub window_z: f64,
}

/// Curves in log variables restricted to the time window of `opts`.
pub fn log_curves(series: &[super::SizeSeries], opts: &CollapseOptions) -> Vec<LogCurve> {
    series
        .iter()
        .map(|s| LogCurve::new(s, opts.t_min, opts.t_max))
        .collect()
}

fn objective(curves: &[LogCurve], opts: &CollapseOptions, p: &[f64]) -> f64 {
    let (theta, z) = unpack(opts, p);
    if z.is_nan() || z <= 0.0 {
        return f64::INFINITY;
    }
    // The search is bounded by the ranges (a fixed exponent may lie outside).
    let out_z = opts.fix_z.is_none() && (z < opts.z_range.0 || z > opts.z_range.1);
    let out_t =
        opts.fix_theta.is_none() && (theta < opts.theta_range.0 || theta > opts.theta_range.1);
    if out_z || out_t {
        return f64::INFINITY;
    }
    quality_selected(curves, theta, z, opts.window, opts.window_z.unwrap_or(z)).s
}

fn unpack(opts: &CollapseOptions, p: &[f64]) -> (f64, f64) {
    match (opts.fix_theta, opts.fix_z) {
        (Some(t), Some(z)) => (t, z),
        (Some(t), None) => (t, p[0]),
        (None, Some(z)) => (p[0], z),
        (None, None) => (p[0], p[1]),
    }
}

fn finish(curves: &[LogCurve], opts: &CollapseOptions, p: &[f64]) -> Result<Optimum, FssError> {
    let (theta, z) = unpack(opts, p);
    let window_z = opts.window_z.unwrap_or(z);
    let q = quality_selected(curves, theta, z, opts.window, window_z);
    if !q.s.is_finite() {
        return Err(FssError::NoOverlap(format!(
            "at theta = {theta:.4}, z = {z:.4} the curves of different L do not overlap in the x window (need at least {} points per curve overlapping another curve); widen --x-min/--x-max or --t-min/--t-max",
            super::quality::MIN_POINTS_PER_CURVE
        )));
    }
    Ok(Optimum {
        theta,
        z,
        quality: q.s,
        n_pairs: q.n_pairs,
        window_z,
    })
}

/// Global minimisation of S: grid, then Nelder-Mead. With an x window and
/// no `window_z`, the window is made self-consistent: first a fit over all
/// the data gives z_0; the points with t / L^{z_k} in the window are
/// selected and S is minimised over them, giving z_{k+1}; repeat until z
/// stops changing (at most [`MAX_WINDOW_ITERATIONS`] times).
pub fn minimise(curves: &[LogCurve], opts: &CollapseOptions) -> Result<Optimum, FssError> {
    if !opts.window.is_bounded() || opts.window_z.is_some() {
        return minimise_at(curves, opts);
    }
    if let Some(z) = opts.fix_z {
        return iterate_window(curves, opts, z);
    }
    let all = CollapseOptions {
        window: XWindow::default(),
        ..*opts
    };
    let z0 = minimise_at(curves, &all)?.z;
    iterate_window(curves, opts, z0).or_else(|first| {
        if !matches!(first, FssError::NoOverlap(_)) {
            return Err(first);
        }
        // The window selects too few points at the z of all the data (found
        // by an audit: z at the edge of its range, 6, put the larger boxes'
        // samples outside the window, and the collapse was refused "for no
        // theta and z", while at a held z = 4 the curves overlapped). Start
        // again from the best z with the points selected at that z.
        let own = minimise_at(curves, opts).map(|o| o.z);
        let z1 = own.as_ref().ok().copied();
        own.and_then(|z1| iterate_window(curves, opts, z1))
            .map_err(|_| {
                FssError::NoOverlap(format!(
                    "with the x window, the points it selects at z = {z0:.4} (the best z over all \
                     the data) overlap for no theta and z, nor do those of a start from {}: S falls \
                     where the overlap shrinks and has no minimum inside; hold z with --fix-z Z (S \
                     is then measured where the curves overlap), or widen --x-min/--x-max or \
                     --t-min/--t-max",
                    match z1 {
                        Some(z) => format!("z = {z:.4} (the best z with the points selected at each z)"),
                        None => "the best z with the points selected at each z".to_string(),
                    }
                ))
            })
    })
}

/// The self-consistent window of [`minimise`] from a first selection at
/// `z_sel`.
fn iterate_window(
    curves: &[LogCurve],
    opts: &CollapseOptions,
    mut z_sel: f64,
) -> Result<Optimum, FssError> {
    let mut best: Option<Optimum> = None;
    for _ in 0..MAX_WINDOW_ITERATIONS {
        let o = CollapseOptions {
            window_z: Some(z_sel),
            ..*opts
        };
        // A global search for the first selection, local ones after.
        let opt = match &best {
            None => minimise_at(curves, &o)?,
            Some(prev) => refine(curves, &o, prev)?,
        };
        let done = (opt.z - z_sel).abs() <= 1e-6 * z_sel.abs().max(1.0);
        z_sel = opt.z;
        best = Some(opt);
        if done {
            break;
        }
    }
    best.ok_or_else(|| FssError::NoOverlap("window iteration did not run".into()))
}

/// Iterations of the self-consistent window (see [`minimise`]).
pub const MAX_WINDOW_ITERATIONS: usize = 12;

fn minimise_at(curves: &[LogCurve], opts: &CollapseOptions) -> Result<Optimum, FssError> {
    let (t0, t1) = opts.theta_range;
    let (z0, z1) = (
        opts.z_range.0.max(1e-3),
        opts.z_range.1.max(opts.z_range.0 * 1.01),
    );
    let theta_at = |i: usize, n: usize| t0 + (t1 - t0) * i as f64 / (n - 1) as f64;
    let z_at = |j: usize, n: usize| z0 * (z1 / z0).powf(j as f64 / (n - 1) as f64);
    let mut best: Option<(f64, Vec<f64>, Vec<f64>)> = None;
    let mut consider = |f: f64, p: Vec<f64>, step: Vec<f64>| {
        if f.is_finite() && best.as_ref().is_none_or(|b| f < b.0) {
            best = Some((f, p, step));
        }
    };
    match (opts.fix_theta, opts.fix_z) {
        (Some(_), Some(_)) => return finish(curves, opts, &[]),
        (None, None) => {
            let (nt, nz) = (81, 61);
            for i in 0..nt {
                for j in 0..nz {
                    let p = vec![theta_at(i, nt), z_at(j, nz)];
                    let f = objective(curves, opts, &p);
                    let step = vec![
                        (t1 - t0) / (nt - 1) as f64,
                        p[1] * ((z1 / z0).powf(1.0 / (nz - 1) as f64) - 1.0),
                    ];
                    consider(f, p, step);
                }
            }
        }
        (Some(_), None) => {
            let n = 401;
            for j in 0..n {
                let p = vec![z_at(j, n)];
                let f = objective(curves, opts, &p);
                let step = vec![p[0] * ((z1 / z0).powf(1.0 / (n - 1) as f64) - 1.0)];
                consider(f, p, step);
            }
        }
        (None, Some(_)) => {
            let n = 401;
            for i in 0..n {
                let p = vec![theta_at(i, n)];
                let f = objective(curves, opts, &p);
                consider(f, p, vec![(t1 - t0) / (n - 1) as f64]);
            }
        }
    }
    let (_, p, step) = best.ok_or_else(|| {
        let selected = match opts.window_z {
            Some(w) if opts.window.is_bounded() => format!(" (as selected at z = {w:.4})"),
            _ => String::new(),
        };
        FssError::NoOverlap(format!(
            "for no theta in [{t0}, {t1}] and z in [{z0}, {z1}] do the curves of different L overlap in the x window{selected}; widen --x-min/--x-max or --t-min/--t-max"
        ))
    })?;
    let p = nelder_mead(|q| objective(curves, opts, q), &p, &step, 1e-10, 2000);
    finish(curves, opts, &p)
}

/// Local minimisation of S from a known starting point (used for
/// bootstrap replicates and window variants, which are close to the
/// full-sample optimum).
pub fn refine(
    curves: &[LogCurve],
    opts: &CollapseOptions,
    start: &Optimum,
) -> Result<Optimum, FssError> {
    let (p, step) = match (opts.fix_theta, opts.fix_z) {
        (Some(_), Some(_)) => (vec![], vec![]),
        (Some(_), None) => (vec![start.z], vec![0.05 * start.z]),
        (None, Some(_)) => (vec![start.theta], vec![0.05]),
        (None, None) => (vec![start.theta, start.z], vec![0.05, 0.05 * start.z]),
    };
    if p.is_empty() {
        return finish(curves, opts, &p);
    }
    if !objective(curves, opts, &p).is_finite() {
        return minimise_at(curves, opts);
    }
    let p = nelder_mead(|q| objective(curves, opts, q), &p, &step, 1e-10, 2000);
    finish(curves, opts, &p)
}

/// Profile of the quality along z: for each z in `zs`, S minimised over
/// theta (theta held if `fix_theta`), with the point selection of `opt`.
/// Returns (z, theta, S) for the z where the curves overlap. Shows whether
/// the minimum is sharp and unique.
pub fn profile_z(
    curves: &[LogCurve],
    opts: &CollapseOptions,
    opt: &Optimum,
    zs: &[f64],
) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    let mut start = *opt;
    for &z in zs {
        let o = CollapseOptions {
            fix_z: Some(z),
            window_z: Some(opt.window_z),
            z_range: (z.min(opts.z_range.0), z.max(opts.z_range.1)),
            ..*opts
        };
        if let Ok(r) = refine(curves, &o, &start) {
            out.push((z, r.theta, r.quality));
            start = r;
        }
    }
    out
}

/// Nelder-Mead simplex minimisation (standard coefficients 1, 2, 1/2, 1/2)
/// from `x0` with initial simplex offsets `step`; stops when the spread of
/// function values and of vertices is below `tol` or after `max_iter`.
pub fn nelder_mead<F: Fn(&[f64]) -> f64>(
    f: F,
    x0: &[f64],
    step: &[f64],
    tol: f64,
    max_iter: usize,
) -> Vec<f64> {
    let n = x0.len();
    if n == 0 {
        return vec![];
    }
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    simplex.push((x0.to_vec(), f(x0)));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += if step[i] != 0.0 { step[i] } else { 1e-3 };
        let fx = f(&x);
        simplex.push((x, fx));
    }
    let cmp = |a: &(Vec<f64>, f64), b: &(Vec<f64>, f64)| a.1.total_cmp(&b.1);
    for _ in 0..max_iter {
        simplex.sort_by(cmp);
        let fbest = simplex[0].1;
        let fworst = simplex[n].1;
        let size = simplex[1..]
            .iter()
            .flat_map(|(x, _)| x.iter().zip(&simplex[0].0).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max);
        if fworst.is_finite() && (fworst - fbest).abs() <= tol * (1.0 + fbest.abs()) && size <= 1e-8
        {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|k| simplex[..n].iter().map(|(x, _)| x[k]).sum::<f64>() / n as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|k| centroid[k] + t * (simplex[n].0[k] - centroid[k]))
                .collect()
        };
        let xr = along(-1.0);
        let fr = f(&xr);
        if fr < simplex[0].1 {
            let xe = along(-2.0);
            let fe = f(&xe);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let (xc, fc) = if fr < simplex[n].1 {
                let x = along(-0.5);
                let fx = f(&x);
                (x, fx)
            } else {
                let x = along(0.5);
                let fx = f(&x);
                (x, fx)
            };
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for v in simplex.iter_mut().skip(1) {
                    for k in 0..n {
                        v.0[k] = best[k] + 0.5 * (v.0[k] - best[k]);
                    }
                    v.1 = f(&v.0);
                }
            }
        }
    }
    simplex.sort_by(cmp);
    simplex.swap_remove(0).0
}

/// A weighted least-squares straight line y = intercept + slope x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    pub intercept: f64,
    /// Formal error of the slope, scaled by sqrt(chi2/dof) when that exceeds 1.
    pub slope_err: f64,
    pub chi2_dof: f64,
    pub n: usize,
}

/// Fit a line to (x, y, sigma) points; None with fewer than 3 points or no
/// spread in x.
pub fn weighted_line(pts: &[(f64, f64, f64)]) -> Option<LineFit> {
    if pts.len() < 3 {
        return None;
    }
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, s) in pts {
        let w = 1.0 / (s * s);
        sw += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
    }
    let d = sw * sxx - sx * sx;
    if d.is_nan() || d <= 0.0 {
        return None;
    }
    let slope = (sw * sxy - sx * sy) / d;
    let intercept = (sxx * sy - sx * sxy) / d;
    let chi2: f64 = pts
        .iter()
        .map(|&(x, y, s)| ((y - intercept - slope * x) / s).powi(2))
        .sum();
    let chi2_dof = chi2 / (pts.len() - 2) as f64;
    let slope_err = (sw / d).sqrt() * chi2_dof.max(1.0).sqrt();
    Some(LineFit {
        slope,
        intercept,
        slope_err,
        chi2_dof,
        n: pts.len(),
    })
}

/// A fitted power law y = prefactor * x^(-exponent) and the x range it used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerFit {
    pub exponent: f64,
    /// Formal weighted-least-squares error (scaled by sqrt(chi2/dof) if > 1);
    /// it ignores correlations between times, so prefer the bootstrap error.
    pub exponent_fit_err: f64,
    pub prefactor: f64,
    /// The x range actually used (smallest and largest x of the points).
    pub x_range: (f64, f64),
    pub n_points: usize,
}

fn power_fit(pts: &[(f64, f64, f64)]) -> Option<PowerFit> {
    let f = weighted_line(pts)?;
    let lo = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let hi = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    Some(PowerFit {
        exponent: -f.slope,
        exponent_fit_err: f.slope_err,
        prefactor: f.intercept.exp(),
        x_range: (lo.exp(), hi.exp()),
        n_points: f.n,
    })
}

/// Direct fit T(t) = A t^-theta over the samples of every size with
/// x = t / L^z in [x_lo, x_hi] (the regime x << 1, where T does not depend
/// on L). The returned `x_range` is in t; the prefactor A is the same in
/// the collapsed variables (y = A x^-theta).
pub fn direct_power_law(curves: &[LogCurve], z: f64, x_lo: f64, x_hi: f64) -> Option<PowerFit> {
    let (a, b) = (x_lo.ln(), x_hi.ln());
    let mut pts = Vec::new();
    for c in curves {
        for i in 0..c.ln_t.len() {
            let u = c.ln_t[i] - z * c.ln_l;
            if u >= a && u <= b {
                pts.push((c.ln_t[i], c.ln_y[i], c.sigma[i]));
            }
        }
    }
    power_fit(&pts)
}

/// Late-time fit of the collapsed curves y = B x^-eta over x in [x_lo, x_hi].
pub fn late_power_law(
    curves: &[LogCurve],
    theta: f64,
    z: f64,
    x_lo: f64,
    x_hi: f64,
) -> Option<PowerFit> {
    let (a, b) = (x_lo.ln(), x_hi.ln());
    let mut pts = Vec::new();
    for c in curves {
        for i in 0..c.ln_t.len() {
            let u = c.ln_t[i] - z * c.ln_l;
            if u >= a && u <= b {
                pts.push((u, c.ln_y[i] + z * theta * c.ln_l, c.sigma[i]));
            }
        }
    }
    power_fit(&pts)
}

/// Range of x = t / L^z covered by the data of all sizes (union), clipped
/// to the window.
pub fn data_x_range(curves: &[LogCurve], z: f64, w: XWindow) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for c in curves {
        if let (Some(a), Some(b)) = (c.ln_t.first(), c.ln_t.last()) {
            lo = lo.min(a - z * c.ln_l);
            hi = hi.max(b - z * c.ln_l);
        }
    }
    if let Some(x) = w.x_min.filter(|v| *v > 0.0) {
        lo = lo.max(x.ln());
    }
    if let Some(x) = w.x_max.filter(|v| *v > 0.0) {
        hi = hi.min(x.ln());
    }
    (hi > lo).then(|| (lo.exp(), hi.exp()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_a_quadratic_minimum() {
        let f = |p: &[f64]| (p[0] - 1.5).powi(2) + 10.0 * (p[1] + 0.5).powi(2);
        let p = nelder_mead(f, &[0.0, 0.0], &[0.3, 0.3], 1e-14, 5000);
        assert!(
            (p[0] - 1.5).abs() < 1e-5 && (p[1] + 0.5).abs() < 1e-5,
            "{p:?}"
        );
        let p = nelder_mead(
            |p: &[f64]| (p[0] - 2.0).powi(2),
            &[0.0],
            &[0.1],
            1e-14,
            5000,
        );
        assert!((p[0] - 2.0).abs() < 1e-5);
    }

    #[test]
    fn weighted_line_exact() {
        let pts: Vec<_> = (0..10)
            .map(|i| (i as f64, 2.0 - 0.5 * i as f64, 0.1))
            .collect();
        let f = weighted_line(&pts).unwrap();
        assert!((f.slope + 0.5).abs() < 1e-12 && (f.intercept - 2.0).abs() < 1e-12);
    }
}
