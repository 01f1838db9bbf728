//! `sweep bck`: the Boudet-Cassagne-Kellay radius law of a blast in a
//! dissipative granular gas (Boudet, Cassagne & Kellay, PRL 103, 224501
//! (2009)),
//!
//!   t / t0 = I(R / R0),   I(y) = int_0^y x^{D/2} e^x dx,
//!
//! fitted to R(t) of every point over a time window. For R << R0 the law is
//! the energy-conserving (Taylor-von Neumann-Sedov) blast, R ~ t^{2/(D+2)};
//! for R >> R0 dissipation wins and R grows only logarithmically,
//! R ~ R0 ln(t / t0). Only the product t0 R0^{-(D+2)/2} matters while
//! R << R0, so the window must reach the crossover for R0 to be defined.
//!
//! The fit minimises the squared residuals of ln R (R the measured quantity)
//! over (ln t0, ln R0): a coarse grid, then Nelder-Mead. Each realization is
//! fitted on its own; t0 and R0 are the means of the per-seed values with
//! their standard errors (as `sweep fit` does for exponents), and the law
//! fitted to the ensemble mean is drawn over the whole run with the ratio
//! data / law, so one sees where the data leave it.

use crate::fss::fit::nelder_mead;
use crate::plot::{Curve, Figure};
use crate::store::{read_ensemble, PointData};
use crate::{errln, outln};
use anyhow::{bail, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct BckArgs {
    /// Ensemble file written by `sweep run` (an explosion).
    pub file: PathBuf,
    /// Radius observable to fit.
    #[arg(long, default_value = "R")]
    pub observable: String,
    /// Time window `t_lo:t_hi` of the fit.
    #[arg(long, value_parser = crate::exponents::parse_window, allow_hyphen_values = true)]
    pub window: (f64, f64),
    /// Only these points (id or id prefix; repeatable). Default: all.
    #[arg(long)]
    pub point: Vec<String>,
    /// Relative deviation |R / R_BCK - 1| that counts as leaving the law.
    #[arg(long, default_value_t = 0.05)]
    pub tolerance: f64,
    /// Where to write the figures (default: next to the file).
    #[arg(long)]
    pub plot_dir: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `I(y) = int_0^y x^a e^x dx` for `y >= 0`, `a >= 0`, from the series
/// `y^{a+1} sum_k y^k / (k! (a + k + 1))` (all terms positive, so no
/// cancellation; converges for every y). Infinite beyond y = 700.
pub fn bck_integral(y: f64, a: f64) -> f64 {
    if y <= 0.0 {
        return 0.0;
    }
    if y > 700.0 {
        return f64::INFINITY;
    }
    let (mut term, mut sum) = (1.0, 0.0);
    let mut k = 0u32;
    loop {
        let add = term / (a + k as f64 + 1.0);
        sum += add;
        k += 1;
        if k as f64 > y && add <= 1e-17 * sum {
            break;
        }
        term *= y / k as f64;
    }
    y.powf(a + 1.0) * sum
}

/// The BCK radius at time t: `R0 I^{-1}(t / t0)` (bisection on the
/// increasing I), with `a = D/2`.
pub fn bck_radius(t: f64, t0: f64, r0: f64, a: f64) -> f64 {
    let target = t / t0;
    if target.is_nan() || target <= 0.0 {
        return 0.0;
    }
    let mut hi = 1.0;
    while bck_integral(hi, a) < target {
        hi *= 2.0;
        if hi > 700.0 {
            return f64::INFINITY;
        }
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if bck_integral(mid, a) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * hi {
            break;
        }
    }
    r0 * 0.5 * (lo + hi)
}

/// Below this largest R / R0 of the window the data do not define R0: the
/// law then differs from its early (elastic-blast) limit by under about 3 %
/// in R (`t / t0 = (R/R0)^{a+1} / (a+1) (1 + (a+1)/(a+2) R/R0 + ...)`), the
/// scatter of measured fronts, and least squares slide along the valley
/// `t0 R0^{-(a+1)}` = const (found: per-seed fits of elastic blasts at
/// R0 ~ 10^15, whose mean and error were printed as results).
pub const MIN_R_OVER_R0: f64 = 0.1;

/// One fit of the law.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BckFit {
    pub t0: f64,
    pub r0: f64,
    /// Root-mean-square residual of ln R over the window.
    pub rms_log: f64,
    /// Whether the window reaches R / R0 >= [`MIN_R_OVER_R0`], so that R0
    /// (and t0) are defined; otherwise only `early_amplitude` is.
    pub determined: bool,
    /// K = R0^{a+1} / t0 (a = D/2), what the early law R^{a+1} = (a+1) K t
    /// depends on: defined whether or not R0 is.
    pub early_amplitude: f64,
}

/// Least squares of ln R over (ln t0, ln R0) for samples with t, R > 0;
/// None with fewer than three such samples.
pub fn fit_bck(time: &[f64], radius: &[f64], a: f64) -> Option<BckFit> {
    let pts: Vec<(f64, f64)> = time
        .iter()
        .zip(radius)
        .filter(|(t, r)| **t > 0.0 && **r > 0.0 && r.is_finite())
        .map(|(t, r)| (*t, r.ln()))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let cost = |p: &[f64]| -> f64 {
        let (t0, r0) = (p[0].exp(), p[1].exp());
        pts.iter()
            .map(|(t, lr)| {
                let m = bck_radius(*t, t0, r0, a);
                if m > 0.0 && m.is_finite() {
                    (lr - m.ln()).powi(2)
                } else {
                    1e6
                }
            })
            .sum()
    };
    let (lt_min, lt_max) = (pts[0].0.ln(), pts[pts.len() - 1].0.ln());
    let lr_min = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let lr_max = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    // Coarse grid: R0 from well below to well above the data, t0 likewise.
    let mut best = (f64::INFINITY, vec![0.0, 0.0]);
    let n = 24;
    for i in 0..=n {
        let lt0 = lt_min - 8.0 + (lt_max - lt_min + 12.0) * i as f64 / n as f64;
        for j in 0..=n {
            let lr0 = lr_min - 4.0 + (lr_max - lr_min + 8.0) * j as f64 / n as f64;
            let c = cost(&[lt0, lr0]);
            if c < best.0 {
                best = (c, vec![lt0, lr0]);
            }
        }
    }
    let p = nelder_mead(cost, &best.1, &[0.3, 0.3], 1e-14, 4000);
    let rms_log = (cost(&p) / pts.len() as f64).sqrt();
    Some(BckFit {
        t0: p[0].exp(),
        r0: p[1].exp(),
        rms_log,
        determined: lr_max - p[1] >= MIN_R_OVER_R0.ln(),
        early_amplitude: ((a + 1.0) * p[1] - p[0]).exp(),
    })
}

/// The law fitted to one point.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PointBck {
    pub point: String,
    pub params: serde_json::Value,
    /// Mean of the per-realization t0 and R0 over the realizations whose
    /// fit determines them, with standard errors (NaN with fewer than two;
    /// t0 and R0 are then those of the mean curve, or NaN if it does not
    /// determine them either).
    pub t0: f64,
    pub t0_err: f64,
    pub r0: f64,
    pub r0_err: f64,
    /// Realizations fitted (whether or not their fit determines R0).
    pub realizations: usize,
    /// Of those, the ones whose window stays below R / R0 = `MIN_R_OVER_R0`.
    pub undetermined: usize,
    /// Mean and standard error of the per-realization K = R0^{D/2+1} / t0.
    pub early_amplitude: f64,
    pub early_amplitude_err: f64,
    /// The fit to the ensemble mean (drawn in the figure).
    pub of_mean: BckFit,
    /// First sample after the window where |R / R_BCK - 1| > tolerance
    /// (None: the data stay within tolerance to the end).
    pub departs_at: Option<f64>,
    /// R / R_BCK at the last sample.
    pub ratio_at_end: f64,
    pub t_range: (f64, f64),
}

