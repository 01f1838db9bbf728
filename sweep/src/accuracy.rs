//! `sweep accuracy`: error against run time of the viscoelastic integrators.
//!
//! For each integrator, step h and impact speed u it runs a head-on
//! two-particle collision (`engine::soft::head_on`, the same force kernel and
//! integrators as the explosion scene) and reports the measured restitution
//! coefficient r, its error against a converged reference the tool computes
//! itself (RK4 at t_c / 65536, with an error estimate from t_c / 32768), the
//! kinetic-energy error after separation when A = 0, the wall time of one
//! collision, and the Schwager-Poeschel series value (meaningful only while
//! its parameter x = a u^{1/5} is small).
//!
//! ```text
//! sweep accuracy --rho 1e4 --A 0.028 --u 0.1,1 --h 0.005,0.0025 --integrator rk4,verlet --json
//! ```

use crate::{out, outln};
use anyhow::{bail, Context};
use engine::soft::headon::{
    contact_time, converged_restitution, dissipation_parameter, head_on, Reference,
};
use engine::soft::{schwager_poschel_restitution, Integrator};
use serde::Serialize;
use std::time::Instant;

/// Arguments of `sweep accuracy`.
#[derive(clap::Args, Debug, Clone)]
pub struct AccuracyArgs {
    /// Elastic constant rho of F = rho xi^{3/2} + (3/2) A rho sqrt(xi) dxi/dt (> 0).
    #[arg(long, allow_negative_numbers = true)]
    pub rho: f64,
    /// Dissipative constant A (>= 0; 0 is elastic and adds the energy error column).
    #[arg(long = "A", id = "A", allow_negative_numbers = true)]
    pub a_visc: f64,
    /// Impact speeds u, comma-separated (> 0).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_negative_numbers = true
    )]
    pub u: Vec<f64>,
    /// Integration steps h, comma-separated (> 0).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_negative_numbers = true
    )]
    pub h: Vec<f64>,
    /// Integrators, comma-separated: rk4, verlet.
    #[arg(long, value_delimiter = ',', default_value = "rk4,verlet")]
    pub integrator: Vec<Integrator>,
    /// Print a JSON array of rows on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Minimum wall time (seconds) spent timing each row; the collision is
    /// repeated until it is reached and the mean reported (>= 0).
    #[arg(long, default_value_t = 0.02, allow_negative_numbers = true)]
    pub min_time: f64,
}

/// One row of the accuracy table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub integrator: String,
    pub h: f64,
    pub u: f64,
    /// Elastic contact time at u divided by h.
    pub steps_per_contact: f64,
    /// Measured restitution (None if the run was unstable).
    pub r: Option<f64>,
    /// |r - r_ref|.
    pub r_error: Option<f64>,
    /// Converged reference and the estimate of its own error.
    pub r_reference: f64,
    pub reference_error: f64,
    /// A = 0 only: |E_after - E_before| / E_before.
    pub energy_error: Option<f64>,
    /// Mean wall time of one collision, seconds.
    pub wall_time: f64,
    /// Integration steps of one collision.
    pub steps: Option<u64>,
    /// Schwager-Poeschel series r = 1 - C1 x + C2 x^2.
    pub schwager_poschel: f64,
    /// Its small parameter x = a u^{1/5} (the series needs x << 1).
    pub sp_parameter: f64,
    /// Whether the series value can stand for r at all: x below
    /// `SP_PARAMETER_LIMIT` and the value inside [0, 1] (found at A = 0.028:
    /// x = 2.2 gave "r = 2.34" with no mark).
    pub sp_in_range: bool,
    /// Why the row has no r (the step does not resolve the contact).
    pub error: Option<String>,
}

/// Above this x = a u^{1/5} the second-order series is not marked as an
/// estimate of r (its terms are no longer small).
pub const SP_PARAMETER_LIMIT: f64 = 0.5;

