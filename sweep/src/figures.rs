//! `sweep plot`: log-log curves of one observable for every point of an
//! ensemble file, with standard-error bands, written as SVG and PNG next to
//! the file (or in `--plot-dir`). Labels name the parameters that vary
//! between points. Explosion snapshots stored in the file are drawn as
//! pictures of moving versus resting particles.
//!
//! A logarithmic y axis cannot show values <= 0 (a2 and kurtosis of an
//! inelastic gas are negative; hopped and scattering_angle are 0 before
//! anything happens): the figure leaves them out, stderr names each curve
//! with how many of its samples are lost and suggests `--lin-y`, and the
//! legend marks a curve with no value > 0. When no curve has any, the y
//! axis is linear, with a note. `--fit` reports what [`fit_point`] left out
//! or could not fit, as `sweep fit` does.
//!
//! [`fit_point`]: crate::exponents::fit_point

use crate::plot::{Curve, Figure};
use crate::store::{read_ensemble, PointData};
use crate::{errln, outln};
use anyhow::{bail, Context, Result};
use std::collections::BTreeSet;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct PlotArgs {
    /// Ensemble file written by `sweep run`.
    pub file: PathBuf,
    /// Observable to draw (a group under /points/<id>/, e.g. T, K, R, Na, E).
    #[arg(long, default_value = "T")]
    pub observable: String,
    /// Where to write the figures (default: next to the file).
    #[arg(long)]
    pub plot_dir: Option<PathBuf>,
    /// Only these points (id or unique id prefix; repeatable); legends then name
    /// what varies among them. Default: all.
    #[arg(long)]
    pub point: Vec<String>,
    /// Linear y axis instead of logarithmic.
    #[arg(long)]
    pub lin_y: bool,
    /// Also draw the stored snapshots (explosions): moving versus resting particles, PNG only,
    /// `<stem>_snapshot_p<k>_t<time>.png`. 2D only: 3D snapshots are counted on stderr.
    #[arg(long)]
    pub snapshots: bool,
    /// With --snapshots: draw only the square around the disturbance (the
    /// moving particles' extent from the box centre, plus a quarter).
    #[arg(long)]
    pub snapshot_zoom: bool,
    /// Overlay, for every point, the power law fitted to its mean over the
    /// window `t_lo:t_hi`, with its slope and jackknife error (`sweep fit`'s
    /// "slope of <y>") in the legend.
    #[arg(long, value_parser = crate::exponents::parse_window, allow_hyphen_values = true)]
    pub fit: Option<(f64, f64)>,
    /// Scaled time axis x = t * PARAM^EXP (e.g. `lambda^1.5`), for collapses.
    #[arg(long, value_name = "PARAM^EXP")]
    pub scale_x: Option<String>,
    /// Scaled observable y * t^EXP (e.g. `-0.3333` for R t^(-1/3)).
    #[arg(long, value_name = "EXP", allow_hyphen_values = true)]
    pub scale_y_t: Option<f64>,
}

/// The axis scaling of a collapse plot.
pub struct Scaling {
    /// `(parameter, exponent)` multiplying t.
    x: Option<(String, f64)>,
    /// Power of t multiplying the observable.
    y_t: f64,
}

impl Scaling {
    /// The factor on t and the power of t on y for point `p`; None (the
    /// point is left out, with a message) when its parameter cannot scale a
    /// log axis, e.g. lambda = 0 for `lambda^1.5`.
    fn factors(&self, p: &crate::store::PointData) -> Option<(f64, f64)> {
        let sx = match &self.x {
            None => 1.0,
            Some((key, e)) => match p.param_f64(key) {
                Some(v) if v > 0.0 && v.is_finite() => v.powf(*e),
                other => {
                    errln!(
                        "sweep plot: point {} left out of the scaled plot: {key} = {} cannot scale a log axis",
                        p.id,
                        other.map_or("absent".into(), |v| v.to_string())
                    );
                    return None;
                }
            },
        };
        Some((sx, self.y_t))
    }
}

