//! `sweep fit`: power-law exponents y ~ t^a of one observable over a time
//! window, for every point of an ensemble file, with errors from the
//! scatter between realizations.
//!
//! Two exponents, both with errors from independent seeds, since the
//! samples of one realization are strongly correlated in time and the
//! formal error of a least-squares fit to one curve is far too small:
//!
//! * the slope of ln <y> (the ensemble mean) against ln t, the exponent of
//!   the law physics is about (Haff's law, finite-size scaling), with a
//!   jackknife error over realizations ([`jackknife`]);
//! * the mean of the per-seed slopes (each realization fitted on its own),
//!   with its standard error: the exponent of exp<ln y>. It differs from
//!   the first when realizations scatter strongly (clustered gases).
//!
//! A quadratic term in ln t ([`Curvature`]) tests whether the window holds
//! one power law at all, and a window under [`MIN_DECADES`] is warned about.

use crate::store::{read_ensemble, PointData};
use crate::{errln, outln};
use anyhow::{bail, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct FitArgs {
    /// Ensemble file written by `sweep run`.
    pub file: PathBuf,
    /// Observable to fit (a group under /points/<id>/, e.g. T, K, R, E).
    #[arg(long, default_value = "T")]
    pub observable: String,
    /// Time window `t_lo:t_hi` of the fit (inclusive, in the file's time unit).
    #[arg(long, value_parser = parse_window, allow_hyphen_values = true)]
    pub window: (f64, f64),
    /// Only this point (id or unique prefix), as for `plot` and `export`.
    #[arg(long)]
    pub point: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Below this many realizations an error bar from their scatter is itself
/// uncertain by more than a quarter (see [`few_seeds_note`]).
pub const FEW_SEEDS: usize = 8;

/// A note when some fit's error bar comes from 2 to [`FEW_SEEDS`] - 1
/// seeds: a standard error from n values is uncertain by about
/// 1/sqrt(2 (n - 1)) of itself (41 % at n = 4), and +- 2 errors cover less
/// than 95 % (Student's t with n - 1 degrees of freedom: 86 % at n = 4).
/// An audit measured the first: four blocks of four seeds of one 2D
/// explosion gave R exponents 0.3371 +- 0.0009 to 0.3407 +- 0.0030.
pub fn few_seeds_note(fits: &[&PointFit]) -> Option<String> {
    let few: Vec<usize> = fits
        .iter()
        .filter(|f| f.error_from_seeds && f.realizations < FEW_SEEDS)
        .map(|f| f.realizations)
        .collect();
    let n = *few.iter().min()?;
    Some(format!(
        "{} fitted on fewer than {FEW_SEEDS} realizations (the fewest: {n}): an error from n seeds \
         is itself uncertain by about 1/sqrt(2 (n - 1)) of it ({:.0} % at n = {n}), and +- 2 errors \
         cover less than 95 % of outcomes; run at least {FEW_SEEDS} seeds for error bars to quote",
        if few.len() == 1 {
            "1 point was".to_string()
        } else {
            format!("{} points were", few.len())
        },
        100.0 / (2.0 * (n as f64 - 1.0)).sqrt()
    ))
}

/// Parse `lo:hi` with 0 < lo < hi, both finite.
pub fn parse_window(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("window {s:?}: expected t_lo:t_hi with 0 < t_lo < t_hi, e.g. 100:2000");
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let lo: f64 = a.trim().parse().map_err(|_| bad())?;
    let hi: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
        return Err(bad());
    }
    Ok((lo, hi))
}

/// Fewest usable samples (positive, finite values in the window) a
/// realization, or the ensemble mean, is fitted on.
pub const MIN_SAMPLES: usize = 3;
/// A fit on fewer samples than this is warned about.
pub const FEW_SAMPLES: usize = 5;
/// A fit spanning less than this fraction of the decades of the window
/// asked is warned about.
pub const NARROW_SPAN: f64 = 0.5;

/// The fitted exponent of one point.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PointFit {
    pub point: String,
    /// Parameters that label the point (all effective parameters).
    pub params: serde_json::Value,
    /// Mean over realizations of the per-realization slope d ln y / d ln t.
    pub exponent: f64,
    /// Standard error of that mean (NaN-free: 0 is never claimed; with one
    /// realization this is the formal OLS error, which ignores correlations).
    pub exponent_err: f64,
    /// Whether `exponent_err` comes from the scatter of two or more seeds;
    /// false: the formal OLS error of one curve, far too small (see the
    /// module doc), shown so but not to be published.
    pub error_from_seeds: bool,
    /// Slope of ln(mean y) against ln t over the mean's usable samples: the
    /// exponent of the ensemble mean <y>, what Haff's law and finite-size
    /// scaling are about. `exponent` is that of exp<ln y> instead; the two
    /// differ when realizations scatter strongly.
    pub exponent_of_mean: f64,
    /// Jackknife error of `exponent_of_mean` over realizations (see
    /// [`jackknife`]); null with fewer than two.
    pub exponent_of_mean_err: Option<f64>,
    /// Realizations the jackknife left out in turn (0: no error bar).
    pub jackknife_realizations: usize,
    /// Decades of t the fits span: log10 of `t_range`'s ratio.
    pub decades: f64,
    /// Whether ln(mean y) is straight in ln t over the window; null with
    /// fewer than two realizations or four samples of the mean.
    pub curvature: Option<Curvature>,
    /// The same test of ln y in each realization, for `exponent`: b the
    /// mean of the per-seed quadratic terms, `b_err` its standard error;
    /// null with fewer than two realizations of four samples.
    pub curvature_per_seed: Option<Curvature>,
    /// Realizations fitted: those with at least [`MIN_SAMPLES`] usable
    /// samples in the window.
    pub realizations: usize,
    /// Samples of the time axis inside the window (usable or not; see
    /// `samples_used_min` for what the fits used).
    pub samples: usize,
    /// Prefactor A of y = A t^a fitted to the ensemble mean.
    pub prefactor_of_mean: f64,
    /// Times actually used: the first and last sample any fitted
    /// realization was fitted on.
    pub t_range: (f64, f64),
    /// Realizations stored for the point, fitted or not.
    pub realizations_total: usize,
    /// Fewest and most samples a fitted realization was fitted on (its
    /// positive, finite values in the window).
    pub samples_used_min: usize,
    pub samples_used_max: usize,
    /// Samples the slope of the mean was fitted on.
    pub samples_of_mean: usize,
    /// Values in the window the fits left out: <= 0 or not finite.
    pub unusable: Unusable,
    /// Seeds of the realizations left with fewer than [`MIN_SAMPLES`]
    /// usable samples, not fitted.
    pub skipped_seeds: Vec<u64>,
    /// Whether the fits cover the window asked: the point has samples at or
    /// beyond both of its ends and no value in it was left out. When false,
    /// `t_range` is the window actually used.
    pub covers_window: bool,
    /// What to know before using the exponent (also printed on stderr):
    /// values left out, few samples, a window much narrower than asked.
    pub warnings: Vec<String>,
}

/// The curvature test of a fit: ln(mean y) (or ln y of each realization)
/// = c + a u + b u^2 with u = ln t - (the centre of the mean's fitted range
/// in ln t). A power law has b = 0; a significant b means the local
/// exponent d ln<y>/d ln t = a + 2 b u drifts over the window, and the fitted exponent is then an
/// average that depends on the window chosen (a crossover, or corrections
/// to scaling), not the exponent of a law.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Curvature {
    pub b: f64,
    /// Error of b from the realizations: a jackknife for the mean curve,
    /// the standard error of the mean of the b_i per realization.
    pub b_err: f64,
    /// Realizations b_err comes from.
    pub realizations: usize,
    /// |b| / b_err beyond which b is significant: Student's t at 3 sigma
    /// for the realizations there are (see [`three_sigma_threshold`]).
    pub threshold: f64,
    /// The local exponent over the first and the last third (in ln t) of
    /// the mean's fitted range: the slope of the log-log samples there (of
    /// the mean curve; for the per-seed test the mean of the seeds').
    /// Measured, not the quadratic's a + 2 b u at the ends, which a law
    /// curved otherwise than a parabola misrepresents (found: Haff's law
    /// over t = 1..10, whose local slope runs from -0.05 to -0.37, gave
    /// +0.003 to -0.325).
    pub local_slope_start: f64,
    pub local_slope_end: f64,
    /// The times those slopes span: [t_a, t_b] of the first third and
    /// [t_c, t_d] of the last.
    pub local_slope_times: [f64; 4],
    /// b is significant: the exponent drifts over the window (warned about).
    pub drifts: bool,
}

/// A window spanning fewer decades of t than this is warned about: over a
/// factor of 3 or less in t a power law cannot be told from its neighbours
/// (any smooth curve is straight in log-log over a short enough interval).
pub const MIN_DECADES: f64 = 0.5;

