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
    /// Slope of ln(mean y) against ln t over the same samples.
    pub exponent_of_mean: f64,
    /// Realizations that had at least three usable samples in the window.
    pub realizations: usize,
    /// Samples of the time axis inside the window.
    pub samples: usize,
    /// Prefactor A of y = A t^a fitted to the ensemble mean.
    pub prefactor_of_mean: f64,
    /// Times actually used (first and last sample in the window).
    pub t_range: (f64, f64),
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

/// Log-log samples of `values` at the window's sample indices, skipping
/// non-positive or non-finite entries (a realization that stopped early).
fn log_samples(time: &[f64], values: &[f64], idx: &[usize]) -> (Vec<f64>, Vec<f64>) {
    idx.iter()
        .filter(|&&k| k < values.len() && values[k].is_finite() && values[k] > 0.0)
        .map(|&k| (time[k].ln(), values[k].ln()))
        .unzip()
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
                "{observable} is a histogram per sample time (a distribution, not a time series): \
                 fit a series such as its moments instead (`kurtosis`, `a2`), or read it with `sweep export FILE --json`"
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

/// Fit one point; None when the window holds fewer than three samples or
/// the observable is missing.
pub fn fit_point(p: &PointData, observable: &str, window: (f64, f64)) -> Option<PointFit> {
    let o = p.observable(observable)?;
    let idx = window_indices(&p.time, window);
    let (mx, my) = log_samples(&p.time, &o.mean, &idx);
    let (slope_mean, intercept_mean, formal) = ols(&mx, &my)?;
    let slopes: Vec<(f64, f64)> = o
        .realizations
        .iter()
        .filter_map(|r| {
            let (x, y) = log_samples(&p.time, r, &idx);
            ols(&x, &y).map(|(s, _, e)| (s, e))
        })
        .collect();
    let n = slopes.len();
    let (exponent, exponent_err) = match n {
        0 => (slope_mean, formal),
        1 => slopes[0],
        _ => seed_mean_stderr(&slopes.iter().map(|s| s.0).collect::<Vec<_>>()),
    };
    Some(PointFit {
        point: p.id.clone(),
        params: serde_json::to_value(&p.params).unwrap_or_default(),
        exponent,
        exponent_err,
        error_from_seeds: n >= 2,
        exponent_of_mean: slope_mean,
        realizations: n,
        samples: idx.len(),
        prefactor_of_mean: intercept_mean.exp(),
        t_range: (p.time[idx[0]], p.time[*idx.last()?]),
    })
}

pub fn run(args: &FitArgs) -> Result<()> {
    crate::status::warn_if_stale(&args.file);
    let ens =
        read_ensemble(&args.file).with_context(|| format!("reading {}", args.file.display()))?;
    let fits: Vec<PointFit> = ens
        .points
        .iter()
        .filter_map(|p| fit_point(p, &args.observable, args.window))
        .collect();
    let points: Vec<&PointData> = ens.points.iter().collect();
    if fits.is_empty() {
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
        outln!("{}", serde_json::to_string_pretty(&fits)?)?;
        return Ok(());
    }
    let labels = crate::figures::point_labels(&ens.points);
    outln!(
        "{}: {} ~ t^a over t = {}..{} (a: mean of per-realization slopes +- its standard error)",
        ens.name,
        args.observable,
        args.window.0,
        args.window.1
    )?;
    for f in &fits {
        let label = ens
            .points
            .iter()
            .position(|p| p.id == f.point)
            .map_or("", |k| labels[k].as_str());
        outln!(
            "  {}  {label:<40} a = {:.4} +- {:.4}{}  (slope of mean {:.4}; {} realizations, {} samples)",
            f.point,
            f.exponent,
            f.exponent_err,
            if f.error_from_seeds { "" } else { "*" },
            f.exponent_of_mean,
            f.realizations,
            f.samples
        )?;
    }
    if fits.iter().any(|f| !f.error_from_seeds) {
        outln!(
            "  * fewer than two realizations: the error is the formal least-squares error of one curve, \
             which ignores that its samples are correlated (far too small); run more seeds for an error bar"
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::Observable;
    use std::collections::BTreeMap;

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

    #[test]
    fn skips_samples_a_realization_did_not_reach() {
        let time: Vec<f64> = (1..=20).map(|k| k as f64).collect();
        let mut short: Vec<f64> = time.iter().map(|t| t.powf(0.5)).collect();
        for v in short.iter_mut().skip(10) {
            *v = f64::NAN;
        }
        let p = point(vec![short], time);
        let f = fit_point(&p, "R", (1.0, 20.0)).unwrap();
        assert!((f.exponent - 0.5).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn window_syntax_is_checked() {
        assert_eq!(parse_window("10:100"), Ok((10.0, 100.0)));
        for bad in ["100:10", "0:5", "a:b", "5", "1:inf"] {
            assert!(parse_window(bad).is_err(), "{bad}");
        }
    }
}