impl PlotArgs {
    fn scaling(&self) -> Result<Scaling> {
        let x = match &self.scale_x {
            None => None,
            Some(s) => {
                let (k, e) = s.split_once('^').with_context(|| {
                    format!("--scale-x {s:?}: expected PARAM^EXP, e.g. lambda^1.5")
                })?;
                let e: f64 = e
                    .trim()
                    .parse()
                    .ok()
                    .filter(|e: &f64| e.is_finite())
                    .with_context(|| {
                        format!("--scale-x {s:?}: exponent {e:?} is not a finite number")
                    })?;
                Some((k.trim().to_string(), e))
            }
        };
        Ok(Scaling {
            x,
            y_t: self.scale_y_t.unwrap_or(0.0),
        })
    }
    fn scaled(&self) -> bool {
        self.scale_x.is_some() || self.scale_y_t.is_some()
    }
    fn x_label(&self, scene: &str) -> String {
        // Explosions are timed by the impulse speed, gases by their initial thermal speed.
        // (Viscoelastic particles have unit radius, hard ones unit diameter.)
        let unit = if scene == "viscoelastic_explosion" {
            "radius / v0"
        } else if scene.contains("explosion") {
            "d / v0"
        } else {
            "d / v_th(0)"
        };
        match &self.scale_x {
            None => format!("t (units of {unit})"),
            Some(s) => format!("t {s} (t in units of {unit})"),
        }
    }
    fn y_label(&self) -> String {
        match self.scale_y_t {
            None => self.observable.clone(),
            Some(e) => format!("{} t^({e})", self.observable),
        }
    }
}

/// Where the figures of `file` go (`plot_dir`, created if needed, or the
/// file's directory) and the stem of their names (the file's, see
/// [`ensemble_stem`]).
pub fn figure_place(
    file: &std::path::Path,
    plot_dir: Option<&std::path::Path>,
) -> Result<(PathBuf, String)> {
    let dir = match plot_dir {
        Some(d) => d.to_path_buf(),
        None => file.parent().map(|p| p.to_path_buf()).unwrap_or_default(),
    };
    std::fs::create_dir_all(&dir)?;
    let stem = ensemble_stem(file).unwrap_or_else(|| "ensemble".into());
    Ok((dir, stem))
}

/// The name of an ensemble file without its `.h5` (or `.hdf5`, `.hdf`):
/// `fc.r0.9` for `fc.r0.9.h5`. Any other dot is part of the name (unlike
/// `Path::file_stem`, which gives `fc.r0` for files `fc.r0.8` and `fc.r0.9`
/// alike, so that their figures would overwrite each other). None without a
/// file name.
pub fn ensemble_stem(file: &std::path::Path) -> Option<String> {
    let name = file.file_name()?.to_string_lossy().into_owned();
    let stem = match name.rsplit_once('.') {
        Some((stem, ext))
            if !stem.is_empty()
                && ["h5", "hdf5", "hdf"]
                    .iter()
                    .any(|e| ext.eq_ignore_ascii_case(e)) =>
        {
            stem.to_string()
        }
        _ => name,
    };
    Some(stem)
}