/// In-window values of one point's realizations that a log-log fit cannot
/// use.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Unusable {
    pub negative: usize,
    pub zero: usize,
    /// NaN or infinite (never written by `sweep run`).
    pub non_finite: usize,
    /// Realizations with at least one of them.
    pub realizations: usize,
    /// All in-window values (realizations x samples) they are counted among.
    pub values: usize,
}

impl Unusable {
    pub fn total(&self) -> usize {
        self.negative + self.zero + self.non_finite
    }
    fn add(&mut self, s: &LogSamples) {
        self.negative += s.negative;
        self.zero += s.zero;
        self.non_finite += s.non_finite;
        if s.negative + s.zero + s.non_finite > 0 {
            self.realizations += 1;
        }
    }
    /// `12 negative, 3 zero, 1 NaN or infinite` (the kinds present).
    fn parts(&self) -> String {
        [
            (self.negative, "negative"),
            (self.zero, "zero"),
            (self.non_finite, "NaN or infinite"),
        ]
        .iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, what)| format!("{n} {what}"))
        .collect::<Vec<_>>()
        .join(", ")
    }
}

/// `-0.049 (over t = 1..2.154) to -0.370 (over t = 4.642..10)`: the
/// measured local slopes of `c` and the times they span, or, where the
/// window's thirds hold too few samples to measure them, the quadratic's at
/// the fitted range's ends `t0` and `t1`.
fn slopes_text(c: &Curvature, t0: f64, t1: f64) -> String {
    let [ta, tb, tc, td] = c.local_slope_times.map(four_digits);
    if c.local_slope_times[0].is_nan() {
        format!(
            "{:.3} at t = {} to {:.3} at t = {} (the quadratic's)",
            c.local_slope_start,
            four_digits(t0),
            c.local_slope_end,
            four_digits(t1)
        )
    } else {
        format!(
            "{:.3} (over t = {ta}..{tb}) to {:.3} (over t = {tc}..{td})",
            c.local_slope_start, c.local_slope_end
        )
    }
}

/// A point `fit_point` could not fit, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Skipped {
    pub point: String,
    /// The observable is not stored at this point (reported together for
    /// all such points by [`crate::store::missing_at_some`]).
    pub not_stored: bool,
    pub reason: String,
    /// As [`PointFit::warnings`]: the values left out that led here.
    pub warnings: Vec<String>,
}

/// Ordinary least squares of y on x: (slope, intercept, slope standard error).
fn ols(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    if x.len() < 3 {
        return None;
    }
    let nf = x.len() as f64;
    let (slope, intercept, sxx) = line(x, y)?;
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - intercept - slope * a).powi(2))
        .sum();
    Some((slope, intercept, (rss / (nf - 2.0) / sxx).sqrt()))
}

/// The least-squares line through (x, y), from at least two samples at
/// distinct x: (slope, intercept, sum of (x - mean x)^2). [`ols`] adds the
/// slope's error; [`end_slopes`] takes the slopes of the window's thirds.
fn line(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let n = x.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = x.iter().sum::<f64>() / nf;
    let my = y.iter().sum::<f64>() / nf;
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    Some((slope, my - slope * mx, sxx))
}

/// Least squares of y = c0 + a u + b u^2 with u = x - `centre`: (c0, a, b).
/// At least 4 samples (one degree of freedom left), else None.
fn quadratic(x: &[f64], y: &[f64], centre: f64) -> Option<(f64, f64, f64)> {
    if x.len() < 4 {
        return None;
    }
    // Normal equations M (c0, a, b) = v, M_jk = sum u^(j+k), v_j = sum u^j y.
    let mut s = [0.0; 5];
    let mut v = [0.0; 3];
    for (&xi, &yi) in x.iter().zip(y) {
        let u = xi - centre;
        let mut p = 1.0;
        for (k, sk) in s.iter_mut().enumerate() {
            *sk += p;
            if k < 3 {
                v[k] += p * yi;
            }
            p *= u;
        }
    }
    let m = [[s[0], s[1], s[2]], [s[1], s[2], s[3]], [s[2], s[3], s[4]]];
    let det3 = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det3(m);
    // Singular (samples at fewer than 3 distinct times) or not finite.
    if d.is_nan() || d.abs() <= 1e-12 * s[0] * s[2] * s[4] {
        return None;
    }
    // Cramer's rule: column k replaced by v.
    let solve = |k: usize| {
        let mut mk = m;
        for (row, vj) in mk.iter_mut().zip(v) {
            row[k] = vj;
        }
        det3(mk) / d
    };
    Some((solve(0), solve(1), solve(2)))
}

/// Jackknife standard error, over realizations, of a statistic of the
/// ensemble-mean curve: each realization is left out in turn, the mean of
/// the others recomputed at the window's samples and `stat` evaluated on
/// its log-log samples; the error is sqrt((n-1)/n sum (s_i - s_bar)^2).
/// Why a jackknife: the slope of a mean curve is a nonlinear function of
/// the realizations, and its formal least-squares error ignores that the
/// samples of one curve are correlated in time; leaving out whole
/// realizations keeps those correlations (Efron & Tibshirani, *An
/// Introduction to the Bootstrap*, ch. 11). None with fewer than two rows
/// or when a replicate cannot be evaluated.
fn jackknife(
    time: &[f64],
    rows: &[&[f64]],
    idx: &[usize],
    stat: impl Fn(&LogSamples) -> Option<f64>,
) -> Option<f64> {
    let n = rows.len();
    if n < 2 {
        return None;
    }
    let mut reps = Vec::with_capacity(n);
    let mut m = vec![f64::NAN; time.len()];
    for i in 0..n {
        for &k in idx {
            let (sum, count) = rows
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .filter_map(|(_, r)| r.get(k).copied().filter(|v| v.is_finite()))
                .fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
            m[k] = if count == 0 {
                f64::NAN
            } else {
                sum / count as f64
            };
        }
        reps.push(stat(&log_samples(time, &m, idx))?);
    }
    let nf = n as f64;
    let bar = reps.iter().sum::<f64>() / nf;
    let ss: f64 = reps.iter().map(|s| (s - bar).powi(2)).sum();
    Some(((nf - 1.0) / nf * ss).sqrt())
}

/// |b| / (its error) above which a curvature estimated from `n`
/// realizations is significant: the two-sided 99.73 % quantile ("3 sigma")
/// of Student's t with n - 1 degrees of freedom, since an error from few
/// seeds is itself uncertain (with 3 seeds, |t| > 3 happens by chance 10 %
/// of the time). The tabulated entry at the largest dof not above ours
/// (conservative; 3.06, the entry at 120, beyond it: the limit is 3.00).
fn three_sigma_threshold(n: usize) -> f64 {
    const T: [(usize, f64); 17] = [
        (1, 235.8),
        (2, 19.21),
        (3, 9.22),
        (4, 6.62),
        (5, 5.51),
        (6, 4.91),
        (7, 4.53),
        (8, 4.28),
        (9, 4.09),
        (10, 3.96),
        (11, 3.85),
        (12, 3.76),
        (15, 3.59),
        (20, 3.42),
        (30, 3.27),
        (60, 3.13),
        (120, 3.06),
    ];
    let dof = n.saturating_sub(1).max(1);
    T.iter()
        .rev()
        .find(|(d, _)| *d <= dof)
        .map_or(T[0].1, |&(_, t)| t)
}

/// Log-log samples of one series at the window's sample indices: its
/// positive, finite values, and a count of those left out.
#[derive(Clone, Debug, Default)]
struct LogSamples {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Indices (into the time axis) of the samples used.
    used: Vec<usize>,
    negative: usize,
    zero: usize,
    /// NaN, infinite, or missing (a row shorter than the time axis).
    non_finite: usize,
}

fn log_samples(time: &[f64], values: &[f64], idx: &[usize]) -> LogSamples {
    let mut s = LogSamples::default();
    for &k in idx {
        match values.get(k) {
            Some(&v) if v.is_finite() && v > 0.0 => {
                s.x.push(time[k].ln());
                s.y.push(v.ln());
                s.used.push(k);
            }
            Some(&v) if v < 0.0 && v.is_finite() => s.negative += 1,
            // 0 or -0.
            Some(&v) if v.is_finite() => s.zero += 1,
            _ => s.non_finite += 1,
        }
    }
    s
}

/// Indices of the sample times t > 0 inside the window `lo..=hi`.
pub fn window_indices(time: &[f64], window: (f64, f64)) -> Vec<usize> {
    (0..time.len())
        .filter(|&k| time[k] >= window.0 && time[k] <= window.1 && time[k] > 0.0)
        .collect()
}

