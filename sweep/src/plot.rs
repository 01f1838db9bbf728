//! Publication figures: several curves with shaded error bands, optional
//! fitted power laws drawn dashed, on linear or logarithmic axes, written
//! as SVG and PNG side by side.
//!
//! Everything is laid out here (ticks, labels, legend), on top of the
//! `plotters` drawing primitives, so the result does not depend on system
//! fonts: DejaVu Sans is embedded (`sweep/assets/`, Bitstream Vera licence)
//! and registered with `plotters` on first use.
//!
//! ```no_run
//! use sweep::plot::{Curve, Figure};
//! let t: Vec<f64> = (0..50).map(|i| 10f64.powf(i as f64 / 10.0)).collect();
//! let y: Vec<f64> = t.iter().map(|t| t.powf(-1.0)).collect();
//! let err: Vec<f64> = y.iter().map(|y| 0.05 * y).collect();
//! let [svg, png] = Figure::new("Free cooling")
//!     .x_label("t")
//!     .y_label("T(t)")
//!     .log_x()
//!     .log_y()
//!     .curve(Curve::new("L = 32", t.clone(), y).err(err))
//!     .power_law("t^-1", 1.0, -1.0, (1.0, 1e5))
//!     .save("/tmp/cooling")
//!     .unwrap();
//! ```
//!
//! Conventions: a power law is `y = prefactor * x^exponent` (so a decay has
//! a negative exponent). On a logarithmic axis points with a non-positive
//! (or non-finite) coordinate are dropped, without a word here: callers
//! say so (`sweep plot` names the curves, see [`crate::figures`]). The
//! lower edge of an error band that would go below zero is clamped to the
//! bottom of the axis. A log axis spanning less than one digit step
//! (11.6..17) is labelled in linear steps (12, 13, ...). The legend
//! goes in the inside corner that covers no data; if every corner would
//! cover data it moves outside, to the right of the axes.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// Embedded font (DejaVu Sans 2.37; licence in `sweep/assets/DejaVuSans-LICENSE.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// Family name the embedded font is registered under.
const FONT: &str = "sans-serif";
static FONT_INIT: Once = Once::new();

fn register_font() {
    FONT_INIT.call_once(|| {
        // The bytes are a valid TTF shipped with the crate; a failure here
        // would be caught by every plot test.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES);
    });
}

/// Okabe-Ito palette (colour-blind safe), reordered so that the first
/// colours are the most distinct on white; yellow is last.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (0, 0, 0),       // black
    (240, 228, 66),  // yellow
];

/// Colour number `i` of the palette (cycles).
pub fn palette(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    #[error("figure {0:?} has nothing to draw: no curve has a point that fits the axes (a log axis drops values <= 0)")]
    Empty(String),
    #[error("curve {label:?}: x has {nx} values but {what} has {n}")]
    Length {
        label: String,
        nx: usize,
        what: &'static str,
        n: usize,
    },
    #[error("cannot create directory {path}: {source}")]
    Dir {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("drawing {path}: {message}")]
    Draw { path: PathBuf, message: String },
}

/// One data series: y(x) with an optional symmetric error (drawn as a
/// shaded band y ± err).
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Standard error of y at each x (same length as x), if any.
    pub err: Option<Vec<f64>>,
    /// Connect the points with a line (default true).
    pub line: bool,
    /// Draw a marker at each point (default true). Curves with a line thin
    /// dense markers out along the path; markers-only curves (scatter
    /// plots) draw every point.
    pub markers: bool,
    /// Marker size relative to the default (default 1; small for dense scatter plots).
    pub marker_scale: f64,
}

impl Default for Curve {
    /// An empty curve with line and markers, so that
    /// `Curve { label, x, y, err, ..Default::default() }` works.
    fn default() -> Self {
        Curve::new("", Vec::new(), Vec::new())
    }
}

impl Curve {
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Curve {
            label: label.into(),
            x,
            y,
            err: None,
            line: true,
            markers: true,
            marker_scale: 1.0,
        }
    }
    /// Markers `f` times the default size.
    pub fn marker_scale(mut self, f: f64) -> Self {
        self.marker_scale = f;
        self
    }
    /// Attach standard errors (drawn as a shaded band).
    pub fn err(mut self, err: Vec<f64>) -> Self {
        self.err = Some(err);
        self
    }
    /// Points only, no connecting line.
    pub fn markers_only(mut self) -> Self {
        self.line = false;
        self.markers = true;
        self
    }
    /// Line only, no markers (for dense series).
    pub fn line_only(mut self) -> Self {
        self.line = true;
        self.markers = false;
        self
    }
}

/// A reference line `y = prefactor * x^exponent` drawn dashed over `x_range`.
#[derive(Clone, Debug, PartialEq)]
pub struct PowerLaw {
    pub label: String,
    pub prefactor: f64,
    pub exponent: f64,
    pub x_range: (f64, f64),
    /// Drawn in this palette colour (a fit, in its curve's), else grey.
    pub colour: Option<usize>,
}

/// A figure under construction; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    title: String,
    x_label: String,
    y_label: String,
    log_x: bool,
    log_y: bool,
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
    curves: Vec<Curve>,
    power_laws: Vec<PowerLaw>,
    /// Logical size in SVG pixels; the PNG is rendered at `png_scale` times this.
    size: (u32, u32),
    png_scale: f64,
}