/// One legend label per point, naming the parameters that differ between
/// points (or N when none does).
pub fn point_labels(points: &[crate::store::PointData]) -> Vec<String> {
    let Some(first) = points.first() else {
        return vec![];
    };
    // Keys of every point: a key only some points have (kappa: hopping
    // points only) varies too.
    let varying: BTreeSet<&String> = points
        .iter()
        .flat_map(|p| p.params.keys())
        // t_first is derived from the density by default; it is not a choice worth a label.
        .filter(|key| *key != "t_first")
        .filter(|key| {
            points
                .iter()
                .any(|p| p.params.get(*key) != first.params.get(*key))
        })
        .collect();
    points
        .iter()
        .map(|p| {
            if varying.is_empty() {
                format!("N = {}", p.n_particles)
            } else {
                varying
                    .iter()
                    .map(|k| format!("{k} = {}", p.params.get(*k).map_or("none".into(), short)))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        })
        .collect()
}

/// Refuse a parameter that no point has (`--scale-x foo^1` left every
/// point out, saying "foo = absent cannot scale a log axis"; found by a
/// user audit). `N` is always there (see [`PointData::param_f64`]). A
/// parameter that some points have is left to [`Scaling::factors`].
fn check_param_name(points: &[PointData], option: &str, key: &str, given: &str) -> Result<()> {
    if key == "N" || points.iter().any(|p| p.params.contains_key(key)) {
        return Ok(());
    }
    let mut known: BTreeSet<&str> = points
        .iter()
        .flat_map(|p| p.params.keys().map(String::as_str))
        .collect();
    known.insert("N");
    bail!(crate::store::no_such_parameter(option, given, key, known))
}

pub fn run(args: &PlotArgs) -> Result<()> {
    crate::status::warn_if_stale(&args.file);
    let mut ens = read_ensemble(&args.file)?; // the error names the file
    if !args.point.is_empty() {
        // One point per --point, as `export` takes it (an ambiguous prefix
        // drew every point it matched).
        let mut keep = BTreeSet::new();
        for x in &args.point {
            keep.insert(
                crate::export::by_prefix(&ens.points, x)
                    .map_err(anyhow::Error::msg)?
                    .id
                    .clone(),
            );
        }
        ens.points.retain(|p| keep.contains(&p.id));
    }
    if ens.points.is_empty() {
        bail!(
            "{} holds no points{}",
            args.file.display(),
            if args.point.is_empty() {
                ""
            } else {
                " matching --point"
            }
        );
    }
    let labels = point_labels(&ens.points);
    let obs = &args.observable;
    let points: Vec<&PointData> = ens.points.iter().collect();
    if let Some(note) = crate::store::missing_at_some(&points, obs) {
        errln!("note: {note}");
    }
    let scale = args.scaling()?;
    if let Some((key, _)) = &scale.x {
        check_param_name(
            &ens.points,
            "--scale-x",
            key,
            args.scale_x.as_deref().unwrap_or(key),
        )?;
    }
    // What each point contributes: its curve (t = 0 has no place on a log
    // x axis) and the values a log y axis could not show.
    struct Drawn<'a> {
        p: &'a PointData,
        o: &'a crate::store::Observable,
        label: String,
        sx: f64,
        sy_exp: f64,
        keep: Vec<usize>,
        non_positive: usize,
        negative: usize,
        non_finite: usize,
    }
    let mut drawn: Vec<Drawn> = vec![];
    let mut unscalable = 0;
    for (p, label) in ens.points.iter().zip(&labels) {
        let Some(o) = p.observable(obs) else { continue };
        let Some((sx, sy_exp)) = scale.factors(p) else {
            unscalable += 1;
            continue;
        };
        let sampled: Vec<usize> = (0..p.time.len()).filter(|&k| p.time[k] > 0.0).collect();
        // `sweep run` never stores NaN or infinity; older files padded
        // realizations that ended early with NaN.
        let keep: Vec<usize> = sampled
            .iter()
            .copied()
            .filter(|&k| o.mean[k].is_finite())
            .collect();
        // t^b > 0: the scaled y has the sign of the mean.
        let non_positive = keep.iter().filter(|&&k| o.mean[k] <= 0.0).count();
        let negative = keep.iter().filter(|&&k| o.mean[k] < 0.0).count();
        drawn.push(Drawn {
            p,
            o,
            label: label.clone(),
            sx,
            sy_exp,
            non_finite: sampled.len() - keep.len(),
            keep,
            non_positive,
            negative,
        });
    }
    if drawn.is_empty() && unscalable > 0 {
        bail!(
            "nothing to draw: every point of {} with observable {obs} was left out of the scaled plot (see above)",
            args.file.display()
        );
    }
    if drawn.is_empty() {
        // As `fit` says (found by a review: plot called a stored histogram
        // absent).
        if ens
            .points
            .iter()
            .any(|p| p.histograms.iter().any(|h| h.name == *obs))
        {
            bail!(
                "{obs} in {} {}",
                args.file.display(),
                crate::store::histogram_is_not_a_series_in(
                    "plot",
                    obs,
                    crate::store::observable_names(&ens.points)
                )
            );
        }
        // A plain list (it was printed as a Rust set, {"E", "Na", ...}).
        let available = crate::store::observable_names(&ens.points)
            .into_iter()
            .collect::<Vec<_>>()
            .join(", ");
        bail!(
            "no point of {} has observable {obs}; it has: {available}",
            args.file.display()
        );
    }
    let mut log_y = !args.lin_y;
    let non_positive: usize = drawn.iter().map(|d| d.non_positive).sum();
    if log_y && non_positive > 0 {
        let which: Vec<String> = drawn
            .iter()
            .filter(|d| d.non_positive > 0)
            .map(|d| {
                let of = d.keep.len();
                let kind = if d.negative == 0 {
                    "= 0"
                } else if d.negative == d.non_positive {
                    "< 0"
                } else {
                    "<= 0"
                };
                if d.non_positive == of {
                    format!("{}: all {of} samples {kind}, no curve drawn", d.label)
                } else {
                    format!("{}: {} of {of} samples {kind}", d.label, d.non_positive)
                }
            })
            .collect();
        if drawn.iter().all(|d| d.non_positive == d.keep.len()) {
            // A log axis could show nothing at all.
            log_y = false;
            errln!(
                "note: {obs} is <= 0 at every sample of every curve ({}), which a logarithmic y axis \
                 cannot show: the y axis is linear instead",
                which.join("; ").replace(", no curve drawn", "")
            );
        } else {
            let negative = drawn.iter().any(|d| d.negative > 0);
            errln!(
                "warning: {obs} is {} at samples a logarithmic y axis cannot show, left out of the figure \
                 ({}); draw it with --lin-y{}",
                if negative { "<= 0" } else { "0" },
                which.join("; "),
                if negative {
                    " (where it is negative, neither a log-log view nor a power-law fit applies)"
                } else {
                    ""
                }
            );
        }
    }
    let non_finite: Vec<String> = drawn
        .iter()
        .filter(|d| d.non_finite > 0)
        .map(|d| format!("{} ({} samples)", d.label, d.non_finite))
        .collect();
    if !non_finite.is_empty() {
        errln!(
            "warning: {obs} is NaN or infinite at some samples, left out: {} \
             (`sweep run` never stores them; files written before `samples_reached` existed padded \
             realizations that ended early with NaN)",
            non_finite.join(", ")
        );
    }
    let mut fig = Figure::new(format!("{}: {obs}(t)", ens.name))
        .x_label(args.x_label(&ens.scene))
        .y_label(args.y_label())
        .log_x();
    if log_y {
        fig = fig.log_y();
    }
    let mut fits = vec![];
    for (colour, d) in drawn.iter().enumerate() {
        let (p, o, sx, sy_exp) = (d.p, d.o, d.sx, d.sy_exp);
        let x = d.keep.iter().map(|&k| p.time[k] * sx).collect();
        let y = d
            .keep
            .iter()
            .map(|&k| o.mean[k] * p.time[k].powf(sy_exp))
            .collect();
        let e = d
            .keep
            .iter()
            .map(|&k| {
                if o.stderr[k].is_finite() {
                    o.stderr[k] * p.time[k].powf(sy_exp)
                } else {
                    0.0
                }
            })
            .collect();
        // The legend says when a curve has nothing the axis can show.
        let label = if log_y && d.non_positive > 0 && d.non_positive == d.keep.len() {
            format!("{} (no value > 0)", d.label)
        } else {
            d.label.clone()
        };
        fig = fig.curve(Curve::new(label, x, y).err(e));
        let Some(w) = args.fit else { continue };
        let fit = crate::exponents::fit_point(p, obs, w);
        if let Ok(f) = &fit {
            // The fitted law, drawn in the plot's (possibly scaled) variables:
            // y t^b = A t^(a+b) and x = s t  =>  y' = A s^-(a+b) x^(a+b).
            let a = f.exponent_of_mean + sy_exp;
            // Drawn in its curve's colour (the legend said "fit 3", a number
            // it gives no curve). With more curves than colours (they
            // repeat after 8) the fits are left out of the legend, which
            // would crowd out the plot, and printed instead.
            // The line drawn is the mean's law, so the label gives the
            // slope of the mean and its jackknife error (it gave the mean
            // of per-seed slopes, another exponent: -1.60 against the
            // line's -1.28 in fss_2d at L = 56).
            let text = match f.exponent_of_mean_err {
                Some(e) => format!(
                    "a = {:.3} +- {e:.3} ({} seeds)",
                    f.exponent_of_mean, f.jackknife_realizations
                ),
                // One curve's formal error is no error bar (see `exponents`).
                None => format!(
                    "a = {:.3} ({} seed, no error bar)",
                    f.exponent_of_mean, f.realizations
                ),
            };
            let in_legend = drawn.len() <= crate::plot::PALETTE.len();
            if !in_legend {
                crate::errln!("--fit of {}: {text}", d.label);
            }
            fig = fig.fitted_law(
                if in_legend {
                    format!("fit: {text}")
                } else {
                    String::new()
                },
                f.prefactor_of_mean * sx.powf(-a),
                a,
                (f.t_range.0 * sx, f.t_range.1 * sx),
                colour,
            );
        }
        fits.push((p, d.label.as_str(), fit));
    }
    crate::exponents::print_warnings(fits.iter().map(|(p, l, f)| (*p, *l, f)), "--fit: ");
    for (p, label, fit) in &fits {
        if let Err(s) = fit {
            errln!(
                "note: --fit: no fit drawn for {}: {}",
                crate::exponents::point_name(p, label),
                s.reason
            );
        }
    }
    let (dir, stem) = figure_place(&args.file, args.plot_dir.as_deref())?;
    // With fitted laws drawn, or a linear y axis, a name of its own: the
    // plain figure of the same observable is kept (found by user audits:
    // it was overwritten, by `--fit` and later by `--lin-y`).
    let suffix = format!(
        "{}{}{}",
        if args.scaled() { "_scaled" } else { "" },
        if args.lin_y { "_lin" } else { "" },
        if args.fit.is_some() { "_fit" } else { "" }
    );
    let [svg, png] = fig.save(dir.join(format!("{stem}_{obs}{suffix}")))?;
    outln!("{}\n{}", svg.display(), png.display())?;
    if args.snapshots {
        draw_snapshots(args, &ens, &dir, &stem)?;
    }
    Ok(())
}