/// Why no point of `points` could be fitted: the observable is missing
/// everywhere (and which ones there are), or the window misses the times
/// it was sampled at, or its samples there are not positive.
pub fn no_fit_reason(points: &[&PointData], observable: &str, window: (f64, f64)) -> String {
    let (lo, hi) = window;
    if points.is_empty() {
        return "it holds no points".into();
    }
    let with: Vec<&PointData> = points
        .iter()
        .copied()
        .filter(|p| p.observable(observable).is_some())
        .collect();
    if with.is_empty() {
        if points
            .iter()
            .any(|p| p.histograms.iter().any(|h| h.name == observable))
        {
            return format!(
                "{observable} {}",
                crate::store::histogram_is_not_a_series_in(
                    "fit",
                    observable,
                    crate::store::observable_names(points.iter().copied())
                )
            );
        }
        let available: Vec<&str> = crate::store::observable_names(points.iter().copied())
            .into_iter()
            .collect();
        let mut notes: Vec<&str> = points
            .iter()
            .map(|p| p.notes.as_str())
            .filter(|n| !n.is_empty())
            .collect();
        notes.sort_unstable();
        notes.dedup();
        let why = if notes.is_empty() {
            String::new()
        } else {
            format!(" (their notes: {})", notes.join("; "))
        };
        return format!(
            "no point has observable {observable}; they have: {}{why}",
            available.join(", ")
        );
    }
    let sampled = with
        .iter()
        .flat_map(|p| p.time.iter().copied().filter(|&t| t > 0.0))
        .fold(None, |r: Option<(f64, f64)>, t| {
            Some(r.map_or((t, t), |(a, b)| (a.min(t), b.max(t))))
        });
    let Some((first, last)) = sampled else {
        return format!("{observable} has no sample at t > 0");
    };
    let most_in_window = with
        .iter()
        .map(|p| window_indices(&p.time, window).len())
        .max()
        .unwrap_or(0);
    if most_in_window < 3 {
        format!(
            "{observable} is sampled at t = {}..{}; no point has 3 sample times in t = {lo}..{hi} \
             (at most {most_in_window})",
            four_digits(first),
            four_digits(last)
        )
    } else {
        format!("no point has 3 positive, finite values of {observable} in t = {lo}..{hi}")
    }
}

/// An error bar beside a value printed with 4 decimals: the same, unless
/// that would round a real error to "0.0000" (two seeds with nearly equal
/// slopes gave 4.4e-5): then two significant digits.
fn error_text(e: f64) -> String {
    if e > 0.0 && e < 5e-5 {
        format!("{e:.1e}")
    } else {
        format!("{e:.4}")
    }
}