impl Figure {
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            x_label: String::new(),
            y_label: String::new(),
            log_x: false,
            log_y: false,
            x_range: None,
            y_range: None,
            curves: Vec::new(),
            power_laws: Vec::new(),
            size: (800, 600),
            png_scale: 2.0,
        }
    }
    pub fn x_label(mut self, s: impl Into<String>) -> Self {
        self.x_label = s.into();
        self
    }
    pub fn y_label(mut self, s: impl Into<String>) -> Self {
        self.y_label = s.into();
        self
    }
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }
    /// Fix the x axis range (data outside is clipped). Default: fit the data.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
    /// Fix the y axis range (data outside is clipped). Default: fit the data.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
    pub fn curve(mut self, c: Curve) -> Self {
        self.curves.push(c);
        self
    }
    /// Add `y = prefactor * x^exponent` over `x_range`, dashed, with `label` in the legend.
    pub fn power_law(
        self,
        label: impl Into<String>,
        prefactor: f64,
        exponent: f64,
        x_range: (f64, f64),
    ) -> Self {
        self.law(label.into(), prefactor, exponent, x_range, None)
    }
    /// As [`Self::power_law`], drawn in palette colour `colour` (a fit to
    /// the curve of that colour).
    pub fn fitted_law(
        self,
        label: impl Into<String>,
        prefactor: f64,
        exponent: f64,
        x_range: (f64, f64),
        colour: usize,
    ) -> Self {
        self.law(label.into(), prefactor, exponent, x_range, Some(colour))
    }
    fn law(
        mut self,
        label: String,
        prefactor: f64,
        exponent: f64,
        x_range: (f64, f64),
        colour: Option<usize>,
    ) -> Self {
        self.power_laws.push(PowerLaw {
            label,
            prefactor,
            exponent,
            x_range,
            colour,
        });
        self
    }
    /// Logical (SVG) size in pixels; default 800 x 600.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }
    /// PNG resolution relative to the SVG size; default 2.
    pub fn png_scale(mut self, scale: f64) -> Self {
        self.png_scale = scale.max(0.25);
        self
    }

    /// Write `<path>.svg` and `<path>.png` (see [`figure_paths`]: a dot in
    /// the name is kept) and return their paths, SVG first. Creates the
    /// parent directory if needed.
    pub fn save(&self, path_without_ext: impl AsRef<Path>) -> Result<[PathBuf; 2], PlotError> {
        let base = path_without_ext.as_ref();
        if let Some(dir) = base.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| PlotError::Dir {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        let [svg, png] = figure_paths(base);
        let scene = self.prepare()?;
        {
            let root = SVGBackend::new(&svg, self.size).into_drawing_area();
            scene
                .render(&root, 1.0)
                .and_then(|_| root.present().map_err(|e| e.to_string()))
                .map_err(|message| PlotError::Draw {
                    path: svg.clone(),
                    message,
                })?;
        }
        self.render_png(&scene, &png)?;
        Ok([svg, png])
    }

    /// Only the PNG (for pictures with very many points, where an SVG would
    /// be unwieldy). `path` is the file name, extension included.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<PathBuf, PlotError> {
        let png = path.as_ref().to_path_buf();
        if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| PlotError::Dir {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        let scene = self.prepare()?;
        self.render_png(&scene, &png)?;
        Ok(png)
    }

    fn render_png(&self, scene: &Scene, png: &Path) -> Result<(), PlotError> {
        let s = self.png_scale;
        let dims = (
            (self.size.0 as f64 * s).round() as u32,
            (self.size.1 as f64 * s).round() as u32,
        );
        let root = BitMapBackend::new(png, dims).into_drawing_area();
        scene
            .render(&root, s)
            .and_then(|_| root.present().map_err(|e| e.to_string()))
            .map_err(|message| PlotError::Draw {
                path: png.to_path_buf(),
                message,
            })
    }

    /// The SVG document as a string (nothing written to disk).
    pub fn to_svg_string(&self) -> Result<String, PlotError> {
        let scene = self.prepare()?;
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, self.size).into_drawing_area();
            scene
                .render(&root, 1.0)
                .and_then(|_| root.present().map_err(|e| e.to_string()))
                .map_err(|message| PlotError::Draw {
                    path: PathBuf::from("<string>"),
                    message,
                })?;
        }
        Ok(buf)
    }

    fn tx(&self, v: f64) -> Option<f64> {
        transform(self.log_x, v)
    }
    fn ty(&self, v: f64) -> Option<f64> {
        transform(self.log_y, v)
    }

    /// Validate, transform to axis coordinates, choose ranges and ticks.
    fn prepare(&self) -> Result<Scene, PlotError> {
        register_font();
        let mut series = Vec::new();
        for (i, c) in self.curves.iter().enumerate() {
            if c.y.len() != c.x.len() {
                return Err(PlotError::Length {
                    label: c.label.clone(),
                    nx: c.x.len(),
                    what: "y",
                    n: c.y.len(),
                });
            }
            if let Some(e) = &c.err {
                if e.len() != c.x.len() {
                    return Err(PlotError::Length {
                        label: c.label.clone(),
                        nx: c.x.len(),
                        what: "err",
                        n: e.len(),
                    });
                }
            }
            let mut pts = Vec::with_capacity(c.x.len());
            for k in 0..c.x.len() {
                let p = match (self.tx(c.x[k]), self.ty(c.y[k])) {
                    (Some(x), Some(y)) => {
                        let band = c.err.as_ref().and_then(|e| {
                            let e = e[k].abs();
                            if !e.is_finite() {
                                return None;
                            }
                            let hi = self.ty(c.y[k] + e)?;
                            // None = below the axis (clamped when drawing).
                            let lo = self.ty(c.y[k] - e);
                            Some((lo, hi))
                        });
                        Some(Pt { x, y, band })
                    }
                    _ => None,
                };
                pts.push(p);
            }
            series.push(Series {
                label: c.label.clone(),
                color: palette(i),
                marker: i,
                line: c.line,
                markers: c.markers,
                marker_scale: c.marker_scale,
                pts,
            });
        }

        // Axis ranges from the data (bands included where they are defined).
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &series {
            for p in s.pts.iter().flatten() {
                xs.push(p.x);
                ys.push(p.y);
                if let Some((lo, hi)) = p.band {
                    ys.push(hi);
                    if let Some(lo) = lo {
                        // Do not stretch a log axis by decades for a band
                        // that nearly reaches zero.
                        ys.push(if self.log_y { lo.max(p.y - 1.0) } else { lo });
                    }
                }
            }
        }
        for pl in &self.power_laws {
            for x in [pl.x_range.0, pl.x_range.1] {
                if let (Some(tx), Some(ty)) =
                    (self.tx(x), self.ty(pl.prefactor * x.powf(pl.exponent)))
                {
                    xs.push(tx);
                    ys.push(ty);
                }
            }
        }
        if xs.is_empty() {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let xr = match self
            .x_range
            .and_then(|(a, b)| Some((self.tx(a)?, self.tx(b)?)))
        {
            Some(r) if r.1 > r.0 => r,
            _ => padded_range(&xs, self.log_x),
        };
        let yr = match self
            .y_range
            .and_then(|(a, b)| Some((self.ty(a)?, self.ty(b)?)))
        {
            Some(r) if r.1 > r.0 => r,
            _ => padded_range(&ys, self.log_y),
        };

        let mut lines = Vec::new();
        for (i, pl) in self.power_laws.iter().enumerate() {
            let (a, b) = (
                pl.x_range.0.min(pl.x_range.1),
                pl.x_range.0.max(pl.x_range.1),
            );
            let (ta, tb) = match (self.tx(a), self.tx(b)) {
                (Some(ta), Some(tb)) => (ta.max(xr.0), tb.min(xr.1)),
                _ => continue,
            };
            if tb <= ta {
                continue;
            }
            let n = if self.log_x == self.log_y { 2 } else { 200 };
            let mut pts = Vec::with_capacity(n);
            for k in 0..n {
                let tx = ta + (tb - ta) * k as f64 / (n - 1) as f64;
                let x = inverse(self.log_x, tx);
                pts.push(self.ty(pl.prefactor * x.powf(pl.exponent)).map(|y| (tx, y)));
            }
            lines.push(RefLine {
                label: pl.label.clone(),
                color: match pl.colour {
                    Some(c) => palette(c),
                    None if i == 0 => RGBColor(0, 0, 0),
                    None => RGBColor(90, 90, 90),
                },
                dash: [(10.0, 5.0), (4.0, 4.0), (12.0, 4.0)][i % 3],
                pts,
            });
        }

        Ok(Scene {
            title: self.title.clone(),
            x_label: self.x_label.clone(),
            y_label: self.y_label.clone(),
            x_ticks: ticks(xr, self.log_x),
            y_ticks: ticks(yr, self.log_y),
            xr,
            yr,
            series,
            lines,
        })
    }
}

