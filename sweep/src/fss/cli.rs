//! The `sweep collapse` subcommand: read ensemble files, group the points
//! into series of sizes, analyse each group, draw the raw and collapsed
//! curves, and print a short table (or JSON with `--json`).
//!
//! JSON output: one object per group with at least `theta`, `theta_err`,
//! `z`, `z_err`, `quality`, `n_bootstrap` (see [`CollapseResult`] for the
//! rest), plus `group`, `observable`, `files`, `plots`, `skipped`. With one
//! group the object is printed alone, with several a JSON array of them.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde::Serialize;

use super::bootstrap::{analyse, AnalysisOptions, CollapseResult};
use super::data::{check_param_names, group_series, Group, SizeParam, SizeSeries};
use super::fit::{log_curves, profile_z, CollapseOptions, Optimum};
use super::quality::XWindow;
use super::reader::read_files_sized;
use crate::plot::{Curve, Figure};
use crate::{out, outln};

/// Arguments of `sweep collapse`.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct CollapseArgs {
    /// Ensemble HDF5 files (layout: /points/<id>/{time, <obs>/mean, <obs>/stderr, <obs>/realizations}).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Observable to collapse (a group name under each point).
    #[arg(long, default_value = "T")]
    pub observable: String,
    /// The parameter that plays the system size, `PARAM` or `PARAM^EXP`:
    /// `L` (default), or e.g. `lambda^-1` to collapse R(t, lambda) =
    /// lambda^(z theta) f(t lambda^z). Points where it is <= 0 are skipped.
    #[arg(long, default_value = "L", value_parser = SizeParam::parse, allow_hyphen_values = true)]
    pub size: SizeParam,
    /// Leave out the sizes below this value of the size parameter (to see
    /// whether the exponents drift as the smallest sizes go).
    #[arg(long, allow_negative_numbers = true)]
    pub min_size: Option<f64>,
    /// Leave out the sizes above this value of the size parameter.
    #[arg(long, allow_negative_numbers = true)]
    pub max_size: Option<f64>,
    /// Ignore samples before this time.
    #[arg(long, allow_negative_numbers = true)]
    pub t_min: Option<f64>,
    /// Ignore samples after this time.
    #[arg(long, allow_negative_numbers = true)]
    pub t_max: Option<f64>,
    /// Lower end of the window of x = t / L^z in which the collapse is measured.
    /// The points are selected at the fitted z (self-consistently), so that a
    /// small z cannot map the window onto the early, L-independent regime.
    #[arg(long, allow_negative_numbers = true)]
    pub x_min: Option<f64>,
    /// Upper end of the x window.
    #[arg(long, allow_negative_numbers = true)]
    pub x_max: Option<f64>,
    /// Hold theta at this value and fit z only.
    #[arg(long, allow_negative_numbers = true)]
    pub fix_theta: Option<f64>,
    /// Hold z at this value and fit theta only.
    #[arg(long, allow_negative_numbers = true)]
    pub fix_z: Option<f64>,
    /// Collapse each combination of these parameters separately (comma-separated keys;
    /// a key that no point has is refused).
    #[arg(long, value_delimiter = ',')]
    pub group_by: Vec<String>,
    /// Parameters whose differences between sizes are acceptable (comma-separated keys;
    /// a key that no point has is refused).
    #[arg(long, value_delimiter = ',')]
    pub ignore: Vec<String>,
    /// Upper end in x of the direct power-law fit OBS ~ t^-theta of the observable (default: lowest quarter of the x range, in ln x).
    #[arg(long, allow_negative_numbers = true)]
    pub pl_x_max: Option<f64>,
    /// Lower end in x of the late-time fit f ~ x^-eta (default: highest quarter of the x range).
    #[arg(long, allow_negative_numbers = true)]
    pub late_x_min: Option<f64>,
    /// Search range of theta, `LO,HI`.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [-3.0, 5.0])]
    pub theta_range: Vec<f64>,
    /// Search range of z, `LO,HI`.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [0.1, 6.0])]
    pub z_range: Vec<f64>,
    /// Print JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Directory for the plots (default: next to the first input file).
    #[arg(long)]
    pub plot_dir: Option<PathBuf>,
    /// Do not draw plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Bootstrap replicates over realizations (0: no error bars).
    #[arg(long, default_value_t = 200, allow_negative_numbers = true,
          value_parser = crate::args::at_least::<usize>(0, "bootstrap replicates; 0: no error bars"))]
    pub n_bootstrap: usize,
    /// Seed of the bootstrap generator.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true,
          value_parser = crate::args::at_least::<u64>(0, "a seed"))]
    pub seed: u64,
}