/// `--snapshots`: one PNG per stored time of the first realization of every
/// 2D point, `<stem>_snapshot_p<k>_t<time>.png` (see
/// [`snapshot_time_labels`]); what is not drawn is said on stderr.
fn draw_snapshots(
    args: &PlotArgs,
    ens: &crate::store::Ensemble,
    dir: &std::path::Path,
    stem: &str,
) -> Result<()> {
    if ens.points.iter().all(|p| p.snapshots.is_empty()) {
        errln!(
            "note: --snapshots: {} stores no snapshots (manifest key `snapshots`, explosions only)",
            args.file.display()
        );
        return Ok(());
    }
    let (mut not_drawn, mut dims) = (0, BTreeSet::new());
    for (k, p) in ens.points.iter().enumerate() {
        // The first realization of each point: one picture per stored time.
        let Some(seed) = p.snapshots.first().map(|s| s.seed) else {
            continue;
        };
        let first: Vec<_> = p.snapshots.iter().filter(|s| s.seed == seed).collect();
        let times: Vec<f64> = first.iter().map(|s| s.time).collect();
        let labels = snapshot_time_labels(&times);
        for (snap, label) in first.into_iter().zip(labels) {
            if snap.dim != 2 {
                not_drawn += 1;
                dims.insert(snap.dim);
                continue;
            }
            let side = p.param_f64("L").unwrap_or(1.0);
            let (lo, hi) = if args.snapshot_zoom {
                snapshot_window(side, &snap.positions, &snap.active)
            } else {
                (0.0, side)
            };
            let inside = |v: f64| (lo..=hi).contains(&v);
            // Markers about as large as particles at the scale drawn.
            let scale = (300.0 / (hi - lo)).clamp(0.2, 1.0);
            let (mut rx, mut ry, mut mx, mut my) = (vec![], vec![], vec![], vec![]);
            for (i, a) in snap.active.iter().enumerate() {
                let (x, y) = (snap.positions[2 * i], snap.positions[2 * i + 1]);
                if !(inside(x) && inside(y)) {
                    continue;
                }
                if *a {
                    mx.push(x);
                    my.push(y);
                } else {
                    rx.push(x);
                    ry.push(y);
                }
            }
            let fig = Figure::new(format!(
                "{}, point {k}, seed {seed}: t = {:.4}",
                ens.name, snap.time
            ))
            .x_label("x")
            .y_label("y")
            .x_range(lo, hi)
            .y_range(lo, hi)
            .size(900, 700)
            .curve(
                Curve::new(format!("resting ({})", rx.len()), rx, ry)
                    .markers_only()
                    .marker_scale(scale),
            )
            .curve(
                Curve::new(format!("moving ({})", mx.len()), mx, my)
                    .markers_only()
                    .marker_scale(scale),
            );
            let path = dir.join(format!("{stem}_snapshot_p{k}_t{label}.png"));
            fig.save_png(&path)?;
            outln!("{}", path.display())?;
        }
    }
    if not_drawn > 0 {
        let dims: Vec<String> = dims.iter().map(|d| format!("{d}D")).collect();
        errln!(
            "note: {not_drawn} snapshot{} of {} points {} not drawn (only 2D ones are); \
             they are stored in {} under /points/<id>/snapshots/seed_<s>/<kkkk>/ \
             (attribute time, datasets positions [n, D] and active [n]), \
             which `sweep export` does not include",
            if not_drawn == 1 { "" } else { "s" },
            dims.join("/"),
            if not_drawn == 1 { "is" } else { "are" },
            args.file.display()
        );
    }
    Ok(())
}