fn transform(log: bool, v: f64) -> Option<f64> {
    if !v.is_finite() {
        return None;
    }
    if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

fn inverse(log: bool, t: f64) -> f64 {
    if log {
        10f64.powf(t)
    } else {
        t
    }
}

fn padded_range(v: &[f64], log: bool) -> (f64, f64) {
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let span = hi - lo;
    if span <= 0.0 || !span.is_finite() {
        let d = if log { 0.5 } else { (lo.abs() * 0.1).max(1.0) };
        return (lo - d, hi + d);
    }
    let pad = if log { 0.04 } else { 0.05 } * span;
    (lo - pad, hi + pad)
}

#[derive(Clone, Debug)]
struct Tick {
    /// Position in axis coordinates (log10 for a log axis).
    pos: f64,
    label: Option<String>,
}

const SUPERSCRIPTS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

fn superscript(k: i64) -> String {
    let mut s = String::new();
    if k < 0 {
        s.push('⁻');
    }
    for c in k.unsigned_abs().to_string().chars() {
        s.push(SUPERSCRIPTS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// A tick label for the value `m * 10^k` on a log axis.
fn log_label(m: u32, k: i64) -> String {
    if m == 1 {
        return format!("10{}", superscript(k));
    }
    if (-2..=3).contains(&k) {
        let v = m as f64 * 10f64.powi(k as i32);
        return trim_number(v, (-k).max(0) as usize);
    }
    format!("{m}×10{}", superscript(k))
}

fn trim_number(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    // A minus sign, not a hyphen.
    if s == "-0" {
        "0".into()
    } else {
        s.replacen('-', "−", 1)
    }
}

fn ticks((lo, hi): (f64, f64), log: bool) -> Vec<Tick> {
    if log {
        log_ticks(lo, hi)
    } else {
        lin_ticks(lo, hi)
    }
}

fn log_ticks(lo: f64, hi: f64) -> Vec<Tick> {
    let eps = 1e-9;
    let k0 = (lo - eps).ceil() as i64;
    let k1 = (hi + eps).floor() as i64;
    let n_dec = (k1 - k0 + 1).max(0);
    let mut out = Vec::new();
    let inside = |p: f64| p >= lo - eps && p <= hi + eps;
    if n_dec >= 2 {
        let step = ((n_dec as f64) / 9.0).ceil().max(1.0) as i64;
        let minor = hi - lo <= 7.5;
        for k in (k0 - 1)..=(k1 + 1) {
            let p = k as f64;
            if inside(p) {
                let labelled = (k - k0).rem_euclid(step) == 0;
                out.push(Tick {
                    pos: p,
                    label: labelled.then(|| log_label(1, k)),
                });
            }
            if minor {
                for m in 2..10u32 {
                    let q = p + (m as f64).log10();
                    if inside(q) {
                        out.push(Tick {
                            pos: q,
                            label: None,
                        });
                    }
                }
            }
        }
        return out;
    }
    // Less than two decades visible: label 1-2-5, else 1-2-3-5, else every
    // digit, in plain numbers (a lone "10⁰" among "0.3 0.5" reads badly).
    let count = |set: &[u32]| {
        ((k0 - 2)..=(k1 + 1))
            .flat_map(|k| set.iter().map(move |&m| k as f64 + (m as f64).log10()))
            .filter(|&q| inside(q))
            .count()
    };
    let labelled_set: Vec<u32> = [vec![1, 2, 5], vec![1, 2, 3, 5], (1..10).collect()]
        .into_iter()
        .find(|set| count(set) >= 3)
        .unwrap_or_else(|| (1..10).collect());
    for k in (k0 - 2)..=(k1 + 1) {
        for m in 1..10u32 {
            let q = k as f64 + (m as f64).log10();
            if inside(q) {
                out.push(Tick {
                    pos: q,
                    label: labelled_set.contains(&m).then(|| plain_log_label(m, k)),
                });
            }
        }
    }
    if out.iter().filter(|t| t.label.is_some()).count() < 2 {
        // A range narrower than from one digit to the next (11.6..17: no
        // 10 or 20 inside) had no tick at all: nice linear steps of the
        // values, placed on the log axis.
        return lin_ticks(10f64.powf(lo), 10f64.powf(hi))
            .into_iter()
            .filter(|t| t.pos > 0.0)
            .map(|t| Tick {
                pos: t.pos.log10(),
                label: t.label,
            })
            .collect();
    }
    out
}

/// `m * 10^k` as a plain number when that is short, else `m×10ᵏ`.
fn plain_log_label(m: u32, k: i64) -> String {
    if (-3..=4).contains(&k) {
        trim_number(m as f64 * 10f64.powi(k as i32), (-k).max(0) as usize)
    } else if m == 1 {
        format!("10{}", superscript(k))
    } else {
        format!("{m}×10{}", superscript(k))
    }
}

fn lin_ticks(lo: f64, hi: f64) -> Vec<Tick> {
    let raw = (hi - lo) / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let (step, extra) = [(1.0, 0), (2.0, 0), (2.5, 1), (5.0, 0), (10.0, 0)]
        .into_iter()
        .map(|(m, e)| (m * mag, e))
        .find(|&(s, _)| s >= raw)
        .unwrap_or((10.0 * mag, 0));
    let decimals = ((-step.log10().floor()).max(0.0) as usize) + extra;
    let minor = step / if extra == 1 { 5.0 } else { 4.0 };
    let mut out = Vec::new();
    let i0 = (lo / minor).ceil() as i64;
    let i1 = (hi / minor).floor() as i64;
    for i in i0..=i1 {
        let v = i as f64 * minor;
        let major = ((v / step).round() * step - v).abs() < 1e-6 * step;
        out.push(Tick {
            pos: v,
            label: major.then(|| trim_number(v, decimals)),
        });
    }
    out
}

#[derive(Clone, Debug)]
struct Pt {
    x: f64,
    y: f64,
    /// (lower, upper) edge of the error band; lower None = below a log axis.
    band: Option<(Option<f64>, f64)>,
}

struct Series {
    label: String,
    color: RGBColor,
    marker: usize,
    line: bool,
    markers: bool,
    marker_scale: f64,
    pts: Vec<Option<Pt>>,
}

struct RefLine {
    label: String,
    color: RGBColor,
    dash: (f64, f64),
    pts: Vec<Option<(f64, f64)>>,
}

struct Scene {
    title: String,
    x_label: String,
    y_label: String,
    xr: (f64, f64),
    yr: (f64, f64),
    x_ticks: Vec<Tick>,
    y_ticks: Vec<Tick>,
    series: Vec<Series>,
    lines: Vec<RefLine>,
}

/// Pixel geometry of the axes box.
#[derive(Clone, Copy)]
struct Frame {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    xr: (f64, f64),
    yr: (f64, f64),
}

impl Frame {
    fn px(&self, x: f64) -> f64 {
        self.x0 + (x - self.xr.0) / (self.xr.1 - self.xr.0) * (self.x1 - self.x0)
    }
    fn py(&self, y: f64) -> f64 {
        self.y1 - (y - self.yr.0) / (self.yr.1 - self.yr.0) * (self.y1 - self.y0)
    }
    fn map(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (self.px(x), self.py(y))
    }
    /// Liang-Barsky clip of the segment a-b (pixels) to the box.
    fn clip(&self, a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let mut t0: f64 = 0.0;
        let mut t1: f64 = 1.0;
        for (p, q) in [
            (-dx, a.0 - self.x0),
            (dx, self.x1 - a.0),
            (-dy, a.1 - self.y0),
            (dy, self.y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        (t0 <= t1).then_some({
            (
                (a.0 + t0 * dx, a.1 + t0 * dy),
                (a.0 + t1 * dx, a.1 + t1 * dy),
            )
        })
    }
    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 - 0.5 && p.0 <= self.x1 + 0.5 && p.1 >= self.y0 - 0.5 && p.1 <= self.y1 + 0.5
    }
}

fn ip(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

/// Split a polyline (with gaps) into clipped pixel runs.
fn clipped_runs(frame: &Frame, pts: &[Option<(f64, f64)>]) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for p in pts {
        match p.map(|p| frame.map(p)) {
            None => {
                if cur.len() > 1 {
                    runs.push(std::mem::take(&mut cur));
                }
                cur.clear();
                prev = None;
            }
            Some(q) => {
                if let Some(a) = prev {
                    match frame.clip(a, q) {
                        Some((c, d)) => {
                            if !cur.last().is_some_and(|l| {
                                (l.0 - c.0).abs() <= 1e-9 && (l.1 - c.1).abs() <= 1e-9
                            }) {
                                if cur.len() > 1 {
                                    runs.push(std::mem::take(&mut cur));
                                }
                                cur.clear();
                                cur.push(c);
                            }
                            cur.push(d);
                        }
                        None => {
                            if cur.len() > 1 {
                                runs.push(std::mem::take(&mut cur));
                            }
                            cur.clear();
                        }
                    }
                }
                prev = Some(q);
            }
        }
    }
    if cur.len() > 1 {
        runs.push(cur);
    }
    runs
}

/// Cut a pixel polyline into dashes of length `on` separated by `off`.
fn dashes(run: &[(f64, f64)], on: f64, off: f64) -> Vec<[(f64, f64); 2]> {
    let mut out = Vec::new();
    let mut drawing = true;
    let mut left = on;
    for w in run.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        while len > 0.0 {
            let step = left.min(len);
            let f = step / len;
            let c = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            if drawing {
                out.push([a, c]);
            }
            left -= step;
            len -= step;
            a = c;
            if left <= 1e-9 {
                drawing = !drawing;
                left = if drawing { on } else { off };
            }
        }
    }
    out
}

type R = Result<(), String>;

/// Append points every `step` pixels along the runs.
fn sample_runs(v: &mut Vec<(f64, f64)>, runs: Vec<Vec<(f64, f64)>>, step: f64) {
    for r in runs {
        for seg in r.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
            let n = (len / step).ceil().max(1.0) as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                v.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
            }
        }
    }
}

fn draw_marker<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    kind: usize,
    c: (f64, f64),
    r: f64,
    color: RGBColor,
    s: f64,
) -> R {
    let fill = ShapeStyle {
        color: color.mix(0.9),
        filled: true,
        stroke_width: 1,
    };
    let edge = ShapeStyle {
        color: WHITE.mix(0.9),
        filled: false,
        stroke_width: (0.8 * s).round().max(1.0) as u32,
    };
    let poly = |k: usize, rot: f64, rr: f64| -> Vec<(i32, i32)> {
        (0..k)
            .map(|i| {
                let a = rot + std::f64::consts::TAU * i as f64 / k as f64;
                ip((c.0 + rr * a.sin(), c.1 - rr * a.cos()))
            })
            .collect()
    };
    let shape: Vec<(i32, i32)> = match kind % 6 {
        0 => Vec::new(),
        1 => poly(4, std::f64::consts::FRAC_PI_4, r * 1.25),
        2 => poly(3, 0.0, r * 1.35),
        3 => poly(4, 0.0, r * 1.35),
        4 => poly(3, std::f64::consts::PI, r * 1.35),
        _ => poly(5, 0.0, r * 1.3),
    };
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    // A marker a few pixels across would be all edge: small ones are plain dots.
    let outlined = r >= 3.0 * s;
    if shape.is_empty() {
        root.draw(&Circle::new(ip(c), r.round() as i32, fill))
            .map_err(e)?;
        if outlined {
            root.draw(&Circle::new(ip(c), r.round() as i32, edge))
                .map_err(e)?;
        }
    } else if !outlined {
        root.draw(&Polygon::new(shape, fill)).map_err(e)?;
    } else {
        root.draw(&Polygon::new(shape.clone(), fill)).map_err(e)?;
        let mut closed = shape;
        closed.push(closed[0]);
        root.draw(&PathElement::new(closed, edge)).map_err(e)?;
    }
    Ok(())
}

impl Scene {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, s: f64) -> R {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (w, h) = root.dim_in_pixel();
        let (w, h) = (w as f64, h as f64);
        let px = |v: f64| (v * s).round().max(1.0);
        let font = |size: f64| TextStyle::from((FONT, size * s).into_font()).color(&BLACK);
        let tick_font = font(17.0);
        let label_font = font(20.0);
        let title_font = font(20.0);
        let mut legend_font = font(16.0);
        let size_of = |t: &str, st: &TextStyle| -> Result<(f64, f64), String> {
            root.estimate_text_size(t, st)
                .map(|(a, b)| (a as f64, b as f64))
                .map_err(e)
        };

        // --- layout ---------------------------------------------------
        let gap = 7.0 * s;
        let mut y_tick_w: f64 = 0.0;
        let mut tick_h: f64 = size_of("10⁰", &tick_font)?.1;
        for t in &self.y_ticks {
            if let Some(l) = &t.label {
                y_tick_w = y_tick_w.max(size_of(l, &tick_font)?.0);
            }
        }
        for t in &self.x_ticks {
            if let Some(l) = &t.label {
                tick_h = tick_h.max(size_of(l, &tick_font)?.1);
            }
        }
        let label_h = size_of("Tg(", &label_font)?.1;
        let title_h = if self.title.is_empty() {
            0.0
        } else {
            size_of(&self.title, &title_font)?.1
        };
        let last_x_label_w = self
            .x_ticks
            .iter()
            .rev()
            .find_map(|t| t.label.as_ref())
            .map(|l| size_of(l, &tick_font).map(|z| z.0))
            .transpose()?
            .unwrap_or(0.0);
        let left = 10.0 * s
            + if self.y_label.is_empty() {
                0.0
            } else {
                label_h + 10.0 * s
            }
            + y_tick_w
            + gap;
        let bottom = 10.0 * s
            + if self.x_label.is_empty() {
                0.0
            } else {
                label_h + 8.0 * s
            }
            + tick_h
            + gap;
        let top = if self.title.is_empty() {
            14.0 * s
        } else {
            title_h + 20.0 * s
        };
        let right = (18.0 * s).max(last_x_label_w / 2.0 + 6.0 * s);

        // Legend entries and size: at 16 px, or smaller (down to 9 px) when
        // that would run past the figure's bottom (found: 16 points with
        // their fits, 32 entries, wrote the last two over each other below
        // the edge of a PNG).
        let labels: Vec<&String> = self
            .series
            .iter()
            .map(|x| &x.label)
            .chain(self.lines.iter().map(|x| &x.label))
            .filter(|l| !l.is_empty())
            .collect();
        let n_entries = labels.len();
        let pad = 8.0 * s;
        let sample_w = 30.0 * s;
        let room = h - top - 10.0 * s;
        let mut size = 16.0;
        let (line_h, leg_w, leg_h) = loop {
            let line_h = size_of("Tg", &legend_font)?.1 * 1.45;
            let mut text_w: f64 = 0.0;
            for l in &labels {
                text_w = text_w.max(size_of(l, &legend_font)?.0);
            }
            let leg_h = pad * 2.0 + line_h * n_entries as f64 - 0.3 * line_h;
            if leg_h <= room || size <= 9.0 {
                break (line_h, pad * 2.0 + sample_w + 8.0 * s + text_w, leg_h);
            }
            size = (size * (room / leg_h).max(0.8)).max(9.0);
            legend_font = font(size);
        };

        let mk_frame = |right: f64| Frame {
            x0: left,
            x1: w - right,
            y0: top,
            y1: h - bottom,
            xr: self.xr,
            yr: self.yr,
        };
        let mut frame = mk_frame(right);
        let mut legend_at: Option<(f64, f64)> = None;
        if n_entries > 0 {
            // Densely sampled pixel positions of everything drawn.
            let occupied = |f: &Frame| -> Vec<(f64, f64)> {
                let mut v = Vec::new();
                for sr in &self.series {
                    let pts: Vec<_> = sr
                        .pts
                        .iter()
                        .map(|p| p.as_ref().map(|p| (p.x, p.y)))
                        .collect();
                    sample_runs(&mut v, clipped_runs(f, &pts), 3.0 * s);
                    for p in sr.pts.iter().flatten() {
                        if let Some((lo, hi)) = p.band {
                            let lo = lo.unwrap_or(f.yr.0);
                            let (a, b) = (f.map((p.x, hi)), f.map((p.x, lo)));
                            let n = ((b.1 - a.1).abs() / (3.0 * s)).ceil() as usize;
                            for k in 0..=n {
                                v.push((a.0, a.1 + (b.1 - a.1) * k as f64 / n.max(1) as f64));
                            }
                        }
                    }
                }
                for l in &self.lines {
                    sample_runs(&mut v, clipped_runs(f, &l.pts), 3.0 * s);
                }
                v
            };
            let best_corner = |f: &Frame| -> (usize, (f64, f64)) {
                let occ = occupied(f);
                let inset = 10.0 * s;
                let cands = [
                    (f.x1 - inset - leg_w, f.y0 + inset),
                    (f.x0 + inset, f.y1 - inset - leg_h),
                    (f.x0 + inset, f.y0 + inset),
                    (f.x1 - inset - leg_w, f.y1 - inset - leg_h),
                ];
                let margin = 4.0 * s;
                cands
                    .iter()
                    .map(|&(x, y)| {
                        let n = occ
                            .iter()
                            .filter(|p| {
                                p.0 >= x - margin
                                    && p.0 <= x + leg_w + margin
                                    && p.1 >= y - margin
                                    && p.1 <= y + leg_h + margin
                            })
                            .count();
                        (n, (x, y))
                    })
                    .min_by_key(|c| c.0)
                    .unwrap_or((0, cands[0]))
            };
            let (n, pos) = best_corner(&frame);
            if n == 0 && leg_w < (frame.x1 - frame.x0) * 0.6 {
                legend_at = Some(pos);
            } else {
                frame = mk_frame(right + leg_w + 14.0 * s);
                legend_at = Some((frame.x1 + 10.0 * s, frame.y0));
            }
        }
        if frame.x1 - frame.x0 < 50.0 || frame.y1 - frame.y0 < 50.0 {
            return Err(format!("figure too small ({w} x {h} px) for its labels"));
        }

        // --- error bands (under everything) ----------------------------
        for sr in &self.series {
            let mut run: Vec<(f64, f64, f64)> = Vec::new();
            let flush = |run: &mut Vec<(f64, f64, f64)>| -> R {
                if run.len() >= 2 {
                    let mut poly: Vec<(i32, i32)> = run
                        .iter()
                        .map(|&(x, _, hi)| ip(frame.map((x, hi))))
                        .collect();
                    poly.extend(run.iter().rev().map(|&(x, lo, _)| ip(frame.map((x, lo)))));
                    root.draw(&Polygon::new(poly, sr.color.mix(0.22).filled()))
                        .map_err(e)?;
                }
                run.clear();
                Ok(())
            };
            for p in &sr.pts {
                match p {
                    Some(Pt {
                        x,
                        band: Some((lo, hi)),
                        ..
                    }) if *x >= self.xr.0 && *x <= self.xr.1 => {
                        let lo = lo.unwrap_or(self.yr.0).clamp(self.yr.0, self.yr.1);
                        let hi = hi.clamp(self.yr.0, self.yr.1);
                        run.push((*x, lo, hi));
                    }
                    _ => flush(&mut run)?,
                }
            }
            flush(&mut run)?;
        }

        // --- frame and ticks -------------------------------------------
        let axis = ShapeStyle {
            color: BLACK.to_rgba(),
            filled: false,
            stroke_width: px(1.3) as u32,
        };
        let major = 8.0 * s;
        let minor = 4.5 * s;
        for t in &self.x_ticks {
            let x = frame.px(t.pos);
            if x < frame.x0 - 0.5 || x > frame.x1 + 0.5 {
                continue;
            }
            let len = if t.label.is_some() { major } else { minor };
            for (ya, yb) in [(frame.y1, frame.y1 - len), (frame.y0, frame.y0 + len)] {
                root.draw(&PathElement::new(vec![ip((x, ya)), ip((x, yb))], axis))
                    .map_err(e)?;
            }
            if let Some(l) = &t.label {
                let st = tick_font.pos(Pos::new(HPos::Center, VPos::Top));
                root.draw(&Text::new(l.clone(), ip((x, frame.y1 + gap)), st))
                    .map_err(e)?;
            }
        }
        for t in &self.y_ticks {
            let y = frame.py(t.pos);
            if y < frame.y0 - 0.5 || y > frame.y1 + 0.5 {
                continue;
            }
            let len = if t.label.is_some() { major } else { minor };
            for (xa, xb) in [(frame.x0, frame.x0 + len), (frame.x1, frame.x1 - len)] {
                root.draw(&PathElement::new(vec![ip((xa, y)), ip((xb, y))], axis))
                    .map_err(e)?;
            }
            if let Some(l) = &t.label {
                let st = tick_font.pos(Pos::new(HPos::Right, VPos::Center));
                root.draw(&Text::new(l.clone(), ip((frame.x0 - gap, y)), st))
                    .map_err(e)?;
            }
        }

        // --- curves ----------------------------------------------------
        let line_w = px(1.6) as u32;
        for (k_series, sr) in self.series.iter().enumerate() {
            if sr.line {
                let pts: Vec<_> = sr
                    .pts
                    .iter()
                    .map(|p| p.as_ref().map(|p| (p.x, p.y)))
                    .collect();
                for run in clipped_runs(&frame, &pts) {
                    let v: Vec<_> = run.into_iter().map(ip).collect();
                    root.draw(&PathElement::new(v, sr.color.stroke_width(line_w)))
                        .map_err(e)?;
                }
            }
            if sr.markers {
                // Dense curves get markers every `spacing` pixels of path
                // length, with a phase per curve so that overlapping curves
                // (a good collapse) show interleaved markers of every size.
                let n = sr.pts.iter().flatten().count();
                let r = 3.6 * s * sr.marker_scale;
                let spacing = if n > 25 && sr.line { 17.0 * s } else { 0.0 };
                let n_series = self.series.len().max(1) as f64;
                let mut next = spacing * (k_series as f64 / n_series);
                let mut walked = 0.0;
                let mut prev: Option<(f64, f64)> = None;
                for p in sr.pts.iter().flatten() {
                    let q = frame.map((p.x, p.y));
                    if let Some(a) = prev {
                        walked += ((q.0 - a.0).powi(2) + (q.1 - a.1).powi(2)).sqrt();
                    }
                    prev = Some(q);
                    if walked + 1e-9 < next {
                        continue;
                    }
                    next = walked + spacing;
                    if frame.contains(q) {
                        draw_marker(root, sr.marker, q, r, sr.color, s)?;
                    }
                }
            }
        }
        for l in &self.lines {
            for run in clipped_runs(&frame, &l.pts) {
                for seg in dashes(&run, l.dash.0 * s, l.dash.1 * s) {
                    root.draw(&PathElement::new(
                        vec![ip(seg[0]), ip(seg[1])],
                        l.color.stroke_width(px(1.8) as u32),
                    ))
                    .map_err(e)?;
                }
            }
        }
        root.draw(&Rectangle::new(
            [ip((frame.x0, frame.y0)), ip((frame.x1, frame.y1))],
            axis,
        ))
        .map_err(e)?;

        // --- labels ----------------------------------------------------
        if !self.x_label.is_empty() {
            let st = label_font.pos(Pos::new(HPos::Center, VPos::Bottom));
            let x = (frame.x0 + frame.x1) / 2.0;
            root.draw(&Text::new(self.x_label.clone(), ip((x, h - 8.0 * s)), st))
                .map_err(e)?;
        }
        if !self.y_label.is_empty() {
            let st = label_font
                .pos(Pos::new(HPos::Center, VPos::Top))
                .transform(FontTransform::Rotate270);
            let y = (frame.y0 + frame.y1) / 2.0;
            root.draw(&Text::new(self.y_label.clone(), ip((10.0 * s, y)), st))
                .map_err(e)?;
        }
        if !self.title.is_empty() {
            let st = title_font.pos(Pos::new(HPos::Center, VPos::Top));
            let x = (frame.x0 + frame.x1) / 2.0;
            root.draw(&Text::new(self.title.clone(), ip((x, 9.0 * s)), st))
                .map_err(e)?;
        }

        // --- legend ----------------------------------------------------
        if let Some((lx, ly)) = legend_at {
            root.draw(&Rectangle::new(
                [ip((lx, ly)), ip((lx + leg_w, ly + leg_h))],
                WHITE.mix(0.92).filled(),
            ))
            .map_err(e)?;
            root.draw(&Rectangle::new(
                [ip((lx, ly)), ip((lx + leg_w, ly + leg_h))],
                ShapeStyle {
                    color: RGBColor(170, 170, 170).to_rgba(),
                    filled: false,
                    stroke_width: px(1.0) as u32,
                },
            ))
            .map_err(e)?;
            let mut row = 0usize;
            let text_st = legend_font.pos(Pos::new(HPos::Left, VPos::Center));
            for sr in self.series.iter().filter(|x| !x.label.is_empty()) {
                let cy = ly + pad + line_h * (row as f64 + 0.35);
                let (a, b) = (lx + pad, lx + pad + sample_w);
                if sr.pts.iter().flatten().any(|p| p.band.is_some()) {
                    root.draw(&Rectangle::new(
                        [ip((a, cy - 5.0 * s)), ip((b, cy + 5.0 * s))],
                        sr.color.mix(0.22).filled(),
                    ))
                    .map_err(e)?;
                }
                if sr.line {
                    root.draw(&PathElement::new(
                        vec![ip((a, cy)), ip((b, cy))],
                        sr.color.stroke_width(line_w),
                    ))
                    .map_err(e)?;
                }
                if sr.markers {
                    draw_marker(root, sr.marker, ((a + b) / 2.0, cy), 3.6 * s, sr.color, s)?;
                }
                root.draw(&Text::new(
                    sr.label.clone(),
                    ip((b + 8.0 * s, cy)),
                    text_st.clone(),
                ))
                .map_err(e)?;
                row += 1;
            }
            for l in self.lines.iter().filter(|x| !x.label.is_empty()) {
                let cy = ly + pad + line_h * (row as f64 + 0.35);
                let (a, b) = (lx + pad, lx + pad + sample_w);
                for seg in dashes(&[(a, cy), (b, cy)], l.dash.0 * s * 0.8, l.dash.1 * s * 0.8) {
                    root.draw(&PathElement::new(
                        vec![ip(seg[0]), ip(seg[1])],
                        l.color.stroke_width(px(1.8) as u32),
                    ))
                    .map_err(e)?;
                }
                root.draw(&Text::new(
                    l.label.clone(),
                    ip((b + 8.0 * s, cy)),
                    text_st.clone(),
                ))
                .map_err(e)?;
                row += 1;
            }
        }
        Ok(())
    }
}