/// A sample time (> 0) to four significant digits: fixed-point without
/// trailing zeros from 1e-4 to 1e6, else in exponent form.
fn four_digits(x: f64) -> String {
    if !(1e-4..1e6).contains(&x) {
        return format!("{x:.3e}");
    }
    let decimals = (3 - x.log10().floor() as i64).clamp(0, 7) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Mean of per-realization estimates and the standard error of that mean
/// (sample variance with n - 1); at least two values.
pub fn seed_mean_stderr(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    let m = values.iter().sum::<f64>() / n as f64;
    let var = values.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
    (m, (var / n as f64).sqrt())
}

/// `x` rounded down (`up` false) or up to the four significant digits
/// [`four_digits`] prints: a window bound that keeps the sample at `x`.
fn four_digits_toward(x: f64, up: bool) -> String {
    if !(1e-4..1e6).contains(&x) {
        // Shortest text that reads back as exactly x.
        return format!("{x}");
    }
    let scale = 10f64.powi(3 - x.log10().floor() as i32);
    let r = if up {
        (x * scale).ceil()
    } else {
        (x * scale).floor()
    } / scale;
    four_digits(r)
}

/// Where `p` is sampled (`it is sampled at t = 0.2..800`), and why its
/// samples end early when some realization did.
fn sampled_at(p: &PointData) -> String {
    let mut positive = p.time.iter().copied().filter(|&t| t > 0.0);
    let Some(first) = positive.next() else {
        return "it has no sample at t > 0".into();
    };
    let last = positive.next_back().unwrap_or(first);
    let mut s = format!(
        "it is sampled at t = {}..{}",
        four_digits(first),
        four_digits(last)
    );
    let mut early: Vec<&str> = p
        .stops
        .iter()
        .map(String::as_str)
        .filter(|s| !s.is_empty() && *s != "Completed")
        .collect();
    early.sort_unstable();
    early.dedup();
    if !early.is_empty() {
        s += &format!(
            " (realizations ended early: {}; see `sweep status`)",
            early.join(", ")
        );
    }
    s
}

/// `seed 3` or `seeds 1, 4, 7` (the first eight, then how many more).
fn seed_list(seeds: &[u64]) -> String {
    let shown: Vec<String> = seeds.iter().take(8).map(|s| s.to_string()).collect();
    let more = if seeds.len() > 8 {
        format!(" and {} more", seeds.len() - 8)
    } else {
        String::new()
    };
    format!(
        "seed{} {}{more}",
        if seeds.len() == 1 { "" } else { "s" },
        shown.join(", ")
    )
}

/// The longest run of successive in-window samples (positions in `idx`)
/// at which every realization is positive and finite, if it has at least
/// [`MIN_SAMPLES`] samples: the window a fit could use instead.
fn longest_clean_run(p: &PointData, realizations: &[&[f64]], idx: &[usize]) -> Option<(f64, f64)> {
    let clean = |k: usize| {
        realizations
            .iter()
            .all(|r| r.get(k).is_some_and(|v| v.is_finite() && *v > 0.0))
    };
    let (mut best, mut start) = ((0, 0), None);
    for (j, &k) in idx.iter().enumerate() {
        match (clean(k), start) {
            (true, None) => start = Some(j),
            (false, Some(s)) => {
                if j - s > best.1 - best.0 {
                    best = (s, j);
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        if idx.len() - s > best.1 - best.0 {
            best = (s, idx.len());
        }
    }
    (best.1 - best.0 >= MIN_SAMPLES).then(|| (p.time[idx[best.0]], p.time[idx[best.1 - 1]]))
}

/// The warning about in-window values a log-log fit cannot use: how many,
/// of which kind, in how many realizations, which realizations that left
/// unfitted, and what to do instead.
fn unusable_warning(
    p: &PointData,
    observable: &str,
    window: (f64, f64),
    idx: &[usize],
    u: &Unusable,
    n_rows: usize,
    skipped_seeds: &[u64],
) -> String {
    let (lo, hi) = window;
    let mut w = format!(
        "{} of {} values of {observable} in t = {lo}..{hi} ({} of {n_rows} realization{}) \
         are not positive and finite ({}) and are left out of the fit",
        u.total(),
        u.values,
        u.realizations,
        if n_rows == 1 { "" } else { "s" },
        u.parts()
    );
    if !skipped_seeds.is_empty() {
        let one = skipped_seeds.len() == 1;
        w += &format!(
            "; {} of {n_rows} realizations ({}) {} fewer than {MIN_SAMPLES} usable samples and {} not fitted",
            skipped_seeds.len(),
            seed_list(skipped_seeds),
            if one { "keeps" } else { "keep" },
            if one { "is" } else { "are" }
        );
    }
    // Files without realizations: the mean stands for them.
    let rows: Vec<&[f64]> = match p.observable(observable) {
        Some(o) if o.realizations.is_empty() => vec![&o.mean[..]],
        Some(o) => o.realizations.iter().map(|r| &r[..]).collect(),
        None => vec![],
    };
    let hint = match longest_clean_run(p, &rows, idx) {
        Some((a, b)) => {
            let (a, b) = (four_digits_toward(a, false), four_digits_toward(b, true));
            format!(" (every realization is positive over t = {a}..{b}: --window {a}:{b})")
        }
        None => format!(
            " (in this one, no {MIN_SAMPLES} successive samples are positive in every realization)"
        ),
    };
    if u.negative > 0 {
        w += &format!(
            ". {observable} is negative there: a power law (a straight line in log-log) cannot \
             describe it and a log-log fit is not meaningful. Fit a window where it stays \
             positive{hint}, or another observable; \
             `sweep plot FILE --observable {observable} --lin-y` shows where it changes sign"
        );
    } else if u.zero > 0 {
        w += &format!(
            ". A power law is never 0 (zeros: nothing has happened yet, or nothing in that \
             interval): fit a window where it is positive{hint}"
        );
    }
    if u.non_finite > 0 {
        w += ". `sweep run` never stores NaN or infinity (files written before `samples_reached` \
              existed padded realizations that ended early with NaN): check where this file comes from";
    }
    w
}

/// The curvature test of the mean's log-log samples `mean`, its error from
/// a jackknife over `rows` (see [`Curvature`]). A drift of the local slope
/// below 1e-6 over the window is rounding, not curvature (exact power laws).
fn curvature_test(
    time: &[f64],
    rows: &[&[f64]],
    idx: &[usize],
    mean: &LogSamples,
) -> Option<Curvature> {
    let (&x0, &x1) = (mean.x.first()?, mean.x.last()?);
    let centre = (x0 + x1) / 2.0;
    let (_, a, b) = quadratic(&mean.x, &mean.y, centre)?;
    let b_err = jackknife(time, rows, idx, |s| {
        quadratic(&s.x, &s.y, centre).map(|q| q.2)
    })?;
    let ends = end_slopes(mean, x0, x1);
    Some(Curvature::new(a, b, b_err, rows.len(), x0 - centre, x1 - centre).with_ends(ends, x0, x1))
}

/// The slopes of `s`'s log-log samples over the first and the last third
/// of `x0..x1` (ln t), each from at least two samples (least squares).
fn end_slopes(s: &LogSamples, x0: f64, x1: f64) -> Option<(f64, f64)> {
    let slope_in = |lo: f64, hi: f64| {
        let (x, y): (Vec<f64>, Vec<f64>) =
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, _)| (lo..=hi).contains(*x))
                .map(|(x, y)| (*x, *y))
                .unzip();
        line(&x, &y).map(|l| l.0)
    };
    let [a, b, c, d] = thirds(x0, x1);
    // A little slack so that samples on a third's edge count despite rounding.
    let eps = 1e-9 * (x1 - x0).abs().max(1.0);
    Some((slope_in(a, b + eps)?, slope_in(c - eps, d)?))
}

/// The ends of the first and the last third of `x0..x1`: [x0, x0 + w,
/// x1 - w, x1] with w = (x1 - x0) / 3.
fn thirds(x0: f64, x1: f64) -> [f64; 4] {
    let w = (x1 - x0) / 3.0;
    [x0, x0 + w, x1 - w, x1]
}

/// The curvature test per realization: each of `rows` fitted with the
/// quadratic on the same centre as the mean's, b the mean of their b_i,
/// its error their standard error (independent seeds, as for `exponent`).
/// Why both tests: the mean curve can be dominated by a few seeds late in
/// a clustered gas and so be too noisy to show a drift each seed has.
fn curvature_per_seed(rows: &[&LogSamples], mean: &LogSamples) -> Option<Curvature> {
    let (&x0, &x1) = (mean.x.first()?, mean.x.last()?);
    let centre = (x0 + x1) / 2.0;
    let q: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter_map(|s| quadratic(&s.x, &s.y, centre))
        .collect();
    if q.len() < 2 {
        return None;
    }
    let (a, _) = seed_mean_stderr(&q.iter().map(|q| q.1).collect::<Vec<_>>());
    let (b, b_err) = seed_mean_stderr(&q.iter().map(|q| q.2).collect::<Vec<_>>());
    let ends: Vec<(f64, f64)> = rows.iter().filter_map(|s| end_slopes(s, x0, x1)).collect();
    let mean_ends = (!ends.is_empty()).then(|| {
        let k = ends.len() as f64;
        (
            ends.iter().map(|e| e.0).sum::<f64>() / k,
            ends.iter().map(|e| e.1).sum::<f64>() / k,
        )
    });
    Some(
        Curvature::new(a, b, b_err, q.len(), x0 - centre, x1 - centre).with_ends(mean_ends, x0, x1),
    )
}

impl Curvature {
    /// With the local slopes measured over the thirds of `x0..x1` (ln t)
    /// where there are any (else the quadratic's at the ends stay; see
    /// [`Curvature::local_slope_start`]).
    fn with_ends(mut self, ends: Option<(f64, f64)>, x0: f64, x1: f64) -> Curvature {
        if let Some((start, end)) = ends {
            self.local_slope_start = start;
            self.local_slope_end = end;
            self.local_slope_times = thirds(x0, x1).map(f64::exp);
        }
        self
    }

    /// From the quadratic's a and b, b's error from `n` realizations, and
    /// the window's ends in u.
    fn new(a: f64, b: f64, b_err: f64, n: usize, u0: f64, u1: f64) -> Curvature {
        let threshold = three_sigma_threshold(n);
        let (start, end) = (a + 2.0 * b * u0, a + 2.0 * b * u1);
        Curvature {
            b,
            b_err,
            realizations: n,
            threshold,
            local_slope_start: start,
            local_slope_end: end,
            local_slope_times: [f64::NAN; 4],
            drifts: b.abs() > threshold * b_err && (end - start).abs() > 1e-6,
        }
    }
}

/// Fit one point. Only positive, finite values enter a log-log fit: the
/// others are counted, and named in `warnings`. A realization is fitted on
/// at least [`MIN_SAMPLES`] such samples; the point is skipped (with the
/// reason) when the window holds fewer sample times, no realization or the
/// ensemble mean keeps that many, or the observable is missing.
pub fn fit_point(p: &PointData, observable: &str, window: (f64, f64)) -> Result<PointFit, Skipped> {
    let (lo, hi) = window;
    let skip = |reason: String, warnings: Vec<String>| Skipped {
        point: p.id.clone(),
        not_stored: false,
        reason,
        warnings,
    };
    let Some(o) = p.observable(observable) else {
        return Err(Skipped {
            not_stored: true,
            ..skip(format!("{observable} is not stored at this point"), vec![])
        });
    };
    let idx = window_indices(&p.time, window);
    if idx.len() < MIN_SAMPLES {
        let what = if idx.is_empty() {
            format!("no sample in t = {lo}..{hi}")
        } else {
            format!(
                "only {} sample time{} in t = {lo}..{hi} ({MIN_SAMPLES} needed)",
                idx.len(),
                if idx.len() == 1 { "" } else { "s" }
            )
        };
        return Err(skip(format!("{what}: {}", sampled_at(p)), vec![]));
    }
    let rows: Vec<LogSamples> = o
        .realizations
        .iter()
        .map(|r| log_samples(&p.time, r, &idx))
        .collect();
    let mean = log_samples(&p.time, &o.mean, &idx);
    let fitted: Vec<(usize, (f64, f64, f64))> = rows
        .iter()
        .enumerate()
        .filter_map(|(j, s)| ols(&s.x, &s.y).map(|f| (j, f)))
        .collect();
    let skipped_seeds: Vec<u64> = (0..rows.len())
        .filter(|j| !fitted.iter().any(|(k, _)| k == j))
        .map(|j| p.seeds.get(j).copied().unwrap_or(j as u64))
        .collect();
    // Files without realizations: the mean is all there is.
    let counted: Vec<&LogSamples> = if rows.is_empty() {
        vec![&mean]
    } else {
        rows.iter().collect()
    };
    let mut unusable = Unusable {
        values: counted.len() * idx.len(),
        ..Unusable::default()
    };
    for s in &counted {
        unusable.add(s);
    }
    let mut warnings = vec![];
    if unusable.total() > 0 {
        warnings.push(unusable_warning(
            p,
            observable,
            window,
            &idx,
            &unusable,
            counted.len(),
            &skipped_seeds,
        ));
    }
    if !rows.is_empty() && fitted.is_empty() {
        let most = rows.iter().map(|s| s.x.len()).max().unwrap_or(0);
        return Err(skip(
            format!(
                "no realization has {MIN_SAMPLES} positive, finite values of {observable} in \
                 t = {lo}..{hi} (at most {most} of {})",
                idx.len()
            ),
            warnings,
        ));
    }
    let Some((slope_mean, intercept_mean, formal)) = ols(&mean.x, &mean.y) else {
        return Err(skip(
            format!(
                "the ensemble mean of {observable} has only {} positive, finite values in \
                 t = {lo}..{hi} ({MIN_SAMPLES} needed)",
                mean.x.len()
            ),
            warnings,
        ));
    };
    // The slope of the mean and its curvature, with errors from leaving
    // out realizations (those with a finite value in the window) in turn.
    let jack_rows: Vec<&[f64]> = o
        .realizations
        .iter()
        .filter(|r| idx.iter().any(|&k| r.get(k).is_some_and(|v| v.is_finite())))
        .map(|r| &r[..])
        .collect();
    let slope_of = |s: &LogSamples| ols(&s.x, &s.y).map(|f| f.0);
    // Over the samples the mean's own fit used (found: with a NaN in one
    // realization the mean is NaN there and its fit drops the time, which
    // the replicates, averaging the others, kept: an error bar of 3e-4 for
    // a slope that no replicate changes).
    let exponent_of_mean_err = jackknife(&p.time, &jack_rows, &mean.used, slope_of);
    let curvature = curvature_test(&p.time, &jack_rows, &mean.used, &mean);
    let fitted_rows: Vec<&LogSamples> = fitted.iter().map(|(j, _)| &rows[*j]).collect();
    let per_seed = curvature_per_seed(&fitted_rows, &mean);
    let n = fitted.len();
    let (exponent, exponent_err) = match n {
        0 => (slope_mean, formal),
        1 => (fitted[0].1 .0, fitted[0].1 .2),
        _ => seed_mean_stderr(&fitted.iter().map(|f| f.1 .0).collect::<Vec<_>>()),
    };
    let used: Vec<&LogSamples> = if n == 0 {
        vec![&mean]
    } else {
        fitted.iter().map(|(j, _)| &rows[*j]).collect()
    };
    let count = |s: &&LogSamples| s.used.len();
    let samples_used_min = used.iter().map(count).min().unwrap_or(0);
    let samples_used_max = used.iter().map(count).max().unwrap_or(0);
    let first = used.iter().map(|s| s.used[0]).min().unwrap_or(idx[0]);
    let last = used
        .iter()
        .filter_map(|s| s.used.last().copied())
        .max()
        .unwrap_or(idx[idx.len() - 1]);
    let t_range = (p.time[first], p.time[last]);
    let reaches_lo = p.time.iter().any(|&t| t > 0.0 && t <= lo);
    let reaches_hi = p.time.iter().any(|&t| t >= hi);
    let covers_window = reaches_lo && reaches_hi && first == idx[0] && last == idx[idx.len() - 1];
    let span_used = (t_range.1 / t_range.0).log10();
    let span_asked = (hi / lo).log10();
    if samples_used_min < FEW_SAMPLES || span_used < NARROW_SPAN * span_asked {
        let mut w = format!(
            "the fit of {observable} rests on {}{samples_used_min} samples spanning {span_used:.2} \
             decades (t = {}..{}) of the {span_asked:.2} asked (t = {lo}..{hi})",
            if samples_used_min < samples_used_max {
                "as few as "
            } else {
                ""
            },
            four_digits(t_range.0),
            four_digits(t_range.1)
        );
        if !(reaches_lo && reaches_hi) {
            w += &format!("; {}", sampled_at(p).replacen("it is", "the point is", 1));
        } else if unusable.total() > 0 {
            w += "; the values left out narrowed it";
        }
        w += ": the exponent is poorly determined";
        warnings.push(w);
    } else if span_used < MIN_DECADES {
        warnings.push(format!(
            "the fit of {observable} spans only {span_used:.2} decades of t (t = {}..{}, a factor \
             {:.2}): over less than {MIN_DECADES} decades any smooth curve looks like a power \
             law, and the exponent means little; widen the window",
            four_digits(t_range.0),
            four_digits(t_range.1),
            t_range.1 / t_range.0
        ));
    }
    let (t0, t1) = (p.time[mean.used[0]], p.time[mean.used[mean.used.len() - 1]]);
    let drift = |c: &Curvature, what: String, errors: String| {
        format!(
            "the local exponent of {what} drifts over the window: it is curved in ln t \
             (quadratic term b = {:.4} +- {}, {:.1} standard errors, {errors}; significant beyond \
             {:.2}), its local slope going from {}: not one power law over t = {lo}..{hi}, and the \
             exponent is a window average; fit a narrower window, or a law with corrections",
            c.b,
            error_text(c.b_err),
            c.b.abs() / c.b_err,
            c.threshold,
            slopes_text(c, t0, t1),
        )
    };
    if let Some(c) = curvature.as_ref().filter(|c| c.drifts) {
        warnings.push(drift(
            c,
            format!("ln <{observable}> (the slope of <{observable}>)"),
            format!("jackknife over {} realizations", c.realizations),
        ));
    }
    if let Some(c) = per_seed.as_ref().filter(|c| c.drifts) {
        warnings.push(drift(
            c,
            format!("ln {observable} in each realization (the mean of per-seed slopes)"),
            format!("mean over {} realizations", c.realizations),
        ));
    }
    Ok(PointFit {
        point: p.id.clone(),
        params: serde_json::to_value(&p.params).unwrap_or_default(),
        exponent,
        exponent_err,
        error_from_seeds: n >= 2,
        exponent_of_mean: slope_mean,
        exponent_of_mean_err,
        jackknife_realizations: if exponent_of_mean_err.is_some() {
            jack_rows.len()
        } else {
            0
        },
        decades: span_used,
        curvature,
        curvature_per_seed: per_seed,
        realizations: n,
        samples: idx.len(),
        prefactor_of_mean: intercept_mean.exp(),
        t_range,
        realizations_total: rows.len(),
        samples_used_min,
        samples_used_max,
        samples_of_mean: mean.used.len(),
        unusable,
        skipped_seeds,
        covers_window,
        warnings,
    })
}

impl PointFit {
    /// `8 realizations, 30 samples` or, when some were left out,
    /// `7 of 8 realizations, 3-9 of 30 samples`.
    pub fn counts(&self) -> String {
        let plural = if self.realizations_total == 1 {
            ""
        } else {
            "s"
        };
        let reals = if self.realizations == self.realizations_total {
            format!("{} realization{plural}", self.realizations)
        } else {
            format!(
                "{} of {} realization{plural}",
                self.realizations, self.realizations_total
            )
        };
        let (a, b) = (self.samples_used_min, self.samples_used_max);
        let samples = if a == b && a == self.samples {
            format!("{a} samples")
        } else if a == b {
            format!("{a} of {} samples", self.samples)
        } else {
            format!("{a}-{b} of {} samples", self.samples)
        };
        format!("{reals}, {samples}")
    }
}

/// `point <id> (<label>)`: how messages name a point.
pub fn point_name(p: &PointData, label: &str) -> String {
    if label.is_empty() {
        format!("point {}", p.id)
    } else {
        format!("point {} ({label})", p.id)
    }
}

/// Print the warnings of every fit (and skip) of `outcomes` on stderr,
/// `warning: <prefix>point <id> (<label>): ...`.
pub fn print_warnings<'a>(
    outcomes: impl IntoIterator<Item = (&'a PointData, &'a str, &'a Result<PointFit, Skipped>)>,
    prefix: &str,
) {
    for (p, label, o) in outcomes {
        let warnings = match o {
            Ok(f) => &f.warnings,
            Err(s) => &s.warnings,
        };
        for w in warnings {
            errln!("warning: {prefix}{}: {w}", point_name(p, label));
        }
    }
}

pub fn run(args: &FitArgs) -> Result<()> {
    crate::status::warn_if_stale(&args.file);
    let mut ens = read_ensemble(&args.file)?;
    // Labelled among all the file's points, so that one chosen keeps its label.
    let mut labels = crate::figures::point_labels(&ens.points);
    if let Some(prefix) = &args.point {
        let id = crate::export::by_prefix(&ens.points, prefix)
            .map_err(anyhow::Error::msg)?
            .id
            .clone();
        let k = ens.points.iter().position(|p| p.id == id).unwrap();
        ens.points = vec![ens.points.swap_remove(k)];
        labels = vec![labels.swap_remove(k)];
    }
    let outcomes: Vec<Result<PointFit, Skipped>> = ens
        .points
        .iter()
        .map(|p| fit_point(p, &args.observable, args.window))
        .collect();
    let points: Vec<&PointData> = ens.points.iter().collect();
    print_warnings(
        ens.points
            .iter()
            .zip(&labels)
            .zip(&outcomes)
            .map(|((p, l), o)| (p, l.as_str(), o)),
        "",
    );
    let skipped: Vec<(usize, &Skipped)> = outcomes
        .iter()
        .enumerate()
        .filter_map(|(k, o)| o.as_ref().err().map(|s| (k, s)))
        .filter(|(_, s)| !s.not_stored)
        .collect();
    let note_skipped = || {
        for (k, s) in &skipped {
            errln!(
                "note: {} not fitted: {}",
                point_name(&ens.points[*k], &labels[*k]),
                s.reason
            );
        }
    };
    let fits: Vec<&PointFit> = outcomes.iter().filter_map(|o| o.as_ref().ok()).collect();
    if fits.is_empty() {
        if points.len() > 1 {
            note_skipped();
        }
        bail!(
            "nothing to fit in {}: {}",
            args.file.display(),
            no_fit_reason(&points, &args.observable, args.window)
        );
    }
    if let Some(note) = crate::store::missing_at_some(&points, &args.observable) {
        errln!("note: {note}");
    }
    if let Some(note) = few_seeds_note(&fits) {
        errln!("note: {note}");
    }
    if args.json {
        note_skipped();
        outln!("{}", serde_json::to_string_pretty(&fits)?)?;
        return Ok(());
    }
    let y = &args.observable;
    outln!(
        "{}: <{y}> ~ t^a over t = {}..{}\n  a: slope of ln <{y}> (the ensemble mean, the law's exponent) \
         +- jackknife error over seeds\n  mean of per-seed slopes: of ln {y} in each realization \
         (the exponent of exp<ln {y}>) +- its standard error over seeds",
        ens.name,
        args.window.0,
        args.window.1
    )?;
    for (k, o) in outcomes.iter().enumerate() {
        let (p, label) = (&ens.points[k], labels[k].as_str());
        match o {
            Ok(f) => {
                let mut used = if f.covers_window {
                    String::new()
                } else {
                    format!(
                        "; fitted on t = {}..{}",
                        four_digits(f.t_range.0),
                        four_digits(f.t_range.1)
                    )
                };
                let u = &f.unusable;
                if u.total() > 0 {
                    let kind = match (u.negative > 0, u.zero > 0 || u.non_finite > 0) {
                        (true, false) => "< 0",
                        (false, _) if u.non_finite == 0 => "= 0",
                        _ => "<= 0 or not finite",
                    };
                    used += &format!("; {} of {} values {kind} left out", u.total(), u.values);
                }
                let of_mean = match f.exponent_of_mean_err {
                    Some(e) => format!(
                        "+- {} (jackknife over {} seeds)",
                        error_text(e),
                        f.jackknife_realizations
                    ),
                    None => "(no error bar)*".into(),
                };
                outln!(
                    "{} {}  {label:<40} slope of <{y}>: a = {:.4} {of_mean}; \
                     mean of per-seed slopes: {:.4} +- {}{}  ({}{used})",
                    if f.warnings.is_empty() { " " } else { "!" },
                    f.point,
                    f.exponent_of_mean,
                    f.exponent,
                    error_text(f.exponent_err),
                    if f.error_from_seeds { "" } else { "*" },
                    f.counts()
                )?;
            }
            Err(s) if !s.not_stored => {
                outln!("! {}  {label:<40} not fitted: {}", p.id, s.reason)?;
            }
            Err(_) => {}
        }
    }
    if fits
        .iter()
        .any(|f| !f.error_from_seeds || f.exponent_of_mean_err.is_none())
    {
        outln!(
            "  * fewer than two realizations: no jackknife (no error bar on the slope of <{y}>, no \
             curvature test), and the per-seed error is the formal least-squares error of one curve, \
             which ignores that its samples are correlated (far too small); run more seeds for an error bar"
        )?;
    }
    let warned = outcomes.iter().any(|o| match o {
        Ok(f) => !f.warnings.is_empty(),
        Err(s) => !s.warnings.is_empty(),
    });
    if warned {
        outln!(
            "  ! see the warnings on stderr: values left out, few samples, a window much narrower than \
             asked or under half a decade, or a local exponent drifting over the window"
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::Observable;
    use std::collections::BTreeMap;

    /// Found by the session-14 review: with a NaN in one realization the
    /// mean is NaN at that time and its fit drops it, but the jackknife's
    /// replicates (means of the others) kept it, giving an error to a slope
    /// no replicate can change. Identical power-law seeds except at that
    /// time: the slope of the mean is exact, its error and b's must be 0.
    #[test]
    fn the_jackknife_uses_the_samples_of_the_mean_s_fit() {
        let time: Vec<f64> = (0..20).map(|k| 1.5f64.powi(k)).collect();
        let n_t = time.len();
        let base: Vec<f64> = time.iter().map(|t| 2.0 * t.powf(-1.0)).collect();
        let mut rows = vec![base.clone(); 6];
        rows[0][10] = f64::NAN;
        for (j, r) in rows.iter_mut().enumerate().skip(1) {
            r[10] *= 1.0 + j as f64;
        }
        let mean: Vec<f64> = (0..n_t)
            .map(|k| rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64)
            .collect();
        let p = PointData {
            time: time.clone(),
            seeds: (0..6).collect(),
            observables: vec![crate::store::Observable {
                name: "R".into(),
                stderr: vec![0.0; n_t],
                mean,
                realizations: rows,
            }],
            ..PointData::new("p".into(), BTreeMap::new(), "{}".into(), 1, String::new())
        };
        let f = fit_point(&p, "R", (1.0, 1e4)).unwrap();
        assert!((f.exponent_of_mean + 1.0).abs() < 1e-12, "{f:?}");
        assert!(f.exponent_of_mean_err.unwrap() < 1e-12, "{f:?}");
        assert!(f.curvature.as_ref().unwrap().b_err < 1e-12, "{f:?}");
    }

    /// A real error under 5e-5 is not printed as 0.0000.
    #[test]
    fn small_errors_keep_their_digits() {
        assert_eq!(error_text(0.0166), "0.0166");
        assert_eq!(error_text(4.4e-5), "4.4e-5");
        assert_eq!(error_text(0.0), "0.0000");
        assert_eq!(error_text(f64::NAN), "NaN");
    }

    #[test]
    fn sample_times_in_four_digits() {
        assert_eq!(four_digits(0.077546), "0.07755");
        assert_eq!(four_digits(200.0), "200");
        assert_eq!(four_digits(145.93), "145.9");
        assert_eq!(four_digits(123_456.0), "123456");
        assert_eq!(four_digits(1e20), "1.000e20");
        assert_eq!(four_digits(3.2e-7), "3.200e-7");
    }

    fn point(realizations: Vec<Vec<f64>>, time: Vec<f64>) -> PointData {
        let n_t = time.len();
        let mean = (0..n_t)
            .map(|k| realizations.iter().map(|r| r[k]).sum::<f64>() / realizations.len() as f64)
            .collect();
        PointData {
            time,
            seeds: (0..realizations.len() as u64).collect(),
            observables: vec![Observable {
                name: "R".into(),
                stderr: vec![0.0; n_t],
                mean,
                realizations,
            }],
            ..PointData::new("p".into(), BTreeMap::new(), "{}".into(), 1, String::new())
        }
    }

    #[test]
    fn recovers_exact_power_laws_and_their_scatter() {
        let time: Vec<f64> = (0..30).map(|k| 1.5f64.powi(k)).collect();
        // Two realizations with exponents 0.3 and 0.4: mean 0.35, stderr 0.05.
        let r = |a: f64, c: f64| time.iter().map(|t| c * t.powf(a)).collect::<Vec<_>>();
        let p = point(vec![r(0.3, 2.0), r(0.4, 1.0)], time.clone());
        let f = fit_point(&p, "R", (10.0, 1e4)).unwrap();
        assert!((f.exponent - 0.35).abs() < 1e-12, "{f:?}");
        assert!((f.exponent_err - 0.05).abs() < 1e-12, "{f:?}");
        assert!(f.t_range.0 >= 10.0 && f.t_range.1 <= 1e4);
        assert_eq!(f.realizations, 2);
        assert!(f.error_from_seeds);
        // One realization: its formal error, flagged as such.
        let p = point(vec![r(0.3, 2.0)], time.clone());
        let f = fit_point(&p, "R", (10.0, 1e4)).unwrap();
        assert!(
            (f.exponent - 0.3).abs() < 1e-12 && !f.error_from_seeds,
            "{f:?}"
        );
    }

    /// NaN padding (files from before `samples_reached`) and injected
    /// NaN or infinity: left out, and said so, instead of skipped without
    /// a word.
    #[test]
    fn non_finite_values_are_left_out_and_named() {
        let time: Vec<f64> = (1..=20).map(|k| k as f64).collect();
        let mut short: Vec<f64> = time.iter().map(|t| t.powf(0.5)).collect();
        for v in short.iter_mut().skip(10) {
            *v = f64::NAN;
        }
        short[3] = f64::INFINITY;
        let p = point(vec![short], time);
        let f = fit_point(&p, "R", (1.0, 20.0)).unwrap();
        assert!((f.exponent - 0.5).abs() < 1e-12, "{f:?}");
        assert_eq!(f.unusable.non_finite, 11, "{f:?}");
        assert_eq!((f.samples, f.samples_used_min), (20, 9));
        assert_eq!(f.counts(), "1 realization, 9 of 20 samples");
        assert_eq!(f.t_range, (1.0, 10.0));
        assert!(!f.covers_window);
        assert!(
            f.warnings[0].starts_with("11 of 20 values of R in t = 1..20 (1 of 1 realization) are not positive and finite (11 NaN or infinite)")
                && f.warnings[0].contains("never stores NaN"),
            "{:?}",
            f.warnings
        );
    }

    /// Found with a2 and kurtosis of a free-cooling gas at r = 0.9, which
    /// are negative: the fit used the few positive samples, dropped the
    /// realization with fewer than three and the point whose every value
    /// is negative, and said "30 samples" (the window's) without a word.
    #[test]
    fn values_at_or_below_zero_are_counted_and_the_fit_says_so() {
        let time: Vec<f64> = (1..=10).map(|k| 2f64.powi(k)).collect();
        let good: Vec<f64> = time.iter().map(|t| t.powf(0.3)).collect();
        let mut crossing = good.clone();
        for v in crossing.iter_mut().take(4) {
            *v = -*v;
        }
        crossing[4] = 0.0;
        let negative: Vec<f64> = good.iter().map(|v| -v).collect();
        let mut p = point(vec![good.clone(), crossing, negative.clone()], time.clone());
        p.seeds = vec![11, 12, 13];
        let f = fit_point(&p, "R", (1.0, 2000.0)).unwrap();
        assert!((f.exponent - 0.3).abs() < 1e-12, "{f:?}");
        assert_eq!((f.realizations, f.realizations_total), (2, 3));
        assert_eq!((f.samples_used_min, f.samples_used_max), (5, 10));
        assert_eq!(f.skipped_seeds, [13]);
        assert_eq!(
            f.unusable,
            Unusable {
                negative: 14,
                zero: 1,
                non_finite: 0,
                realizations: 2,
                values: 30
            }
        );
        assert_eq!(f.counts(), "2 of 3 realizations, 5-10 of 10 samples");
        let w = &f.warnings[0];
        assert!(
            w.starts_with(
                "15 of 30 values of R in t = 1..2000 (2 of 3 realizations) are not positive and finite (14 negative, 1 zero)"
            ) && w.contains("1 of 3 realizations (seed 13) keeps fewer than 3 usable samples and is not fitted")
                && w.contains("a log-log fit is not meaningful")
                && w.contains("--lin-y"),
            "{w}"
        );
        // Every value negative: skipped, with the reason, not dropped.
        let p = point(vec![negative.clone(), negative], time.clone());
        let s = fit_point(&p, "R", (1.0, 2000.0)).unwrap_err();
        assert!(!s.not_stored);
        assert!(
            s.reason.starts_with("no realization has 3 positive, finite values of R in t = 1..2000 (at most 0 of 10)"),
            "{s:?}"
        );
        assert!(s.warnings[0].contains("20 negative"), "{s:?}");
        assert!(fit_point(&p, "K", (1.0, 2000.0)).unwrap_err().not_stored);
    }

    /// Zeros before anything happens (hopped, scattering_angle, K at early
    /// times): the warning names the window where every realization is
    /// positive, with bounds that keep its first and last samples.
    #[test]
    fn zeros_suggest_the_window_where_every_realization_is_positive() {
        let time: Vec<f64> = (0..12).map(|k| 1.37 * 1.5f64.powi(k)).collect();
        let late = |start: usize| -> Vec<f64> {
            (0..12)
                .map(|k| if k < start { 0.0 } else { time[k] })
                .collect()
        };
        let p = point(vec![late(2), late(4)], time.clone());
        let f = fit_point(&p, "R", (1.0, 1000.0)).unwrap();
        let w = &f.warnings[0];
        let hint = w.split("--window ").nth(1).unwrap().trim_end_matches(')');
        let window = parse_window(hint).unwrap();
        assert_eq!(
            window_indices(&time, window),
            (4..12).collect::<Vec<_>>(),
            "{w}"
        );
        assert!(
            w.contains("(6 zero)") && w.contains("A power law is never 0"),
            "{w}"
        );
        assert!(!w.contains("negative"), "{w}");
        assert_eq!(four_digits_toward(1.17560, false), "1.175");
        assert_eq!(four_digits_toward(1.17560, true), "1.176");
        assert_eq!(four_digits_toward(200.0, true), "200");
    }

    /// Found with an elastic blast run to t = 800 next to one run to 5000:
    /// `--window 500:5000` fitted it on 3 samples over 0.16 decades under a
    /// header saying 500..5000, and `900:5000` left it out of the table.
    #[test]
    fn a_series_ending_in_the_window_is_fitted_on_what_is_there_and_said_so() {
        let time: Vec<f64> = (0..=20).map(|k| 0.5 * 1.45f64.powi(k)).collect();
        let r: Vec<f64> = time.iter().map(|t| t.powf(0.5)).collect();
        let p = point(vec![r.clone(), r], time.clone());
        let f = fit_point(&p, "R", (300.0, 5000.0)).unwrap();
        assert_eq!(f.samples, 3, "{f:?}");
        assert!(!f.covers_window);
        assert_eq!(f.t_range.1, *time.last().unwrap());
        assert!(
            f.warnings[0].starts_with("the fit of R rests on 3 samples spanning 0.32 decades")
                && f.warnings[0].contains(
                    "of the 1.22 asked (t = 300..5000); the point is sampled at t = 0.5.."
                )
                && f.warnings[0].ends_with("the exponent is poorly determined"),
            "{:?}",
            f.warnings
        );
        let s = fit_point(&p, "R", (2000.0, 5000.0)).unwrap_err();
        assert!(
            s.reason
                .starts_with("no sample in t = 2000..5000: it is sampled at t = 0.5..8"),
            "{s:?}"
        );
        // A window inside the samples: covered, nothing to say.
        let f = fit_point(&p, "R", (1.0, 500.0)).unwrap();
        assert!(f.covers_window && f.warnings.is_empty(), "{f:?}");
    }

    /// Standard normal deviates from a fixed seed (Box-Muller).
    fn normals(seed: u64) -> impl FnMut() -> f64 {
        use rand_core::{RngCore, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        move || {
            let u = |r: &mut rand_xoshiro::Xoshiro256PlusPlus| {
                ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (a, b) = (u(&mut rng), u(&mut rng));
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        }
    }

    /// `seeds` realizations of ln y = c_i + a_i ln t + b u^2 + noise, with
    /// u = ln t - ln t_mid and c_i, a_i, noise Gaussian (sd `sc`, `sa`,
    /// `sn`) around 0, `a`.
    #[allow(clippy::too_many_arguments)]
    fn ensemble(
        g: &mut impl FnMut() -> f64,
        time: &[f64],
        seeds: usize,
        a: f64,
        b: f64,
        t_mid: f64,
        (sc, sa, sn): (f64, f64, f64),
    ) -> PointData {
        let rows = (0..seeds)
            .map(|_| {
                let (c, ai) = (sc * g(), a + sa * g());
                time.iter()
                    .map(|t| {
                        let u = (t / t_mid).ln();
                        (c + ai * t.ln() + b * u * u + sn * g()).exp()
                    })
                    .collect()
            })
            .collect();
        point(rows, time.to_vec())
    }

    /// Error bars from fewer than 8 seeds get a note with their own
    /// uncertainty, 1/sqrt(2 (n - 1)); one seed (no error from seeds) or 8
    /// do not.
    #[test]
    fn few_seeds_are_noted() {
        let time: Vec<f64> = (0..25).map(|k| 10f64 * 1.33f64.powi(k)).collect();
        let mut g = normals(3);
        let fit = |g: &mut _, n| {
            let p = ensemble(g, &time, n, -1.2, 0.0, 1.0, (1.0, 0.05, 0.05));
            fit_point(&p, "R", (10.0, 1e4)).unwrap()
        };
        let (one, four, five, eight) = (
            fit(&mut g, 1),
            fit(&mut g, 4),
            fit(&mut g, 5),
            fit(&mut g, 8),
        );
        assert_eq!(few_seeds_note(&[&one, &eight]), None);
        let note = few_seeds_note(&[&five, &eight, &four]).unwrap();
        assert!(
            note.starts_with("2 points were fitted on fewer than 8 realizations (the fewest: 4)")
                && note.contains("seeds is itself uncertain")
                && note.contains("(41 % at n = 4), and +- 2 errors cover"),
            "{note}"
        );
        assert!(few_seeds_note(&[&five]).unwrap().starts_with("1 point was"));
    }

    /// The slope of <y> gets a jackknife error that is the spread of that
    /// slope over independent ensembles (not a factor 2 off, not the
    /// per-seed stderr), and a pure power law with noise almost never
    /// trips the curvature warning.
    #[test]
    fn jackknife_error_of_the_slope_of_the_mean_is_its_spread() {
        let time: Vec<f64> = (0..25).map(|k| 10f64 * 1.33f64.powi(k)).collect();
        let mut g = normals(7);
        let (mut slopes, mut var_jack, mut var_seeds, mut drifts) = (vec![], 0.0, 0.0, 0);
        let m = 400;
        for _ in 0..m {
            let p = ensemble(&mut g, &time, 8, -1.2, 0.0, 1.0, (1.0, 0.05, 0.05));
            let f = fit_point(&p, "R", (10.0, 1e4)).unwrap();
            assert_eq!(f.jackknife_realizations, 8);
            slopes.push(f.exponent_of_mean);
            var_jack += f.exponent_of_mean_err.unwrap().powi(2) / m as f64;
            var_seeds += f.exponent_err.powi(2) / m as f64;
            let c = f.curvature.as_ref().unwrap();
            let per_seed = f.curvature_per_seed.as_ref().unwrap();
            drifts += c.drifts as usize + per_seed.drifts as usize;
            let warned = |what: &str| f.warnings.iter().any(|w| w.contains(what));
            assert_eq!(c.drifts, warned("(the slope of <R>) drifts"));
            assert_eq!(
                per_seed.drifts,
                warned("(the mean of per-seed slopes) drifts")
            );
        }
        let mean = slopes.iter().sum::<f64>() / m as f64;
        let var_true = slopes.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (m - 1) as f64;
        let ratio = (var_jack / var_true).sqrt();
        // Prefactors scattering by e^{+-1} weigh the mean towards few seeds:
        // its slope scatters more than the per-seed slopes' mean.
        assert!(var_jack > 1.5 * var_seeds, "{var_jack} {var_seeds}");
        assert!(
            (0.85..1.2).contains(&ratio),
            "jackknife / true spread = {ratio}"
        );
        // Seeds whose slopes scatter by s make <y> steeper by s^2 ln t
        // (lognormal mean), here at the window's centre ln t = ln 316.
        let expected = -1.2 + 0.05f64.powi(2) * 316f64.ln();
        assert!((mean - expected).abs() < 0.004, "{mean} vs {expected}");
        // 3 sigma (Student's t for 8 seeds): 0.3 % false alarms for Gaussian
        // estimates; 1 % here for the mean, where prefactors weigh it
        // towards few seeds and slopes that scatter curve <y> a little.
        assert!(
            drifts <= 12,
            "{drifts} of {m} pure power laws warned as curved"
        );
    }

    /// Identical realizations: leaving one out changes nothing, error 0;
    /// a pure power law is not curved.
    #[test]
    fn identical_seeds_have_no_jackknife_error() {
        let time: Vec<f64> = (0..20).map(|k| 1.7f64.powi(k)).collect();
        let r: Vec<f64> = time.iter().map(|t| 3.0 * t.powf(-1.2)).collect();
        let p = point(vec![r.clone(); 5], time.clone());
        let f = fit_point(&p, "R", (1.0, 1e5)).unwrap();
        assert!((f.exponent_of_mean + 1.2).abs() < 1e-12, "{f:?}");
        assert!(f.exponent_of_mean_err.unwrap() < 1e-12, "{f:?}");
        assert_eq!(f.jackknife_realizations, 5);
        for c in [f.curvature.unwrap(), f.curvature_per_seed.unwrap()] {
            assert!(!c.drifts && c.b.abs() < 1e-12 && c.b_err < 1e-12, "{c:?}");
        }
        assert!(f.warnings.is_empty(), "{:?}", f.warnings);
        // One realization: no jackknife, no curvature test.
        let p = point(vec![r], time);
        let f = fit_point(&p, "R", (1.0, 1e5)).unwrap();
        assert_eq!(
            (f.exponent_of_mean_err, f.jackknife_realizations),
            (None, 0)
        );
        assert!(f.curvature.is_none() && f.curvature_per_seed.is_none());
    }

    /// Found with free cooling over t = 1..1e5 (local slopes -0.44 to -1.40,
    /// printed as a clean a = -1.22 +- 0.04): a law curved in log-log is
    /// warned about, with its local slopes at the window's ends.
    #[test]
    fn a_curved_law_warns_that_the_exponent_drifts() {
        // ln y = c_i + a ln t + b u^2, u centred on the window: the local
        // slope a + 2 b u runs from a - b ln(hi/lo) to a + b ln(hi/lo).
        let time: Vec<f64> = (0..30).map(|k| 1.5f64.powi(k)).collect();
        let (lo, hi) = (1.0, *time.last().unwrap());
        let t_mid = (lo * hi).sqrt();
        let b = -0.03;
        let mut g = normals(3);
        let p = ensemble(&mut g, &time, 8, -1.0, b, t_mid, (0.3, 0.02, 0.05));
        let f = fit_point(&p, "R", (lo, hi)).unwrap();
        let c = f.curvature.clone().unwrap();
        // The local slopes are measured over the first and last thirds in
        // ln t, centred at u = -+2/3 of the half-width.
        let half = (hi / lo).ln() / 2.0;
        let (start, end) = (
            -1.0 - 2.0 * b * half * 2.0 / 3.0,
            -1.0 + 2.0 * b * half * 2.0 / 3.0,
        );
        assert!(c.drifts, "{c:?}");
        assert!((c.b - b).abs() < 0.005, "{c:?}");
        assert!(
            (c.local_slope_start - start).abs() < 0.03,
            "{c:?} vs {start}"
        );
        assert!((c.local_slope_end - end).abs() < 0.03, "{c:?} vs {end}");
        // Each seed is curved the same way: the per-seed test sees it too.
        let per_seed = f.curvature_per_seed.clone().unwrap();
        assert!(
            per_seed.drifts && (per_seed.b - b).abs() < 0.005,
            "{per_seed:?}"
        );
        assert!(
            (per_seed.local_slope_start - start).abs() < 0.03,
            "{per_seed:?}"
        );
        assert_eq!(f.warnings.len(), 2, "{:?}", f.warnings);
        assert!(f.warnings[1].starts_with(
            "the local exponent of ln R in each realization (the mean of per-seed slopes) drifts"
        ));
        let w = &f.warnings[0];
        assert!(
            w.starts_with("the local exponent of ln <R> (the slope of <R>) drifts over the window")
                && w.contains(&format!(
                    "from {:.3} (over t = 1..{}) to",
                    c.local_slope_start,
                    four_digits(c.local_slope_times[1])
                ))
                && w.contains("jackknife over 8 realizations"),
            "{w}"
        );
    }

    /// The drift warning's local slopes are the data's, over the window's
    /// first and last thirds, not the quadratic's at its ends (found by a
    /// user audit: Haff's law over t = 1..10 was said to go from +0.003,
    /// where T falls with slope -0.05).
    #[test]
    fn drift_warning_gives_the_measured_local_slopes() {
        // Haff's law T = (1 + t / 5)^-2: local slope -2 (t/5) / (1 + t/5),
        // -0.33 at t = 1 and -1.33 at t = 10.
        let time: Vec<f64> = (0..16).map(|k| 10f64.powf(k as f64 / 15.0)).collect();
        let haff = |t: f64| (1.0 + t / 5.0).powi(-2);
        let mut g = normals(11);
        let rows = (0..8)
            .map(|_| {
                time.iter()
                    .map(|&t| haff(t) * (0.002 * g()).exp())
                    .collect()
            })
            .collect();
        let f = fit_point(&point(rows, time.clone()), "R", (1.0, 10.0)).unwrap();
        let c = f.curvature.clone().unwrap();
        assert!(c.drifts, "{c:?}");
        // The exact curve's least-squares slope over each third.
        let exact = LogSamples {
            x: time.iter().map(|t| t.ln()).collect(),
            y: time.iter().map(|&t| haff(t).ln()).collect(),
            ..Default::default()
        };
        let (x0, x1) = (0.0, 10f64.ln());
        let (start, end) = end_slopes(&exact, x0, x1).unwrap();
        assert!(
            (c.local_slope_start - start).abs() < 0.01,
            "{c:?} vs {start}"
        );
        assert!((c.local_slope_end - end).abs() < 0.01, "{c:?} vs {end}");
        // The quadratic's slope at t = 1 is another number.
        let (_, a, b) = quadratic(&exact.x, &exact.y, x1 / 2.0).unwrap();
        assert!(
            (a - b * x1 - start).abs() > 0.05,
            "{} vs {start}",
            a - b * x1
        );
        assert_eq!(c.local_slope_times[0], 1.0);
        assert!((c.local_slope_times[3] - 10.0).abs() < 1e-9);
        let w = &f.warnings[0];
        assert!(
            w.contains(&format!(
                "from {:.3} (over t = 1..2.154) to {:.3} (over t = 4.642..10)",
                c.local_slope_start, c.local_slope_end
            )),
            "{w}"
        );
    }

    /// A window of 0.4 decades with plenty of samples: warned about (the
    /// old warning only compared with the window asked).
    #[test]
    fn a_window_under_half_a_decade_is_warned_about() {
        let time: Vec<f64> = (0..200).map(|k| 1.05f64.powi(k)).collect();
        let r: Vec<f64> = time.iter().map(|t| t.powf(0.5)).collect();
        let p = point(vec![r.clone(), r], time);
        let f = fit_point(&p, "R", (100.0, 250.0)).unwrap();
        assert!((f.decades - 0.38).abs() < 0.02, "{f:?}");
        assert_eq!(f.warnings.len(), 1, "{:?}", f.warnings);
        assert!(
            f.warnings[0].starts_with("the fit of R spans only 0.38 decades of t (t = ")
                && f.warnings[0].contains("widen the window"),
            "{:?}",
            f.warnings
        );
        let f = fit_point(&p, "R", (100.0, 400.0)).unwrap();
        assert!(f.warnings.is_empty(), "{:?}", f.warnings);
    }

    #[test]
    fn curvature_threshold_is_students_t_at_three_sigma() {
        assert_eq!(three_sigma_threshold(2), 235.8);
        assert_eq!(three_sigma_threshold(10), 4.09);
        // 13 degrees of freedom: the entry for 12, the larger.
        assert_eq!(three_sigma_threshold(14), 3.76);
        assert_eq!(three_sigma_threshold(1000), 3.06);
        // The quadratic fit recovers an exact parabola.
        let x: Vec<f64> = (0..6).map(|k| k as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|u| 1.0 - 2.0 * (u - 2.5) + 0.25 * (u - 2.5).powi(2))
            .collect();
        let (c0, a, b) = quadratic(&x, &y, 2.5).unwrap();
        assert!((c0 - 1.0).abs() < 1e-12 && (a + 2.0).abs() < 1e-12 && (b - 0.25).abs() < 1e-12);
    }

    #[test]
    fn window_syntax_is_checked() {
        assert_eq!(parse_window("10:100"), Ok((10.0, 100.0)));
        for bad in ["100:10", "0:5", "a:b", "5", "1:inf"] {
            assert!(parse_window(bad).is_err(), "{bad}");
        }
    }
}