/// Computes every row (integrators x speeds x steps, in that nesting).
pub fn rows(args: &AccuracyArgs) -> anyhow::Result<Vec<Row>> {
    if !(args.rho.is_finite() && args.rho > 0.0) {
        bail!("--rho {} must be finite and > 0", args.rho);
    }
    if !(args.a_visc.is_finite() && args.a_visc >= 0.0) {
        bail!("--A {} must be finite and >= 0", args.a_visc);
    }
    for &u in &args.u {
        if !(u.is_finite() && u > 0.0) {
            bail!("--u {u} must be finite and > 0");
        }
    }
    for &h in &args.h {
        if !(h.is_finite() && h > 0.0) {
            bail!("--h {h} must be finite and > 0");
        }
    }
    if !(args.min_time.is_finite() && args.min_time >= 0.0) {
        bail!(
            "--min-time {} must be finite and >= 0 (seconds)",
            args.min_time
        );
    }
    let mut references: Vec<Reference> = Vec::new();
    for &u in &args.u {
        references.push(
            converged_restitution(args.rho, args.a_visc, u)
                .with_context(|| format!("reference collision at u = {u}"))?,
        );
    }
    let mut out = Vec::new();
    for &integrator in &args.integrator {
        for (&u, reference) in args.u.iter().zip(&references) {
            for &h in &args.h {
                let t0 = Instant::now();
                let first = head_on(args.rho, args.a_visc, u, h, integrator);
                let mut runs = 1u64;
                if first.is_ok() {
                    while t0.elapsed().as_secs_f64() < args.min_time {
                        let _ =
                            std::hint::black_box(head_on(args.rho, args.a_visc, u, h, integrator));
                        runs += 1;
                    }
                }
                let wall_time = t0.elapsed().as_secs_f64() / runs as f64;
                let (r, energy_error, steps, error) = match first {
                    Ok(res) => (
                        Some(res.restitution),
                        res.energy_error,
                        Some(res.steps),
                        None,
                    ),
                    Err(e) => (None, None, None, Some(e.to_string())),
                };
                let sp = schwager_poschel_restitution(args.rho, args.a_visc, u);
                let x = dissipation_parameter(args.rho, args.a_visc, u);
                out.push(Row {
                    integrator: integrator.name().to_string(),
                    h,
                    u,
                    steps_per_contact: contact_time(args.rho, u) / h,
                    r,
                    r_error: r.map(|r| (r - reference.restitution).abs()),
                    r_reference: reference.restitution,
                    reference_error: reference.error_estimate,
                    energy_error,
                    wall_time,
                    steps,
                    schwager_poschel: sp,
                    sp_parameter: x,
                    sp_in_range: x < SP_PARAMETER_LIMIT && (0.0..=1.0).contains(&sp),
                    error,
                });
            }
        }
    }
    Ok(out)
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.prec$e}"))
}

/// The human-readable table.
pub fn table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<8} {:>10} {:>8} {:>9} {:>15} {:>10} {:>10} {:>10} {:>12} {:>9}\n",
        "scheme", "h", "u", "steps/tc", "r", "r error", "E error", "wall [s]", "SP series", "SP x"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<8} {:>10.3e} {:>8.3} {:>9.2} {:>15} {:>10} {:>10} {:>10.3e} {:>12} {:>9.3}\n",
            r.integrator,
            r.h,
            r.u,
            r.steps_per_contact,
            r.r.map_or_else(|| "unstable".to_string(), |x| format!("{x:.10}")),
            opt(r.r_error, 2),
            opt(r.energy_error, 2),
            r.wall_time,
            format!(
                "{:.6}{}",
                r.schwager_poschel,
                if r.sp_in_range { "" } else { "*" }
            ),
            r.sp_parameter
        ));
        if let Some(e) = &r.error {
            s.push_str(&format!("         ({e})\n"));
        }
    }
    if rows.iter().any(|r| !r.sp_in_range) {
        s.push_str(&format!(
            "* outside the series' range (x >= {SP_PARAMETER_LIMIT}, or a value outside [0, 1]): not an estimate of r\n"
        ));
    }
    let mut seen = Vec::new();
    for r in rows {
        if !seen.contains(&r.u.to_bits()) {
            seen.push(r.u.to_bits());
            s.push_str(&format!(
                "reference r(u = {}) = {:.12} (RK4 at t_c/65536, error estimate {:.1e})\n",
                r.u, r.r_reference, r.reference_error
            ));
        }
    }
    s
}