impl CollapseArgs {
    /// Defaults for everything but the files.
    pub fn new(files: Vec<PathBuf>) -> Self {
        CollapseArgs {
            files,
            observable: "T".into(),
            size: SizeParam::default(),
            min_size: None,
            max_size: None,
            t_min: None,
            t_max: None,
            x_min: None,
            x_max: None,
            fix_theta: None,
            fix_z: None,
            group_by: vec![],
            ignore: vec![],
            pl_x_max: None,
            late_x_min: None,
            theta_range: vec![-3.0, 5.0],
            z_range: vec![0.1, 6.0],
            json: false,
            plot_dir: None,
            no_plots: false,
            n_bootstrap: 200,
            seed: 1,
        }
    }

    /// Check the numbers and turn them into analysis options.
    pub fn options(&self) -> anyhow::Result<AnalysisOptions> {
        let pos = |name: &str, v: Option<f64>| -> anyhow::Result<()> {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    bail!("--{name} = {v} must be a positive number");
                }
            }
            Ok(())
        };
        for (n, v) in [
            ("min-size", self.min_size),
            ("max-size", self.max_size),
            ("t-min", self.t_min),
            ("t-max", self.t_max),
            ("x-min", self.x_min),
            ("x-max", self.x_max),
            ("fix-z", self.fix_z),
            ("pl-x-max", self.pl_x_max),
            ("late-x-min", self.late_x_min),
        ] {
            pos(n, v)?;
        }
        if let Some(t) = self.fix_theta {
            if !t.is_finite() {
                bail!("--fix-theta = {t} must be a finite number");
            }
        }
        if let (Some(a), Some(b)) = (self.t_min, self.t_max) {
            if a >= b {
                bail!("--t-min = {a} must be below --t-max = {b}");
            }
        }
        if let (Some(a), Some(b)) = (self.min_size, self.max_size) {
            if a > b {
                bail!("--min-size = {a} must not be above --max-size = {b}");
            }
        }
        if let (Some(a), Some(b)) = (self.x_min, self.x_max) {
            if a >= b {
                bail!("--x-min = {a} must be below --x-max = {b}");
            }
        }
        let range = |name: &str, v: &[f64]| -> anyhow::Result<(f64, f64)> {
            match v {
                [a, b] if a.is_finite() && b.is_finite() && a < b => Ok((*a, *b)),
                _ => bail!("--{name} needs two increasing numbers LO,HI, got {v:?}"),
            }
        };
        let theta_range = range("theta-range", &self.theta_range)?;
        let z_range = range("z-range", &self.z_range)?;
        if z_range.0 <= 0.0 {
            bail!("--z-range must be positive, got {z_range:?}");
        }
        Ok(AnalysisOptions {
            collapse: CollapseOptions {
                t_min: self.t_min,
                t_max: self.t_max,
                window: XWindow {
                    x_min: self.x_min,
                    x_max: self.x_max,
                },
                fix_theta: self.fix_theta,
                fix_z: self.fix_z,
                theta_range,
                z_range,
                window_z: None,
            },
            pl_x_max: self.pl_x_max,
            late_x_min: self.late_x_min,
            n_bootstrap: self.n_bootstrap,
            seed: self.seed,
            window_variants: true,
        })
    }
}

/// The outcome for one group.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupReport {
    /// Values of the `--group-by` keys.
    pub group: BTreeMap<String, String>,
    /// Parameters shared by all sizes of the group.
    pub params: BTreeMap<String, String>,
    pub observable: String,
    /// What played the system size (`L`, `lambda^-1`, ...).
    pub size: String,
    pub files: Vec<PathBuf>,
    #[serde(flatten)]
    pub result: CollapseResult,
    /// SVG and PNG files written.
    pub plots: Vec<PathBuf>,
    /// Points without the observable.
    pub skipped: Vec<String>,
}

