//! `sweep plot`: log-log curves of one observable for every point of an
//! ensemble file, with standard-error bands, written as SVG and PNG next to
//! the file (or in `--plot-dir`). Labels name the parameters that vary
//! between points. Explosion snapshots stored in the file are drawn as
//! pictures of moving versus resting particles.

use crate::plot::{Curve, Figure};
use crate::store::read_ensemble;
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
    /// Linear y axis instead of logarithmic.
    #[arg(long)]
    pub lin_y: bool,
    /// Also draw the stored snapshots (explosions): moving versus resting particles, PNG only.
    #[arg(long)]
    pub snapshots: bool,
}

pub fn run(args: &PlotArgs) -> Result<()> {
    let ens =
        read_ensemble(&args.file).with_context(|| format!("reading {}", args.file.display()))?;
    if ens.points.is_empty() {
        bail!("{} holds no points", args.file.display());
    }
    // Parameters whose values differ between points label the curves.
    let mut varying = BTreeSet::new();
    for key in ens.points[0].params.keys() {
        // t_first is derived from the density by default; it is not a choice worth a label.
        if key == "t_first" {
            continue;
        }
        if ens
            .points
            .iter()
            .any(|p| p.params.get(key) != ens.points[0].params.get(key))
        {
            varying.insert(key.clone());
        }
    }
    let obs = &args.observable;
    let mut fig = Figure::new(format!("{}: {obs}(t)", ens.name))
        .x_label("t (units of d / v_th(0))")
        .y_label(obs.clone())
        .log_x();
    if !args.lin_y {
        fig = fig.log_y();
    }
    let mut drawn = 0;
    for p in &ens.points {
        let Some(o) = p.observable(obs) else { continue };
        let label = if varying.is_empty() {
            format!("N = {}", p.n_particles)
        } else {
            varying
                .iter()
                .map(|k| format!("{k} = {}", short(&p.params[k])))
                .collect::<Vec<_>>()
                .join(", ")
        };
        // t = 0 has no place on a log axis; non-finite entries (not reached) are dropped.
        let keep: Vec<usize> = (0..p.time.len())
            .filter(|&k| p.time[k] > 0.0 && o.mean[k].is_finite())
            .collect();
        let x = keep.iter().map(|&k| p.time[k]).collect();
        let y = keep.iter().map(|&k| o.mean[k]).collect();
        let e = keep
            .iter()
            .map(|&k| {
                if o.stderr[k].is_finite() {
                    o.stderr[k]
                } else {
                    0.0
                }
            })
            .collect();
        fig = fig.curve(Curve::new(label, x, y).err(e));
        drawn += 1;
    }
    if drawn == 0 {
        let available: BTreeSet<&str> = ens
            .points
            .iter()
            .flat_map(|p| p.observables.iter().map(|o| o.name.as_str()))
            .collect();
        bail!(
            "no point of {} has observable {obs}; it has: {available:?}",
            args.file.display()
        );
    }
    let dir = match &args.plot_dir {
        Some(d) => d.clone(),
        None => args
            .file
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_default(),
    };
    std::fs::create_dir_all(&dir)?;
    let stem = args
        .file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("ensemble");
    let [svg, png] = fig.save(dir.join(format!("{stem}_{obs}")))?;
    println!("{}\n{}", svg.display(), png.display());
    if args.snapshots {
        for (k, p) in ens.points.iter().enumerate() {
            // The first realization of each point: one picture per stored time.
            let Some(seed) = p.snapshots.first().map(|s| s.seed) else {
                continue;
            };
            for snap in p.snapshots.iter().filter(|s| s.seed == seed && s.dim == 2) {
                let side = p.param_f64("L").unwrap_or(1.0);
                let (mut rx, mut ry, mut mx, mut my) = (vec![], vec![], vec![], vec![]);
                for (i, a) in snap.active.iter().enumerate() {
                    let (x, y) = (snap.positions[2 * i], snap.positions[2 * i + 1]);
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
                .x_range(0.0, side)
                .y_range(0.0, side)
                .size(700, 700)
                .curve(Curve::new(format!("resting ({})", rx.len()), rx, ry).markers_only())
                .curve(Curve::new(format!("moving ({})", mx.len()), mx, my).markers_only());
                let path = dir.join(format!("{stem}_snapshot_p{k}_t{:.0}.png", snap.time));
                fig.save_png(&path)?;
                println!("{}", path.display());
            }
        }
    }
    Ok(())
}

/// A parameter value for a legend: numbers in at most 4 significant digits.
fn short(v: &serde_json::Value) -> String {
    match v.as_f64() {
        Some(x) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{x:.0}"),
        Some(x) => format!("{}", (x * 1e4).round() / 1e4)
            .trim_end_matches('0')
            .to_string(),
        None => v.to_string().replace('"', ""),
    }
}