/// Runs the command: a table on stdout, or a JSON array with `--json`.
pub fn run(args: &AccuracyArgs) -> anyhow::Result<()> {
    let rows = rows(args)?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&rows)?)?;
    } else {
        out!("{}", table(&rows))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: AccuracyArgs,
    }

    fn parse(line: &str) -> AccuracyArgs {
        Cli::try_parse_from(std::iter::once("accuracy").chain(line.split_whitespace()))
            .unwrap()
            .args
    }

    #[test]
    fn parses_the_documented_command_line() {
        let a = parse("--rho 1e4 --A 0 --u 0.5,1 --h 0.005,0.0025 --integrator rk4,verlet --json");
        assert_eq!(a.u, vec![0.5, 1.0]);
        assert_eq!(a.h, vec![0.005, 0.0025]);
        assert_eq!(
            a.integrator,
            vec![Integrator::Rk4, Integrator::VelocityVerlet]
        );
        assert!(a.json);
        assert_eq!(parse("--rho 1 --A 0 --u 1 --h 1").integrator.len(), 2);
        assert!(Cli::try_parse_from([
            "accuracy",
            "--rho",
            "1",
            "--A",
            "0",
            "--u",
            "1",
            "--h",
            "1",
            "--integrator",
            "euler"
        ])
        .is_err());
    }

    #[test]
    fn rows_have_errors_energy_and_the_series() {
        let a = AccuracyArgs {
            min_time: 0.0,
            ..parse("--rho 1e4 --A 0 --u 1 --h 0.005,0.00125")
        };
        let rows = rows(&a).unwrap();
        assert_eq!(rows.len(), 4);
        for r in &rows {
            assert!(r.r_error.unwrap() < 1e-3, "{r:?}");
            assert!(r.energy_error.unwrap() < 2e-3);
            assert_eq!(r.schwager_poschel, 1.0);
        }
        // A four times smaller h reduces the error.
        assert!(rows[1].r_error < rows[0].r_error && rows[3].r_error < rows[2].r_error);
        let json = serde_json::to_value(&rows).unwrap();
        assert_eq!(json[0]["integrator"], "rk4");
        assert!(json[0]["energy_error"].is_number());
        assert!(table(&rows).contains("reference r(u = 1)"));
        // An unresolvable step is a row with an explanation, not a failure.
        let a = AccuracyArgs {
            min_time: 0.0,
            ..parse("--rho 1e8 --A 0 --u 1 --h 0.05")
        };
        let stiff = super::rows(&a).unwrap();
        assert!(stiff
            .iter()
            .all(|r| r.r.is_none() && r.error.as_deref().unwrap().contains("reduce h")));
        let a = AccuracyArgs {
            min_time: 0.0,
            ..parse("--rho 1e4 --A 0.028 --u 1 --h 0.005")
        };
        let damped = super::rows(&a).unwrap();
        assert!(damped[0].energy_error.is_none() && damped[0].sp_parameter > 1.0);
        // There the series gives r > 1: marked, not shown as an estimate.
        assert!(damped[0].schwager_poschel > 1.0 && !damped[0].sp_in_range);
        let t = table(&damped);
        assert!(
            t.contains("2.340864*") && t.contains("* outside the series' range"),
            "{t}"
        );
        assert!(rows.iter().all(|r| r.sp_in_range) && !table(&rows).contains('*'));
    }

    /// The README work-precision table (ignored: timing-sensitive), and with
    /// `VISCO_OUT=dir` the diagram `dir/work_precision.svg`.
    /// `cargo test --release -p sweep work_precision -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn work_precision_table() {
        let tc = contact_time(1e4, 1.0);
        let n = [10.0, 20.0, 40.0, 80.0, 160.0, 320.0, 640.0];
        let hs: Vec<String> = n.iter().map(|n| format!("{:e}", tc / n)).collect();
        let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for a_visc in ["0.028", "0"] {
            let line = format!("--rho 1e4 --A {a_visc} --u 1 --h {}", hs.join(","));
            let args = AccuracyArgs {
                min_time: 0.2,
                ..parse(&line)
            };
            let rows = rows(&args).unwrap();
            println!(
                "\nrho = 1e4, A = {a_visc}, u = 1 (t_c = {tc:.4e}), reference r = {:.12}",
                rows[0].r_reference
            );
            println!("| scheme | steps/t_c | h | r | error of r | energy error | wall time per collision |");
            println!("|---|---|---|---|---|---|---|");
            for r in &rows {
                println!(
                    "| {} | {:.0} | {:.3e} | {:.8} | {:.2e} | {} | {:.2e} s |",
                    r.integrator,
                    r.steps_per_contact,
                    r.h,
                    r.r.unwrap(),
                    r.r_error.unwrap(),
                    opt(r.energy_error, 2),
                    r.wall_time
                );
            }
            for scheme in ["rk4", "verlet"] {
                let sel: Vec<&Row> = rows.iter().filter(|r| r.integrator == scheme).collect();
                curves.push((
                    format!("{scheme}, A = {a_visc}"),
                    sel.iter()
                        .map(|r| (r.wall_time, r.r_error.unwrap().max(1e-16)))
                        .collect(),
                ));
                let fit: Vec<&&Row> = sel.iter().filter(|r| r.steps_per_contact > 30.0).collect();
                let lx: Vec<f64> = fit.iter().map(|r| r.h.ln()).collect();
                let ly: Vec<f64> = fit.iter().map(|r| r.r_error.unwrap().ln()).collect();
                let k = lx.len() as f64;
                let (mx, my) = (lx.iter().sum::<f64>() / k, ly.iter().sum::<f64>() / k);
                let p = lx
                    .iter()
                    .zip(&ly)
                    .map(|(a, b)| (a - mx) * (b - my))
                    .sum::<f64>()
                    / lx.iter().map(|a| (a - mx).powi(2)).sum::<f64>();
                println!(
                    "observed order of the r error, {scheme}, 40..640 steps per contact: {p:.2}"
                );
            }
        }
        if let Ok(dir) = std::env::var("VISCO_OUT") {
            std::fs::write(format!("{dir}/work_precision.svg"), svg(&curves)).unwrap();
        }
    }

    /// A log-log work-precision diagram: error of r against wall time.
    fn svg(curves: &[(String, Vec<(f64, f64)>)]) -> String {
        let all: Vec<(f64, f64)> = curves.iter().flat_map(|c| c.1.iter().copied()).collect();
        let lx = |v: f64| v.log10();
        let (x0, x1) = (
            all.iter().map(|p| lx(p.0)).fold(f64::MAX, f64::min).floor(),
            all.iter().map(|p| lx(p.0)).fold(f64::MIN, f64::max).ceil(),
        );
        let (y0, y1) = (
            all.iter().map(|p| lx(p.1)).fold(f64::MAX, f64::min).floor(),
            all.iter().map(|p| lx(p.1)).fold(f64::MIN, f64::max).ceil(),
        );
        let px = |v: f64| 70.0 + (lx(v) - x0) / (x1 - x0) * 480.0;
        let py = |v: f64| 340.0 - (lx(v) - y0) / (y1 - y0) * 300.0;
        let mut s = String::from(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="760" height="390" font-family="sans-serif" font-size="12"><rect width="760" height="390" fill="white"/><rect x="70" y="40" width="480" height="300" fill="none" stroke="black"/>"#,
        );
        s.push_str(r#"<text x="310" y="24" text-anchor="middle">Head-on collision, rho = 1e4, u = 1: error of r against wall time (10 to 640 steps per contact)</text>"#);
        for d in (x0 as i32)..=(x1 as i32) {
            s.push_str(&format!(
                r#"<text x="{:.1}" y="356" text-anchor="middle">1e{d}</text>"#,
                70.0 + (d as f64 - x0) / (x1 - x0) * 480.0
            ));
        }
        for d in (y0 as i32)..=(y1 as i32) {
            if d % 2 == 0 {
                s.push_str(&format!(
                    r#"<text x="64" y="{:.1}" text-anchor="end">1e{d}</text>"#,
                    340.0 - (d as f64 - y0) / (y1 - y0) * 300.0 + 4.0
                ));
            }
        }
        s.push_str(
            r#"<text x="310" y="380" text-anchor="middle">wall time per collision [s]</text>"#,
        );
        let colours = ["crimson", "steelblue", "darkorange", "seagreen"];
        let dash = ["", "", "5,3", "5,3"];
        for (k, (name, pts)) in curves.iter().enumerate() {
            let path: Vec<String> = pts
                .iter()
                .map(|p| format!("{:.1},{:.1}", px(p.0), py(p.1)))
                .collect();
            s.push_str(&format!(
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="1.5" stroke-dasharray="{}"/>"#,
                path.join(" "),
                colours[k % 4],
                dash[k % 4]
            ));
            for p in pts {
                s.push_str(&format!(
                    r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{}"/>"#,
                    px(p.0),
                    py(p.1),
                    colours[k % 4]
                ));
            }
            s.push_str(&format!(
                r#"<text x="565" y="{}" fill="{}">{name}</text>"#,
                60 + 18 * k,
                colours[k % 4]
            ));
        }
        s.push_str("</svg>");
        s
    }
}