/// Run the analysis and write the plots; nothing is printed.
pub fn execute(args: &CollapseArgs) -> anyhow::Result<Vec<GroupReport>> {
    let opts = args.options()?;
    let (series, mut skipped) = read_files_sized(&args.files, &args.observable, &args.size)?;
    let series = sizes_chosen(args, series, &mut skipped)?;
    if series.is_empty() {
        let files = args
            .files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ");
        if skipped.is_empty() {
            bail!(
                "no point in {files} has the observable {:?}",
                args.observable
            );
        }
        // Found by a review: with every point skipped (lambda = 0 under
        // `--size lambda^-1`) this said "no point has the observable R".
        bail!(
            "no point in {files} can be collapsed: every point with {:?} was skipped [size parameter: {}]: {}",
            args.observable,
            args.size.key,
            skipped.join("; ")
        );
    }
    check_param_names(&series, "--group-by", &args.group_by)?;
    check_param_names(&series, "--ignore", &args.ignore)?;
    // The size parameter differs between sizes by construction.
    let mut ignore = args.ignore.clone();
    ignore.push(args.size.key.clone());
    let groups = group_series(series, &args.group_by, &ignore).map_err(|e| {
        // Name the size parameter, and the points that did not count.
        let mut msg = format!("{e} [size parameter: {}]", args.size.key);
        if !skipped.is_empty() {
            msg.push_str(&format!("; skipped: {}", skipped.join("; ")));
        }
        anyhow::anyhow!(msg)
    })?;
    let mut out = Vec::new();
    for g in &groups {
        let result =
            analyse(&g.series, &opts).with_context(|| format!("collapsing {}", g.describe()))?;
        let mut plots = Vec::new();
        if !args.no_plots {
            let base = plot_base(args, g);
            let raw = plot_raw(
                &g.series,
                &args.size,
                &args.observable,
                &result,
                &title(g),
                &with_suffix(&base, "raw"),
            )?;
            let col = plot_collapse(
                &g.series,
                &args.size,
                &args.observable,
                &result,
                &title(g),
                &with_suffix(&base, "collapse"),
            )?;
            plots.extend(raw);
            plots.extend(col);
            if !result.fixed_z {
                let base = with_suffix(&base, "quality");
                plots.extend(plot_quality_profile(
                    &g.series,
                    &opts,
                    &result,
                    &title(g),
                    &base,
                )?);
            }
        }
        out.push(GroupReport {
            group: g.key.clone(),
            params: g.common_params(),
            observable: args.observable.clone(),
            size: args.size.symbol(),
            files: args.files.clone(),
            result,
            plots,
            skipped: skipped.clone(),
        });
    }
    Ok(out)
}

/// `sweep collapse`: [`execute`], then print the table or the JSON on stdout.
pub fn run(args: &CollapseArgs) -> anyhow::Result<()> {
    for f in &args.files {
        crate::status::warn_if_stale(f);
    }
    let reports = execute(args)?;
    if args.json {
        outln!("{}", render_json(&reports)?)?;
    } else {
        out!("{}", render_text(&reports))?;
    }
    Ok(())
}

/// JSON text: one object, or an array with several groups.
pub fn render_json(reports: &[GroupReport]) -> anyhow::Result<String> {
    Ok(if reports.len() == 1 {
        serde_json::to_string_pretty(&reports[0])?
    } else {
        serde_json::to_string_pretty(reports)?
    })
}

/// `value ± error` with the error to two significant digits.
pub fn fmt_err(v: f64, e: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    if !(e.is_finite() && e > 0.0) {
        return format!("{v:.4}");
    }
    // Replicates pinned at one value (z at the edge of its range): a
    // round-off spread printed "0.1000000000 ± 0.0000000000".
    if e <= 1e-9 * v.abs() {
        return format!("{v:.4} ± 0");
    }
    let d = (1 - e.log10().floor() as i64).clamp(0, 10) as usize;
    format!("{v:.d$} ± {e:.d$}")
}