/// File-name labels of the times of one realization's snapshots: three
/// significant digits (`0.0120`, `0.218`, `4.00`; whole numbers from 100 on,
/// `1858`, `10000`), more where three would give two snapshots the same
/// label, and the index appended if even 17 do not tell them apart.
pub fn snapshot_time_labels(times: &[f64]) -> Vec<String> {
    for digits in 3..=17 {
        let labels: Vec<String> = times.iter().map(|&t| significant(t, digits)).collect();
        if labels.iter().collect::<BTreeSet<_>>().len() == labels.len() {
            return labels;
        }
    }
    times
        .iter()
        .enumerate()
        .map(|(k, &t)| format!("{}_{k}", significant(t, 3)))
        .collect()
}

/// `t` with `digits` significant digits in fixed notation (no exponent:
/// names that read as times).
fn significant(t: f64, digits: i32) -> String {
    if t == 0.0 || !t.is_finite() {
        return format!("{t}");
    }
    let decimals = (digits - 1 - t.abs().log10().floor() as i32).clamp(0, 40) as usize;
    format!("{t:.decimals$}")
}

/// The square `[lo, hi]^2` around the box centre (the impulse point) that
/// holds every moving particle with a margin of a quarter of their extent
/// (at least 5 diameters across), clipped to the box.
pub fn snapshot_window(side: f64, positions: &[f64], active: &[bool]) -> (f64, f64) {
    let c = 0.5 * side;
    let extent = active
        .iter()
        .enumerate()
        .filter(|(_, a)| **a)
        .map(|(i, _)| {
            (positions[2 * i] - c)
                .abs()
                .max((positions[2 * i + 1] - c).abs())
        })
        .fold(5.0, f64::max);
    let half = (1.25 * extent).min(c);
    (c - half, c + half)
}

