//! `sweep fit`: power-law exponents y ~ t^a of one observable over a time
//! window, for every point of an ensemble file, with errors from the
//! scatter between realizations.
//!
//! Why per realization: the samples of one realization are strongly
//! correlated in time, so the formal error of a least-squares fit to a mean
//! curve is far too small. Each realization is fitted on its own (ordinary
//! least squares of ln y against ln t over the window) and the exponent is
//! the mean of the per-seed slopes with the standard error of that mean,
//! the honest error for independent seeds. The slope of the ensemble mean
//! is reported beside it (it differs from the mean slope when realizations
//! scatter strongly, e.g. in clustered gases).

use crate::store::{read_ensemble, PointData};
use crate::{errln, outln};
use anyhow::{bail, Context, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct FitArgs {
    /// Ensemble file written by `sweep run`.
    pub file: PathBuf,
    /// Observable to fit (a group under /points/<id>/, e.g. T, K, R, E).
    #[arg(long, default_value = "T")]
    pub observable: String,
    /// Time window `t_lo:t_hi` of the fit (inclusive, in the file's time unit).
    #[arg(long, value_parser = parse_window)]
    pub window: (f64, f64),
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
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
    /// Slope of ln(mean y) against ln t over the mean's usable samples.
    pub exponent_of_mean: f64,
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
    let n = x.len();
    if n < 3 {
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
    let intercept = my - slope * mx;
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - intercept - slope * a).powi(2))
        .sum();
    Some((slope, intercept, (rss / (nf - 2.0) / sxx).sqrt()))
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
                crate::store::histogram_is_not_a_series("fit")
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
    }
    Ok(PointFit {
        point: p.id.clone(),
        params: serde_json::to_value(&p.params).unwrap_or_default(),
        exponent,
        exponent_err,
        error_from_seeds: n >= 2,
        exponent_of_mean: slope_mean,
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
    let ens =
        read_ensemble(&args.file).with_context(|| format!("reading {}", args.file.display()))?;
    let outcomes: Vec<Result<PointFit, Skipped>> = ens
        .points
        .iter()
        .map(|p| fit_point(p, &args.observable, args.window))
        .collect();
    let labels = crate::figures::point_labels(&ens.points);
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
    if args.json {
        note_skipped();
        outln!("{}", serde_json::to_string_pretty(&fits)?)?;
        return Ok(());
    }
    outln!(
        "{}: {} ~ t^a over t = {}..{} (a: mean of per-realization slopes +- its standard error)",
        ens.name,
        args.observable,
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
                outln!(
                    "{} {}  {label:<40} a = {:.4} +- {}{}  (slope of mean {:.4}; {}{used})",
                    if f.warnings.is_empty() { " " } else { "!" },
                    f.point,
                    f.exponent,
                    error_text(f.exponent_err),
                    if f.error_from_seeds { "" } else { "*" },
                    f.exponent_of_mean,
                    f.counts()
                )?;
            }
            Err(s) if !s.not_stored => {
                outln!("! {}  {label:<40} not fitted: {}", p.id, s.reason)?;
            }
            Err(_) => {}
        }
    }
    if fits.iter().any(|f| !f.error_from_seeds) {
        outln!(
            "  * fewer than two realizations: the error is the formal least-squares error of one curve, \
             which ignores that its samples are correlated (far too small); run more seeds for an error bar"
        )?;
    }
    let warned = outcomes.iter().any(|o| match o {
        Ok(f) => !f.warnings.is_empty(),
        Err(s) => !s.warnings.is_empty(),
    });
    if warned {
        outln!(
            "  ! see the warnings on stderr: values left out, few samples, or a window much narrower than asked"
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::Observable;
    use std::collections::BTreeMap;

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

    #[test]
    fn window_syntax_is_checked() {
        assert_eq!(parse_window("10:100"), Ok((10.0, 100.0)));
        for bad in ["100:10", "0:5", "a:b", "5", "1:inf"] {
            assert!(parse_window(bad).is_err(), "{bad}");
        }
    }
}