/// The files [`Figure::save`] writes for `base`: `<base>.svg` and
/// `<base>.png`, the extension appended to the whole file name. Unlike
/// `Path::with_extension`, which replaces whatever follows the last dot,
/// this keeps names such as `res_T_r=0.6_raw` or `fc.r0.9_T` whole (only a
/// trailing `.svg` or `.png` on `base` is dropped first).
pub fn figure_paths(base: &Path) -> [PathBuf; 2] {
    let base = match base.extension().and_then(|e| e.to_str()) {
        Some("svg" | "png") => base.with_extension(""),
        _ => base.to_path_buf(),
    };
    let with = |ext: &str| {
        let mut name = base.clone().into_os_string();
        name.push(".");
        name.push(ext);
        PathBuf::from(name)
    };
    [with("svg"), with("png")]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn superscripts_and_labels() {
        assert_eq!(superscript(-3), "⁻³");
        assert_eq!(log_label(1, 12), "10¹²");
        assert_eq!(log_label(2, -1), "0.2");
        assert_eq!(log_label(5, -6), "5×10⁻⁶");
        assert_eq!(trim_number(-2.50, 2), "−2.5");
    }

    #[test]
    fn log_ticks_label_decades() {
        let t = log_ticks(-2.1, 3.2);
        let labels: Vec<_> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(labels, ["10⁻²", "10⁻¹", "10⁰", "10¹", "10²", "10³"]);
        // Many decades: at most about 7 labels.
        let t = log_ticks(-10.0, 12.0);
        assert!(t.iter().filter(|t| t.label.is_some()).count() <= 8);
        // Less than a decade: 1-2-5 or every digit.
        let t = log_ticks(0.1, 0.9);
        assert!(t.iter().filter(|t| t.label.is_some()).count() >= 3);
    }

    /// Found with the three positive samples of a kurtosis curve, at
    /// t = 11.8..16.8: no 1..9 x 10^k lies in 11.6..17, so the log x axis
    /// had no tick and no label at all.
    #[test]
    fn a_log_axis_narrower_than_one_digit_step_still_gets_labels() {
        let (lo, hi) = (11.6f64.log10(), 17.0f64.log10());
        let t = log_ticks(lo, hi);
        let labels: Vec<_> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(labels, ["12", "13", "14", "15", "16", "17"]);
        assert!(t.iter().all(|t| t.pos >= lo - 1e-9 && t.pos <= hi + 1e-9));
        // Within a step of the first digit too: 1.02..1.08.
        let t = log_ticks(1.02f64.log10(), 1.08f64.log10());
        assert!(t.iter().filter(|t| t.label.is_some()).count() >= 3, "{t:?}");
        // Wider ranges keep their labels.
        let t = log_ticks(19f64.log10(), 31f64.log10());
        let labels: Vec<_> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(labels, ["20", "30"]);
    }

    /// A legend of many entries shrinks its font to stay inside the figure
    /// (found: 32 entries ran past the bottom of a PNG, the last two
    /// written over each other): 40 here, in 600 pixels.
    #[test]
    fn a_long_legend_stays_inside_the_figure() {
        let mut f = Figure::new("t").log_x().log_y();
        for k in 0..40 {
            let x: Vec<f64> = (1..20).map(f64::from).collect();
            let y = x.iter().map(|x| (k + 1) as f64 * x.powf(-1.2)).collect();
            f = f.curve(Curve::new(format!("curve number {k}"), x, y));
        }
        let svg = f.to_svg_string().unwrap();
        let mut found = 0;
        for k in 0..40 {
            let label = format!("\ncurve number {k}\n");
            let at = svg
                .find(&label)
                .unwrap_or_else(|| panic!("{label} not drawn"));
            let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
            let y: f64 = tag
                .split("y=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            assert!(y < 600.0, "{label} at y = {y}");
            found += 1;
        }
        assert_eq!(found, 40);
    }

    #[test]
    fn lin_ticks_are_nice() {
        let t = lin_ticks(0.0, 1.0);
        let labels: Vec<_> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(labels, ["0", "0.2", "0.4", "0.6", "0.8", "1"]);
    }

    #[test]
    fn non_positive_values_dropped_on_log_axes() {
        let f = Figure::new("t").log_x().log_y().curve(
            Curve::new("a", vec![0.0, 1.0, 2.0, 3.0], vec![1.0, -1.0, 0.5, 0.25])
                .err(vec![0.1, 0.1, 1.0, 0.01]),
        );
        let svg = f.to_svg_string().unwrap();
        assert!(svg.contains("<svg"));
        let empty = Figure::new("e")
            .log_y()
            .curve(Curve::new("a", vec![1.0], vec![-1.0]));
        assert!(matches!(empty.to_svg_string(), Err(PlotError::Empty(_))));
    }

    #[test]
    fn length_mismatch_is_an_error() {
        let f = Figure::new("t").curve(Curve::new("a", vec![1.0, 2.0], vec![1.0]));
        assert!(matches!(f.to_svg_string(), Err(PlotError::Length { .. })));
    }

    #[test]
    fn save_writes_svg_and_a_png_at_twice_the_size() {
        let dir = std::env::temp_dir().join(format!("plot_test_{}", std::process::id()));
        let x: Vec<f64> = (1..50).map(|k| k as f64).collect();
        let y: Vec<f64> = x.iter().map(|x| x.powf(-1.5)).collect();
        let [svg, png] = Figure::new("Test")
            .x_label("t")
            .y_label("T")
            .log_x()
            .log_y()
            .curve(
                Curve::new("L = 8", x.clone(), y.clone()).err(y.iter().map(|v| 0.1 * v).collect()),
            )
            .power_law("t⁻¹·⁵", 1.0, -1.5, (1.0, 49.0))
            .save(dir.join("sub").join("fig"))
            .unwrap();
        assert_eq!(svg.extension().unwrap(), "svg");
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.contains("L = 8") && text.contains("10⁰"),
            "labels missing from the SVG"
        );
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), (1600, 1200));
        let _ = std::fs::remove_dir_all(dir);
    }

    /// `Path::with_extension` made `res_T_r=0.6_raw` into `res_T_r=0.png`
    /// and `fc.r0.9_T` into `fc.r0.png`: figures of different groups,
    /// observables and kinds overwrote each other.
    #[test]
    fn figure_paths_keep_every_dot_of_the_name() {
        let p = |s: &str| figure_paths(Path::new(s)).map(|p| p.to_string_lossy().into_owned());
        assert_eq!(
            p("out/res_T_r=0.6_raw"),
            ["out/res_T_r=0.6_raw.svg", "out/res_T_r=0.6_raw.png"]
        );
        assert_eq!(p("fc.r0.9"), ["fc.r0.9.svg", "fc.r0.9.png"]);
        assert_eq!(p("fc.r0.9_T"), ["fc.r0.9_T.svg", "fc.r0.9_T.png"]);
        assert_eq!(p("v1.2/fig"), ["v1.2/fig.svg", "v1.2/fig.png"]);
        assert_eq!(p("fig.png"), ["fig.svg", "fig.png"]);
        assert_eq!(p("a.b.svg"), ["a.b.svg", "a.b.png"]);
    }

    #[test]
    fn dashes_cover_half_the_length() {
        let d = dashes(&[(0.0, 0.0), (100.0, 0.0)], 10.0, 10.0);
        assert_eq!(d.len(), 5);
    }
}