/// A parameter value for a legend: numbers in at most 4 significant digits.
fn short(v: &serde_json::Value) -> String {
    match v.as_f64() {
        Some(x) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{x:.0}"),
        // Small values (delta = 1e-5) in exponent form, not rounded to 0.
        Some(x) if x.abs() < 1e-3 => {
            let m = format!("{x:.3e}");
            let (mant, exp) = m.split_once('e').unwrap_or((&m, "0"));
            let mant = mant.trim_end_matches('0').trim_end_matches('.');
            format!("{mant}e{exp}")
        }
        Some(x) => format!("{}", (x * 1e4).round() / 1e4),
        None => v.to_string().replace('"', ""),
    }
}

#[cfg(test)]
mod tests {
    use super::{point_labels, snapshot_window};
    use crate::store::PointData;

    fn point(params: &[(&str, f64)]) -> PointData {
        let params = params
            .iter()
            .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
            .collect();
        PointData::new("p".into(), params, "{}".into(), 10, String::new())
    }

    #[test]
    fn ensemble_stems_keep_dots_of_the_name() {
        let s = |p: &str| super::ensemble_stem(std::path::Path::new(p));
        assert_eq!(s("out/fc.r0.9.h5").as_deref(), Some("fc.r0.9"));
        assert_eq!(s("res.HDF5").as_deref(), Some("res"));
        assert_eq!(s("a/fc.r0.9").as_deref(), Some("fc.r0.9"));
        assert_eq!(s(".h5").as_deref(), Some(".h5"));
        assert_eq!(s("/"), None);
    }