/// Fit one point; None without the observable or three samples in the window.
pub fn fit_point(
    p: &PointData,
    observable: &str,
    window: (f64, f64),
    tolerance: f64,
) -> Option<PointBck> {
    let o = p.observable(observable)?;
    let a = 0.5 * p.param_f64("dim").unwrap_or(2.0);
    let idx = crate::exponents::window_indices(&p.time, window);
    let pick = |v: &[f64]| -> (Vec<f64>, Vec<f64>) {
        idx.iter()
            .filter(|&&k| k < v.len())
            .map(|&k| (p.time[k], v[k]))
            .unzip()
    };
    let (t, r) = pick(&o.mean);
    let of_mean = fit_bck(&t, &r, a)?;
    let per_seed: Vec<BckFit> = o
        .realizations
        .iter()
        .filter_map(|rz| {
            let (t, r) = pick(rz);
            fit_bck(&t, &r, a)
        })
        .collect();
    let determined: Vec<&BckFit> = per_seed.iter().filter(|f| f.determined).collect();
    let stats = |fits: &[&BckFit], f: &dyn Fn(&BckFit) -> f64, fallback: f64| -> (f64, f64) {
        if fits.len() < 2 {
            return (fallback, f64::NAN);
        }
        crate::exponents::seed_mean_stderr(&fits.iter().map(|x| f(x)).collect::<Vec<_>>())
    };
    let mean_or_nan = |v: f64| if of_mean.determined { v } else { f64::NAN };
    let (t0, t0_err) = stats(&determined, &|f| f.t0, mean_or_nan(of_mean.t0));
    let (r0, r0_err) = stats(&determined, &|f| f.r0, mean_or_nan(of_mean.r0));
    let all: Vec<&BckFit> = per_seed.iter().collect();
    let (early_amplitude, early_amplitude_err) =
        stats(&all, &|f| f.early_amplitude, of_mean.early_amplitude);
    let ratio = |k: usize| o.mean[k] / bck_radius(p.time[k], of_mean.t0, of_mean.r0, a);
    let departs_at = (0..p.time.len())
        .filter(|&k| p.time[k] > window.1 && o.mean[k].is_finite())
        .find(|&k| (ratio(k) - 1.0).abs() > tolerance)
        .map(|k| p.time[k]);
    let last = (0..p.time.len()).rev().find(|&k| o.mean[k].is_finite())?;
    Some(PointBck {
        point: p.id.clone(),
        params: serde_json::to_value(&p.params).unwrap_or_default(),
        t0,
        t0_err,
        r0,
        r0_err,
        realizations: per_seed.len(),
        undetermined: per_seed.len() - determined.len(),
        early_amplitude,
        early_amplitude_err,
        of_mean,
        departs_at,
        ratio_at_end: ratio(last),
        t_range: (p.time[idx[0]], p.time[*idx.last()?]),
    })
}

