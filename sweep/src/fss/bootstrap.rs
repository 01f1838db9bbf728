//! The whole analysis of one group ([`analyse`]): the collapse, the direct
//! and late-time power laws, their uncertainties by bootstrap over
//! realizations, and the sensitivity of the result to the x window.
//!
//! Bootstrap: for each replicate and each L, draw n_seeds realizations with
//! replacement, recompute mean and standard error, and re-minimise S
//! (Nelder-Mead from the full-sample optimum); the quoted error is the
//! standard deviation of the replicate estimates. The power-law windows are
//! kept fixed across replicates. Replicate r uses a Xoshiro256++ generator
//! seeded with `seed + r` (SplitMix64-expanded), so the result does not
//! depend on the number of threads. When a size has fewer than three stored
//! realizations the bootstrap is parametric: each mean is redrawn as
//! mean + stderr * N(0, 1) independently at every time, which ignores the
//! correlation between times (errors then tend to be too small; the report
//! says which kind was used). With two realizations, drawing them with
//! replacement gives back the pair itself or one realization twice, whose
//! standard error is zero and whose collapse fails: the errors came only
//! from copies of the data and were zero (found with two seeds: "z = 1.1103
//! ± 0.0000000000", 148 of 200 replicates failed).

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::Serialize;

use super::data::SizeSeries;
use super::fit::{
    data_x_range, direct_power_law, late_power_law, log_curves, minimise, refine, CollapseOptions,
    Optimum, PowerFit,
};
use super::quality::{overlap_range, XWindow};
use super::FssError;

/// Everything [`analyse`] needs besides the data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalysisOptions {
    pub collapse: CollapseOptions,
    /// Upper end in x of the direct power-law fit (regime x << 1). Default:
    /// the lowest quarter (in ln x) of the x range covered by the data.
    pub pl_x_max: Option<f64>,
    /// Lower end in x of the late-time fit (x >> 1). Default: the highest
    /// quarter (in ln x) of the x range covered by the data.
    pub late_x_min: Option<f64>,
    /// Number of bootstrap replicates (0 switches the bootstrap off).
    pub n_bootstrap: usize,
    pub seed: u64,
    /// Also re-fit with shrunk/shifted windows and without the smallest L.
    pub window_variants: bool,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            collapse: CollapseOptions::default(),
            pl_x_max: None,
            late_x_min: None,
            n_bootstrap: 200,
            seed: 1,
            window_variants: true,
        }
    }
}

/// One re-fit with a modified window (or without the smallest size).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WindowVariant {
    pub name: String,
    pub x_min: f64,
    pub x_max: f64,
    pub theta: f64,
    pub z: f64,
    pub quality: f64,
}

/// The result of [`analyse`]. Errors (`*_err`) are bootstrap standard
/// deviations (0 for a fixed exponent, NaN when not available).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CollapseResult {
    pub theta: f64,
    pub theta_err: f64,
    pub z: f64,
    pub z_err: f64,
    /// S at the optimum (about 1: collapse within errors).
    pub quality: f64,
    /// Number of pairwise comparisons S averages over.
    pub n_pairs: usize,
    pub n_bootstrap: usize,
    /// Replicates whose minimisation failed (left out of the errors).
    pub n_bootstrap_failed: usize,
    /// "realizations", "parametric" or "none".
    pub bootstrap: String,
    /// 16th and 84th percentiles of the bootstrap distributions.
    pub theta_interval: Option<(f64, f64)>,
    pub z_interval: Option<(f64, f64)>,
    pub fixed_theta: bool,
    pub fixed_z: bool,
    /// The optimum lies at the edge of the search range (a warning says why
    /// that matters; the table marks the value itself).
    pub theta_at_edge: bool,
    pub z_at_edge: bool,
    /// The x window over which S was measured (where the curves overlap).
    pub x_window: (f64, f64),
    /// The z at which the x window selected the points (see
    /// [`crate::fss::fit::minimise`]); equals `z` once converged.
    pub window_z: f64,
    pub t_window: (Option<f64>, Option<f64>),
    /// Direct power-law fit T = A t^-theta_direct in the regime x << 1.
    pub theta_direct: f64,
    pub theta_direct_err: f64,
    /// Formal least-squares error (ignores correlations between times).
    pub theta_direct_fit_err: f64,
    pub direct_prefactor: f64,
    /// x range and t range of the points used by the direct fit.
    pub direct_x_range: (f64, f64),
    pub direct_t_range: (f64, f64),
    /// Late-time exponent of f(x) = B x^-eta, x >> 1.
    pub eta: f64,
    pub eta_err: f64,
    pub eta_fit_err: f64,
    pub late_prefactor: f64,
    pub late_x_range: (f64, f64),
    /// Re-fits with other windows, and the largest deviation from the main fit.
    pub window_variants: Vec<WindowVariant>,
    pub theta_window_spread: f64,
    pub z_window_spread: f64,
    pub sizes: Vec<f64>,
    pub n_seeds: Vec<usize>,
    /// Things to check before trusting the numbers.
    pub warnings: Vec<String>,
}