fn fmt_x(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

/// The mark of an exponent found at the edge of its search range.
fn edge(at_edge: bool) -> String {
    if at_edge {
        "AT THE EDGE of the search range: not a result (see warning)".into()
    } else {
        String::new()
    }
}

/// The short human-readable table.
pub fn render_text(reports: &[GroupReport]) -> String {
    let mut s = String::new();
    for r in reports {
        let c = &r.result;
        let group = if r.group.is_empty() {
            String::new()
        } else {
            format!(
                " [{}]",
                r.group
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let _ = writeln!(
            s,
            "collapse of {}{group}: {} = {} ({} seeds)",
            r.observable,
            r.size,
            c.sizes
                .iter()
                // Six significant digits: 1/0.03 prints as 33.3333.
                .map(|l| format!("{}", (l * 1e4).round() / 1e4))
                .collect::<Vec<_>>()
                .join(", "),
            c.n_seeds
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let boot = match c.bootstrap.as_str() {
            "none" => "no bootstrap".to_string(),
            k => format!(
                "bootstrap, {} resamples ({k}){}",
                c.n_bootstrap,
                if c.n_bootstrap_failed > 0 {
                    format!(", {} failed", c.n_bootstrap_failed)
                } else {
                    String::new()
                }
            ),
        };
        let rows: Vec<(String, String, String)> = vec![
            (
                "theta".into(),
                if c.fixed_theta {
                    format!("{} (fixed)", c.theta)
                } else {
                    fmt_err(c.theta, c.theta_err)
                },
                if c.theta_at_edge {
                    format!("{boot}; {}", edge(true))
                } else {
                    boot.clone()
                },
            ),
            (
                "z".into(),
                if c.fixed_z {
                    format!("{} (fixed)", c.z)
                } else {
                    fmt_err(c.z, c.z_err)
                },
                edge(c.z_at_edge),
            ),
            (
                "quality S".into(),
                format!("{:.3}", c.quality),
                format!(
                    "about 1 = within errors (exact scaling gave 0.2-3); {} pairs, x in [{}, {}]",
                    c.n_pairs,
                    fmt_x(c.x_window.0),
                    fmt_x(c.x_window.1)
                ),
            ),
            (
                "times used".into(),
                // Said (it was not: only x ranges were printed).
                super::quality::time_window_text(c.t_window.0, c.t_window.1),
                // The size parameter named (it said L for `--size lambda^-1` too).
                format!("--t-min / --t-max; x = t / {}^z", size_power(&r.size)),
            ),
            (
                "theta, direct fit".into(),
                fmt_err(c.theta_direct, c.theta_direct_err),
                // Of the observable collapsed (it said `T ~` of R too).
                format!(
                    "{} ~ t^-theta, x in [{}, {}]",
                    r.observable,
                    fmt_x(c.direct_x_range.0),
                    fmt_x(c.direct_x_range.1)
                ),
            ),
            (
                "eta, late time".into(),
                fmt_err(c.eta, c.eta_err),
                format!(
                    "f ~ x^-eta, x in [{}, {}]",
                    fmt_x(c.late_x_range.0),
                    fmt_x(c.late_x_range.1)
                ),
            ),
            (
                "window sensitivity".into(),
                format!(
                    "Δθ {:.3}, Δz {:.3}",
                    c.theta_window_spread, c.z_window_spread
                ),
                format!(
                    "max change over: {}",
                    c.window_variants
                        .iter()
                        .map(|v| v.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ),
        ];
        for (a, b, n) in rows {
            let _ = writeln!(s, "  {a:<20} {b:<22} {n}");
        }
        for p in r
            .plots
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
        {
            let _ = writeln!(s, "  plot                 {}", p.display());
        }
        for w in &c.warnings {
            let _ = writeln!(s, "  warning              {w}");
        }
        if !r.skipped.is_empty() {
            let _ = writeln!(s, "  skipped              {}", r.skipped.join("; "));
        }
    }
    s
}

fn title(g: &Group) -> String {
    let p = g.common_params();
    let mut parts: Vec<String> = Vec::new();
    for k in ["scene", "dim", "phi", "r0", "r", "beta", "delta"] {
        if let Some(v) = p.get(k) {
            let name = match k {
                "phi" => "φ",
                "beta" => "β",
                "delta" => "δ",
                other => other,
            };
            parts.push(if k == "scene" {
                v.clone()
            } else {
                format!("{name} = {v}")
            });
        }
    }
    for (k, v) in &g.key {
        if !["scene", "dim", "phi", "r0", "r", "beta", "delta"].contains(&k.as_str()) {
            parts.push(format!("{k} = {v}"));
        }
    }
    parts.join(", ")
}

/// The series whose size is within `--min-size` / `--max-size`; the others
/// are listed in `skipped`. Refuses a range that leaves no size.
fn sizes_chosen(
    args: &CollapseArgs,
    series: Vec<SizeSeries>,
    skipped: &mut Vec<String>,
) -> anyhow::Result<Vec<SizeSeries>> {
    let (lo, hi) = (args.min_size, args.max_size);
    if lo.is_none() && hi.is_none() {
        return Ok(series);
    }
    let (kept, left): (Vec<_>, Vec<_>) = series
        .into_iter()
        .partition(|s| lo.is_none_or(|a| s.l >= a) && hi.is_none_or(|b| s.l <= b));
    let key = args.size.symbol();
    if kept.is_empty() && !left.is_empty() {
        let mut sizes: Vec<f64> = left.iter().map(|s| s.l).collect();
        sizes.sort_by(f64::total_cmp);
        sizes.dedup();
        let all: Vec<String> = sizes.iter().map(|l| l.to_string()).collect();
        let given: Vec<String> = [("--min-size", lo), ("--max-size", hi)]
            .iter()
            .filter_map(|(name, v)| v.map(|v| format!("{name} {v}")))
            .collect();
        bail!(
            "{} leaves no size to collapse: the points have {key} = {}",
            given.join(" and "),
            all.join(", ")
        );
    }
    for s in &left {
        let bound = match lo {
            Some(a) if s.l < a => format!("below --min-size {a}"),
            _ => format!("above --max-size {}", hi.unwrap_or_default()),
        };
        skipped.push(format!("{} ({key} = {}, {bound})", s.source, s.l));
    }
    Ok(kept)
}

fn plot_base(args: &CollapseArgs, g: &Group) -> PathBuf {
    let first = &args.files[0];
    let dir = args
        .plot_dir
        .clone()
        .unwrap_or_else(|| first.parent().map(Path::to_path_buf).unwrap_or_default());
    let stem = crate::figures::ensemble_stem(first).unwrap_or_else(|| "collapse".into());
    let mut name = format!("{stem}_{}", args.observable);
    for (k, v) in &g.key {
        name.push('_');
        name.push_str(&format!("{k}={v}"));
    }
    // A chosen range of sizes does not write over the plots of all sizes.
    for (tag, bound) in [("min", args.min_size), ("max", args.max_size)] {
        if let Some(b) = bound {
            name.push_str(&format!("_{}{tag}={b}", args.size.key));
        }
    }
    let name: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=-".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect();
    dir.join(name)
}

fn with_suffix(base: &Path, suffix: &str) -> PathBuf {
    let mut s = base.as_os_str().to_os_string();
    s.push(format!("_{suffix}"));
    PathBuf::from(s)
}

/// Parenthesis notation for the legend: 0.998(12).
fn short_err(v: f64, e: f64) -> String {
    if !(e.is_finite() && e > 0.0) {
        return format!("{v:.3}");
    }
    let d = (1 - e.log10().floor() as i64).clamp(0, 8) as usize;
    let digits = (e * 10f64.powi(d as i32)).round() as i64;
    format!("{v:.d$}({digits})")
}

/// Raw curves of every size with the direct power-law fit.
pub fn plot_raw(
    series: &[SizeSeries],
    size: &SizeParam,
    observable: &str,
    r: &CollapseResult,
    title: &str,
    base: &Path,
) -> Result<[PathBuf; 2], super::FssError> {
    let mut f = Figure::new(title)
        .x_label("t")
        .y_label(format!("{observable}(t)"))
        .log_x()
        .log_y();
    for s in series {
        f = f.curve(
            Curve::new(size.label(s.l), s.time.clone(), s.mean.clone()).err(s.stderr.clone()),
        );
    }
    if r.theta_direct.is_finite() {
        f = f.power_law(
            format!(
                "∝ t⁻ᶿ, θ = {} (direct fit)",
                short_err(r.theta_direct, r.theta_direct_err)
            ),
            r.direct_prefactor,
            -r.theta_direct,
            r.direct_t_range,
        );
    }
    Ok(f.save(base)?)
}

/// `L`, or `(lambda^-1)` for a size parameter with an exponent, to be
/// raised to a power in a formula.
fn size_power(size: &str) -> String {
    if size.contains('^') {
        format!("({size})")
    } else {
        size.to_string()
    }
}

/// Collapsed curves y = L^{z theta} T versus x = t / L^z, with the fitted
/// power laws of both regimes.
pub fn plot_collapse(
    series: &[SizeSeries],
    size: &SizeParam,
    observable: &str,
    r: &CollapseResult,
    title: &str,
    base: &Path,
) -> Result<[PathBuf; 2], super::FssError> {
    let (theta, z) = (r.theta, r.z);
    let mut f = Figure::new(title)
        .x_label(format!(
            "t / ({})ᶻ,   z = {}",
            size.symbol(),
            short_err(z, r.z_err)
        ))
        .y_label(format!(
            "({})ᶻᶿ {observable},   θ = {}",
            size.symbol(),
            short_err(theta, r.theta_err)
        ))
        .log_x()
        .log_y();
    for s in series {
        let lz = s.l.powf(z);
        let ly = s.l.powf(z * theta);
        let x = s.time.iter().map(|t| t / lz).collect();
        let y = s.mean.iter().map(|v| v * ly).collect();
        let e = s.stderr.iter().map(|v| v * ly).collect();
        f = f.curve(Curve::new(size.label(s.l), x, y).err(e));
    }
    if r.direct_prefactor.is_finite() {
        f = f.power_law(
            format!("∝ x⁻ᶿ, θ = {} (collapse)", short_err(theta, r.theta_err)),
            r.direct_prefactor,
            -theta,
            r.direct_x_range,
        );
    }
    if r.eta.is_finite() {
        f = f.power_law(
            // No superscript eta exists in Unicode: the caret showed as text.
            format!("slope −η at x ≫ 1, η = {}", short_err(r.eta, r.eta_err)),
            r.late_prefactor,
            -r.eta,
            r.late_x_range,
        );
    }
    Ok(f.save(base)?)
}

/// The quality S along z (theta re-minimised at each z) around the optimum,
/// on a log scale, with the optimum marked: a sharp, unique minimum is what
/// a trustworthy collapse looks like.
pub fn plot_quality_profile(
    series: &[SizeSeries],
    opts: &AnalysisOptions,
    r: &CollapseResult,
    title: &str,
    base: &Path,
) -> Result<[PathBuf; 2], super::FssError> {
    let c = &opts.collapse;
    let curves = log_curves(series, c);
    let opt = Optimum {
        theta: r.theta,
        z: r.z,
        quality: r.quality,
        n_pairs: r.n_pairs,
        window_z: r.window_z,
    };
    let (lo, hi) = ((r.z / 2.0).max(c.z_range.0), (r.z * 2.0).min(c.z_range.1));
    let n = 81;
    // Walk outwards from the optimum so each refinement starts close by.
    let zs_up: Vec<f64> = (0..=n / 2)
        .map(|k| r.z * (hi / r.z).powf(k as f64 / (n / 2) as f64))
        .collect();
    let zs_down: Vec<f64> = (1..=n / 2)
        .map(|k| r.z * (lo / r.z).powf(k as f64 / (n / 2) as f64))
        .collect();
    let mut prof = profile_z(&curves, c, &opt, &zs_down);
    prof.reverse();
    prof.extend(profile_z(&curves, c, &opt, &zs_up));
    let z: Vec<f64> = prof.iter().map(|p| p.0).collect();
    let s: Vec<f64> = prof.iter().map(|p| p.2).collect();
    let s_max = s.iter().cloned().fold(r.quality, f64::max);
    let label = if c.fix_theta.is_some() {
        "S(z), θ fixed"
    } else {
        "S(z), θ re-fitted at each z"
    };
    let f = Figure::new(title)
        .x_label("z")
        .y_label("collapse quality S")
        .log_y()
        .curve(Curve::new(label, z, s).line_only())
        .curve(
            Curve::new(
                format!("optimum z = {}", short_err(r.z, r.z_err)),
                vec![r.z, r.z],
                vec![r.quality, s_max],
            )
            .line_only(),
        );
    Ok(f.save(base)?)
}

#[cfg(test)]
mod tests {
    use super::fmt_err;

    /// Replicates pinned at the edge of the search range spread by
    /// round-off only: found printed as "0.1000000000 ± 0.0000000000".
    #[test]
    fn a_round_off_error_is_printed_as_zero() {
        assert_eq!(fmt_err(0.1, 1.4e-17), "0.1000 ± 0");
        assert_eq!(fmt_err(4.25, 0.97), "4.25 ± 0.97");
        assert_eq!(fmt_err(1.2889, 0.0098), "1.2889 ± 0.0098");
        assert_eq!(fmt_err(1.0, 0.0), "1.0000");
    }
}