pub fn run(args: &BckArgs) -> Result<()> {
    if !(args.tolerance.is_finite() && args.tolerance > 0.0) {
        bail!("--tolerance {} must be a positive number", args.tolerance);
    }
    crate::status::warn_if_stale(&args.file);
    let ens = read_ensemble(&args.file)?; // the error names the file
    let labels = crate::figures::point_labels(&ens.points);
    let chosen: Vec<(usize, &PointData)> = ens
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| args.point.is_empty() || args.point.iter().any(|x| p.id.starts_with(x)))
        .collect();
    // The law is a growing radius: a falling observable (found: `--observable
    // T` of a cooling gas "fitted" t0 = 0, R0 = 0.001) is refused.
    let falling: Vec<String> = chosen
        .iter()
        .filter_map(|(_, p)| {
            let o = p.observable(&args.observable)?;
            let idx = crate::exponents::window_indices(&p.time, args.window);
            // Only values the fit can take (older files pad with NaN).
            let inside: Vec<usize> = idx
                .into_iter()
                .filter(|&k| k < o.mean.len() && o.mean[k].is_finite() && o.mean[k] > 0.0)
                .collect();
            let (&first, &last) = (inside.first()?, inside.last()?);
            let grows =
                o.mean[last].partial_cmp(&o.mean[first]) == Some(std::cmp::Ordering::Greater);
            (inside.len() >= 2 && !grows).then(|| {
                format!(
                    "{} goes from {:.4} at t = {:.4} to {:.4} at t = {:.4}",
                    p.id, o.mean[first], p.time[first], o.mean[last], p.time[last]
                )
            })
        })
        .collect();
    if !falling.is_empty() {
        bail!(
            "the BCK law describes a radius that grows, but {} does not grow over t = {}..{} at {} \
             point(s):\n  {}\nfit the radius of an explosion (--observable R) over a window where it grows",
            args.observable,
            args.window.0,
            args.window.1,
            falling.len(),
            falling.join("\n  ")
        );
    }
    let fits: Vec<(usize, PointBck)> = chosen
        .iter()
        .filter_map(|(k, p)| {
            fit_point(p, &args.observable, args.window, args.tolerance).map(|f| (*k, f))
        })
        .collect();
    if chosen.is_empty() && !args.point.is_empty() {
        bail!(
            "no point of {} has an id starting with {}",
            args.file.display(),
            args.point.join(" or ")
        );
    }
    if fits.is_empty() {
        let points: Vec<&PointData> = chosen.iter().map(|(_, p)| *p).collect();
        bail!(
            "nothing to fit in {}: {}",
            args.file.display(),
            crate::exponents::no_fit_reason(&points, &args.observable, args.window)
        );
    }
    let obs = &args.observable;
    let mut fig = Figure::new(format!(
        "{}: {obs}(t) and the BCK law fitted over t = {}..{}",
        ens.name, args.window.0, args.window.1
    ))
    .x_label("t (units of d / v0)")
    .y_label(obs.as_str())
    .log_x()
    .log_y();
    let mut ratio_fig = Figure::new(format!("{}: {obs} / {obs}_BCK", ens.name))
        .x_label("t (units of d / v0)")
        .y_label(format!("{obs} / {obs}_BCK"))
        .log_x();
    for (k, f) in &fits {
        let p = &ens.points[*k];
        let o = p.observable(obs).expect("fitted");
        let a = 0.5 * p.param_f64("dim").unwrap_or(2.0);
        let keep: Vec<usize> = (0..p.time.len())
            .filter(|&i| p.time[i] > 0.0 && o.mean[i].is_finite())
            .collect();
        let t: Vec<f64> = keep.iter().map(|&i| p.time[i]).collect();
        let model: Vec<f64> = t
            .iter()
            .map(|&t| bck_radius(t, f.of_mean.t0, f.of_mean.r0, a))
            .collect();
        let y: Vec<f64> = keep.iter().map(|&i| o.mean[i]).collect();
        let e: Vec<f64> = keep.iter().map(|&i| o.stderr[i]).collect();
        fig = fig
            .curve(Curve::new(labels[*k].clone(), t.clone(), y.clone()).err(e.clone()))
            .curve(
                Curve::new(
                    if f.of_mean.determined {
                        format!("BCK: t0 = {:.3}, R0 = {:.2}", f.of_mean.t0, f.of_mean.r0)
                    } else {
                        format!(
                            "BCK early law: K = {:.3} (R0 undetermined)",
                            f.of_mean.early_amplitude
                        )
                    },
                    t.clone(),
                    model.clone(),
                )
                .line_only(),
            );
        let ratio: Vec<f64> = y.iter().zip(&model).map(|(y, m)| y / m).collect();
        let re: Vec<f64> = e.iter().zip(&model).map(|(e, m)| e / m).collect();
        ratio_fig = ratio_fig.curve(Curve::new(labels[*k].clone(), t, ratio).err(re));
    }
    let (dir, stem) = crate::figures::figure_place(&args.file, args.plot_dir.as_deref())?;
    let written = [
        fig.save(dir.join(format!("{stem}_{obs}_bck")))?,
        ratio_fig.save(dir.join(format!("{stem}_{obs}_bck_ratio")))?,
    ];
    if args.json {
        let out: Vec<&PointBck> = fits.iter().map(|(_, f)| f).collect();
        outln!("{}", serde_json::to_string_pretty(&out)?)?;
        return Ok(());
    }
    outln!(
        "{}: t/t0 = int_0^(R/R0) x^(D/2) e^x dx fitted to {obs} over t = {}..{} \
         (mean of per-realization t0, R0 +- standard error)",
        ens.name,
        args.window.0,
        args.window.1
    )?;
    let pm = |v: f64, e: f64, d: usize| {
        if e.is_finite() {
            format!("{v:.d$} +- {e:.d$}")
        } else {
            format!("{v:.d$} (no error: fewer than 2 realizations determine it)")
        }
    };
    for (k, f) in &fits {
        let depart = match f.departs_at {
            Some(t) => format!(
                "leaves the law (> {} %) at t = {t:.4}",
                args.tolerance * 100.0
            ),
            None if f.t_range.1 >= ens.points[*k].time.last().copied().unwrap_or(0.0) => {
                "the window reaches the end of the run".into()
            }
            None => "within tolerance after the window".into(),
        };
        let skipped = if f.undetermined > 0 {
            format!(
                ", {} of them left out: R0 undetermined in their window",
                f.undetermined
            )
        } else {
            String::new()
        };
        if f.of_mean.determined && f.r0.is_finite() {
            outln!(
                "  {}  {:<32} t0 = {}  R0 = {}  (mean curve: t0 {:.4}, R0 {:.3}, rms ln R {:.4}; \
                 {} realizations{skipped}); {depart}; R / R_BCK = {:.3} at the end",
                f.point,
                labels[*k],
                pm(f.t0, f.t0_err, 4),
                pm(f.r0, f.r0_err, 3),
                f.of_mean.t0,
                f.of_mean.r0,
                f.of_mean.rms_log,
                f.realizations,
                f.ratio_at_end
            )?;
        } else {
            outln!(
                "  {}  {:<32} R0 not determined: the window stays where R / R0 < {MIN_R_OVER_R0} \
                 (the early law R^(D/2+1) = (D/2+1) K t, which fixes only K = R0^(D/2+1) / t0 = {}; \
                 rms ln R {:.4}; {} realizations); a window reaching later times defines R0; \
                 {depart}; R / R_BCK = {:.3} at the end",
                f.point,
                labels[*k],
                pm(f.early_amplitude, f.early_amplitude_err, 4),
                f.of_mean.rms_log,
                f.realizations,
                f.ratio_at_end
            )?;
        }
    }
    for [svg, png] in written {
        errln!("{}\n{}", svg.display(), png.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_matches_closed_forms() {
        // D = 2: int x e^x = (y - 1) e^y + 1 = y e^y - (e^y - 1) (the
        // second form without cancellation at small y); D = 0: e^y - 1.
        for y in [1e-3, 0.5, 2.0, 10.0, 40.0] {
            let d2 = y * f64::exp(y) - f64::exp_m1(y);
            assert!((bck_integral(y, 1.0) / d2 - 1.0).abs() < 1e-12, "y = {y}");
            let d0 = f64::exp_m1(y);
            assert!((bck_integral(y, 0.0) / d0 - 1.0).abs() < 1e-12, "y = {y}");
        }
        // D = 3 small y: y^{5/2} / (5/2).
        assert!((bck_integral(1e-4, 1.5) / (1e-4f64.powf(2.5) / 2.5) - 1.0).abs() < 1e-3);
        // Inverse.
        let r = bck_radius(123.0, 2.0, 3.0, 1.5);
        assert!((bck_integral(r / 3.0, 1.5) * 2.0 / 123.0 - 1.0).abs() < 1e-12);
    }

    /// The law at times `t` with 0.5 % multiplicative noise, deterministic.
    fn noisy_radius(t: &[f64], t0: f64, r0: f64, a: f64) -> Vec<f64> {
        t.iter()
            .enumerate()
            .map(|(k, &t)| bck_radius(t, t0, r0, a) * (1.0 + 0.005 * ((k * 7919) as f64).sin()))
            .collect()
    }

    #[test]
    fn recovers_t0_and_r0_from_synthetic_data() {
        for (a, t0, r0) in [(1.0, 0.7, 12.0), (1.5, 3.0, 5.0)] {
            let t: Vec<f64> = (0..40).map(|k| 10f64.powf(-1.0 + 0.1 * k as f64)).collect();
            let f = fit_bck(&t, &noisy_radius(&t, t0, r0, a), a).unwrap();
            assert!((f.t0 / t0 - 1.0).abs() < 0.03, "{f:?}");
            assert!((f.r0 / r0 - 1.0).abs() < 0.03, "{f:?}");
            assert!(f.rms_log < 0.01, "{f:?}");
        }
    }

    /// Data in the early regime only (R << R0): the fit cannot define R0
    /// and says so; K = R0^{a+1} / t0 is still recovered.
    #[test]
    fn early_data_leave_r0_undetermined_but_fix_k() {
        let a = 1.0;
        let (t0, r0) = (1e6, 1e3);
        let t: Vec<f64> = (0..30).map(|k| 10f64.powf(0.1 * k as f64)).collect();
        let f = fit_bck(&t, &noisy_radius(&t, t0, r0, a), a).unwrap();
        assert!(!f.determined, "{f:?}");
        let k = r0.powf(a + 1.0) / t0;
        assert!(
            (f.early_amplitude / k - 1.0).abs() < 0.03,
            "{f:?} vs K = {k}"
        );
        // The synthetic data of `recovers_t0_and_r0_from_synthetic_data` reach
        // the crossover: determined there.
        let t: Vec<f64> = (0..40).map(|k| 10f64.powf(-1.0 + 0.1 * k as f64)).collect();
        let r: Vec<f64> = t.iter().map(|&t| bck_radius(t, 0.7, 12.0, a)).collect();
        assert!(fit_bck(&t, &r, a).unwrap().determined);
    }

    #[test]
    fn early_law_is_the_elastic_blast() {
        // R << R0: R = R0 ((D+2)/2 t/t0)^{2/(D+2)}.
        let (t0, r0) = (1.0, 1e4);
        let r = bck_radius(1e-6, t0, r0, 1.0);
        assert!((r / (r0 * 2e-6f64.sqrt()) - 1.0).abs() < 1e-3, "{r}");
    }
}