fn std_dev(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn interval(v: &[f64]) -> Option<(f64, f64)> {
    if v.len() < 5 {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let r = p * (s.len() - 1) as f64;
        let (i, f) = (r.floor() as usize, r - r.floor());
        s[i] + f * (s[(i + 1).min(s.len() - 1)] - s[i])
    };
    Some((q(0.16), q(0.84)))
}

/// A warning when a few bootstrap replicates far out (a minimisation that
/// found another valley) inflate the standard deviation, the error the
/// table shows: found with 8 seeds of fss_2d, theta's SD 0.143 against a
/// 68% interval of half-width 0.042 (what 16 seeds gave, times sqrt 2).
/// For a Gaussian the two agree.
fn outlier_warning(name: &str, v: &[f64]) -> Option<String> {
    let (lo, hi) = interval(v)?;
    let (sd, half) = (std_dev(v), 0.5 * (hi - lo));
    // A round-off width (every replicate at the edge of the search range)
    // is no interval: found "245.7 times the half-width of [0.100, 0.100]".
    let resolved = half > 1e-9 * lo.abs().max(hi.abs());
    (sd > 1.5 * half && resolved).then(|| {
        format!(
            "the bootstrap error of {name} ({sd:.3}, a standard deviation) is {:.1} times the half-width \
             of its 68% interval [{lo:.3}, {hi:.3}]: a few replicates lie far out; quote the interval \
             (`{name}_interval` in --json), or run more seeds",
            sd / half
        )
    })
}

/// Uniform index below n (Lemire's multiply-shift).
fn below(rng: &mut Xoshiro256PlusPlus, n: usize) -> usize {
    ((rng.next_u64() as u128 * n as u128) >> 64) as usize
}

fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    // Box-Muller; u1 in (0, 1].
    let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One bootstrap sample of the group.
fn resample(
    series: &[SizeSeries],
    rng: &mut Xoshiro256PlusPlus,
    parametric: bool,
) -> Vec<SizeSeries> {
    series
        .iter()
        .map(|s| {
            if parametric {
                let mut c = s.clone();
                for t in 0..c.mean.len() {
                    c.mean[t] += c.stderr[t] * gaussian(rng);
                }
                c
            } else {
                let n = s.realizations.len();
                let idx: Vec<usize> = (0..n).map(|_| below(rng, n)).collect();
                s.resampled(&idx)
            }
        })
        .collect()
}

/// What the ensembles themselves say about the errors (analysis audit,
/// session 14, synthetic data of known exponents, 1-sigma coverage of the
/// quoted errors against the 68% they should have):
/// * a parametric bootstrap (a size with fewer than 3 stored realizations)
///   redraws every time independently and ignores their correlation: with
///   2 seeds the errors were 13x (theta) and 41x (z) too small;
/// * with few realizations the bootstrap's spread is itself noisy: 8 seeds
///   covered 60%, 4 seeds z 52% (rms error/quoted 1.5), while 3 seeds
///   quoted errors about 3x too large;
/// * a realization that ended early (NaN) leaves the stored mean over the
///   survivors at the late times, while each replicate's recomputed mean
///   drops those times: the replicates then measure other data than the fit.
fn sample_warnings(series: &[SizeSeries], kind: &str, c: &CollapseOptions) -> Vec<String> {
    // Only the times the collapse keeps: the warning's own advice, --t-max,
    // must silence it.
    let kept = |t: f64| super::quality::in_time_window(t, c.t_min, c.t_max);
    let mut w = vec![];
    let size = |s: &SizeSeries| format!("{}", (s.l * 1e4).round() / 1e4);
    if kind == "parametric" {
        let few: Vec<String> = series
            .iter()
            .filter(|s| s.realizations.len() < 3)
            .map(|s| format!("L = {} ({})", size(s), s.realizations.len()))
            .collect();
        w.push(format!(
            "the errors are from a parametric bootstrap (sizes with fewer than 3 stored \
             realizations: {}): it ignores the correlation between times and gave errors 10-40x \
             too small on synthetic data; not to be published (run at least 8 seeds per size)",
            few.join(", ")
        ));
    } else if kind == "realizations" {
        let fewest = series
            .iter()
            .map(|s| s.realizations.len())
            .min()
            .unwrap_or(0);
        if fewest < 8 {
            w.push(format!(
                "only {fewest} realizations for some size: bootstrap errors from fewer than 8 \
                 seeds are unreliable (synthetic data: with 4 seeds z's error was about 1.5x too \
                 small, with 3 about 3x too large; with 8, 1.2x too small)"
            ));
        }
    }
    let ended: Vec<String> = series
        .iter()
        .filter_map(|s| {
            let k = s
                .realizations
                .iter()
                .filter(|r| {
                    r.iter()
                        .zip(&s.time)
                        .any(|(x, &t)| kept(t) && !x.is_finite())
                })
                .count();
            (k > 0).then(|| format!("L = {}: {k} of {}", size(s), s.realizations.len()))
        })
        .collect();
    if !ended.is_empty() {
        w.push(format!(
            "realizations with missing (NaN) samples ({}): the stored mean there is over the \
             others, while the bootstrap's recomputed means leave those times out; restrict the \
             times to where every realization has data (--t-max)",
            ended.join("; ")
        ));
    }
    w
}

/// Collapse optimum, direct fit and late-time fit of one sample.
type Estimates = (Optimum, Option<PowerFit>, Option<PowerFit>);

struct Windows {
    direct: (f64, f64),
    late: (f64, f64),
}

fn point_estimates(
    series: &[SizeSeries],
    opts: &AnalysisOptions,
    start: Option<&Optimum>,
    windows: &Windows,
) -> Result<Estimates, FssError> {
    let curves = log_curves(series, &opts.collapse);
    let opt = match start {
        Some(s) => refine(&curves, &opts.collapse, s)?,
        None => minimise(&curves, &opts.collapse)?,
    };
    let direct = direct_power_law(&curves, opt.z, windows.direct.0, windows.direct.1);
    let late = late_power_law(&curves, opt.theta, opt.z, windows.late.0, windows.late.1);
    Ok((opt, direct, late))
}

/// Analyse one series of sizes (at least two, sorted or not); see the
/// module documentation.
pub fn analyse(series: &[SizeSeries], opts: &AnalysisOptions) -> Result<CollapseResult, FssError> {
    if series.len() < 2 {
        return Err(FssError::TooFewSizes {
            n: series.len(),
            context: String::new(),
        });
    }
    for s in series {
        s.validate()?;
    }
    let c = &opts.collapse;
    let curves = log_curves(series, c);
    for (s, cv) in series.iter().zip(&curves) {
        let inside = s
            .time
            .iter()
            .filter(|&&t| super::quality::in_time_window(t, c.t_min, c.t_max))
            .count();
        let (first, last) = (s.time.first(), s.time.last());
        if cv.ln_t.len() < 3 && inside < 3 {
            // The window, not the data, is the problem (an audit's --t-min
            // 1e6 past t_max = 1e5 was told about realizations and errors).
            return Err(FssError::BadSeries {
                source_name: s.source.clone(),
                message: format!(
                    "L = {} has {inside} samples inside the t window ({}); its samples run from t = \
                     {} to {}: choose --t-min/--t-max inside that range",
                    s.l,
                    super::quality::time_window_text(c.t_min, c.t_max),
                    first.copied().unwrap_or(f64::NAN),
                    last.copied().unwrap_or(f64::NAN),
                ),
            });
        }
        if cv.ln_t.len() < 3 {
            return Err(FssError::BadSeries {
                source_name: s.source.clone(),
                message: format!(
                    "L = {} has {} usable samples (t > 0, mean > 0 and stderr > 0 inside the t window); a collapse weighs points by their standard errors, so it needs at least 2 realizations per size (or stored errors) and 3 samples",
                    s.l,
                    cv.ln_t.len()
                ),
            });
        }
    }
    let opt = minimise(&curves, c)?;

    // Power-law windows, fixed from here on.
    let (xa, xb) = data_x_range(&curves, opt.z, c.window)
        .ok_or_else(|| FssError::NoOverlap("the x window contains no data".into()))?;
    let span = (xb / xa).ln();
    let pl_hi = opts.pl_x_max.unwrap_or((xa.ln() + span / 4.0).exp());
    let late_lo = opts.late_x_min.unwrap_or((xb.ln() - span / 4.0).exp());
    let windows = Windows {
        direct: (xa, pl_hi),
        late: (late_lo, xb),
    };
    let direct = direct_power_law(&curves, opt.z, windows.direct.0, windows.direct.1);
    let late = late_power_law(&curves, opt.theta, opt.z, windows.late.0, windows.late.1);

    // Bootstrap.
    let parametric = series.iter().any(|s| s.realizations.len() < 3);
    let kind = if opts.n_bootstrap == 0 {
        "none"
    } else if parametric {
        "parametric"
    } else {
        "realizations"
    };
    // Replicates keep the point selection of the full-sample fit.
    let boot_opts = AnalysisOptions {
        collapse: CollapseOptions {
            window_z: Some(opt.window_z),
            ..*c
        },
        ..*opts
    };
    let reps: Vec<Option<Estimates>> = (0..opts.n_bootstrap)
        .into_par_iter()
        .map(|r| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed.wrapping_add(r as u64));
            let sample = resample(series, &mut rng, parametric);
            point_estimates(&sample, &boot_opts, Some(&opt), &windows).ok()
        })
        .collect();
    let ok: Vec<_> = reps.iter().flatten().collect();
    let thetas: Vec<f64> = ok.iter().map(|r| r.0.theta).collect();
    let zs: Vec<f64> = ok.iter().map(|r| r.0.z).collect();
    let directs: Vec<f64> = ok.iter().filter_map(|r| r.1.map(|p| p.exponent)).collect();
    let etas: Vec<f64> = ok.iter().filter_map(|r| r.2.map(|p| p.exponent)).collect();
    let err = |fixed: bool, v: &[f64]| if fixed { 0.0 } else { std_dev(v) };

    // Window sensitivity.
    let mut variants = Vec::new();
    let mut variant_failures = Vec::new();
    let (wa, wb) = overlap_range(&curves, opt.z, c.window).unwrap_or((xa, xb));
    if opts.window_variants {
        let d = (wb / wa).ln() / 10.0;
        let e = d.exp();
        let mut cases: Vec<(String, f64, f64, usize)> = vec![
            ("shrunk".into(), wa * e, wb / e, 0),
            ("shifted down".into(), wa / e, wb / e, 0),
            ("shifted up".into(), wa * e, wb * e, 0),
        ];
        if series.len() >= 3 {
            let lmin = series.iter().map(|s| s.l).fold(f64::INFINITY, f64::min);
            cases.push((
                format!("without the smallest size ({})", (lmin * 1e4).round() / 1e4),
                wa,
                wb,
                1,
            ));
        }
        for (name, lo, hi, drop) in cases {
            let mut o = *c;
            o.window = XWindow {
                x_min: Some(lo),
                x_max: Some(hi),
            };
            let subset: Vec<SizeSeries> = if drop == 1 {
                let lmin = series.iter().map(|s| s.l).fold(f64::INFINITY, f64::min);
                series.iter().filter(|s| s.l != lmin).cloned().collect()
            } else {
                series.to_vec()
            };
            let cv = log_curves(&subset, &o);
            match minimise(&cv, &o) {
                Ok(v) => variants.push(WindowVariant {
                    name,
                    x_min: lo,
                    x_max: hi,
                    theta: v.theta,
                    z: v.z,
                    quality: v.quality,
                }),
                // Left out of the spread, but said (it was left off the
                // list without a word): a variant that cannot collapse is
                // itself a sign of sensitivity.
                Err(e) => variant_failures.push(format!(
                    "the window variant \"{name}\" (x = {lo:.3e}..{hi:.3e}) did not collapse ({e}); \
                     the window spread leaves it out"
                )),
            }
        }
    }
    let spread = |f: &dyn Fn(&WindowVariant) -> f64, v0: f64| {
        variants
            .iter()
            .map(|v| (f(v) - v0).abs())
            .fold(0.0, f64::max)
    };
    let theta_window_spread = spread(&|v| v.theta, opt.theta);
    let z_window_spread = spread(&|v| v.z, opt.z);

    let mut warnings = Vec::new();
    let z_at_edge = c.fix_z.is_none() && (opt.z < c.z_range.0 * 1.02 || opt.z > c.z_range.1 / 1.02);
    let theta_at_edge = c.fix_theta.is_none()
        && (opt.theta < c.theta_range.0 + 0.02 || opt.theta > c.theta_range.1 - 0.02);
    if z_at_edge {
        warnings.push(format!(
            "z = {:.4} is at the edge of the search range [{}, {}]: the x window may not contain the crossover (where S depends on z), or the range is too narrow",
            opt.z, c.z_range.0, c.z_range.1
        ));
    }
    if theta_at_edge {
        warnings.push(format!(
            "theta = {:.4} is at the edge of the search range [{}, {}]",
            opt.theta, c.theta_range.0, c.theta_range.1
        ));
    }
    if opt.quality > 3.0 {
        warnings.push(format!(
            "quality S = {:.2} is well above 1: the curves do not collapse within their errors (corrections to scaling? try a narrower x window or drop the smallest L)",
            opt.quality
        ));
    }
    if ok.len() < opts.n_bootstrap {
        warnings.push(format!(
            "{} of {} bootstrap replicates failed to collapse",
            opts.n_bootstrap - ok.len(),
            opts.n_bootstrap
        ));
    }
    warnings.extend(variant_failures);
    warnings.extend(sample_warnings(series, kind, c));
    for (name, fixed, v) in [
        ("theta", c.fix_theta.is_some(), &thetas),
        ("z", c.fix_z.is_some(), &zs),
    ] {
        if !fixed {
            warnings.extend(outlier_warning(name, v));
        }
    }
    let nan = f64::NAN;
    Ok(CollapseResult {
        warnings,
        theta: opt.theta,
        theta_err: err(c.fix_theta.is_some(), &thetas),
        z: opt.z,
        z_err: err(c.fix_z.is_some(), &zs),
        quality: opt.quality,
        n_pairs: opt.n_pairs,
        n_bootstrap: opts.n_bootstrap,
        n_bootstrap_failed: opts.n_bootstrap - ok.len(),
        bootstrap: kind.into(),
        theta_interval: if c.fix_theta.is_some() {
            None
        } else {
            interval(&thetas)
        },
        z_interval: if c.fix_z.is_some() {
            None
        } else {
            interval(&zs)
        },
        fixed_theta: c.fix_theta.is_some(),
        fixed_z: c.fix_z.is_some(),
        theta_at_edge,
        z_at_edge,
        x_window: (wa, wb),
        window_z: opt.window_z,
        t_window: (c.t_min, c.t_max),
        theta_direct: direct.map_or(nan, |p| p.exponent),
        theta_direct_err: std_dev(&directs),
        theta_direct_fit_err: direct.map_or(nan, |p| p.exponent_fit_err),
        direct_prefactor: direct.map_or(nan, |p| p.prefactor),
        direct_x_range: windows.direct,
        direct_t_range: direct.map_or((nan, nan), |p| p.x_range),
        eta: late.map_or(nan, |p| p.exponent),
        eta_err: std_dev(&etas),
        eta_fit_err: late.map_or(nan, |p| p.exponent_fit_err),
        late_prefactor: late.map_or(nan, |p| p.prefactor),
        late_x_range: late.map_or(windows.late, |p| p.x_range),
        window_variants: variants,
        theta_window_spread,
        z_window_spread,
        sizes: series.iter().map(|s| s.l).collect(),
        n_seeds: series.iter().map(|s| s.n_seeds()).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Replicates far out are named; a Gaussian spread is not.
    #[test]
    fn outlying_replicates_are_warned_about() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut v: Vec<f64> = (0..200).map(|_| 1.2 + 0.04 * gaussian(&mut rng)).collect();
        assert_eq!(outlier_warning("theta", &v), None);
        // Eight of 200 in another valley.
        v[..8].iter_mut().for_each(|x| *x += 0.8);
        let w = outlier_warning("theta", &v).expect("a warning");
        assert!(
            w.contains("68% interval") && w.contains("theta_interval"),
            "{w}"
        );
    }
}