    /// `t{:.0}` named the snapshots at t = 0.012, 0.051 and 0.218 all
    /// `..._t0.png`: two of the three were lost.
    #[test]
    fn snapshot_labels_tell_every_time_apart() {
        let l = |t: &[f64]| super::snapshot_time_labels(t);
        assert_eq!(
            l(&[0.012, 0.0512, 0.2181, 0.93, 4.0]),
            ["0.0120", "0.0512", "0.218", "0.930", "4.00"]
        );
        // The names of the campaigns' snapshots stay what they were.
        assert_eq!(l(&[1858.4, 10000.0, 100000.0]), ["1858", "10000", "100000"]);
        // Close times get more digits, equal ones their index.
        assert_eq!(l(&[1.001, 1.002]), ["1.001", "1.002"]);
        assert_eq!(l(&[2.0, 2.0]), ["2.00_0", "2.00_1"]);
        assert_eq!(l(&[0.0, 1e-7]), ["0", "0.000000100"]);
    }

    #[test]
    fn short_numbers_keep_small_values() {
        let s = |x: f64| super::short(&serde_json::json!(x));
        assert_eq!(s(1e-5), "1e-5");
        assert_eq!(s(2.5e-4), "2.5e-4");
        assert_eq!(s(0.0001), "1e-4");
        assert_eq!(s(0.003), "0.003");
        assert_eq!(s(0.25), "0.25");
        assert_eq!(s(1.0 / 3.0), "0.3333");
        assert_eq!(s(400.0), "400");
    }

    #[test]
    fn labels_name_keys_only_some_points_have() {
        let pts = [
            point(&[("L", 400.0), ("v0", 1.0)]),
            point(&[("L", 400.0), ("v0", 1.0), ("kappa", 0.25)]),
            point(&[("L", 400.0), ("v0", 2.0), ("kappa", 0.25)]),
        ];
        assert_eq!(
            point_labels(&pts),
            [
                "kappa = none, v0 = 1",
                "kappa = 0.25, v0 = 1",
                "kappa = 0.25, v0 = 2"
            ]
        );
    }

    #[test]
    fn snapshot_window_frames_the_moving_particles() {
        // Box 100, centre 50; moving particles reach 20 from the centre.
        let pos = [50.0, 50.0, 70.0, 55.0, 45.0, 35.0, 1.0, 1.0];
        let active = [true, true, true, false];
        assert_eq!(snapshot_window(100.0, &pos, &active), (25.0, 75.0));
        // Nothing moving: a small square; a disturbance as large as the box: the box.
        assert_eq!(snapshot_window(100.0, &pos, &[false; 4]), (43.75, 56.25));
        let wide = [50.0, 50.0, 99.0, 50.0];
        assert_eq!(snapshot_window(100.0, &wide, &[true, true]), (0.0, 100.0));
    }
}
