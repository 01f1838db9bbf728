//! Late-time growth of a 2D viscoelastic explosion (ignored: minutes of CPU).
//!
//! Reference: for a hard-sphere inelastic explosion, radial momentum
//! conservation gives R ~ t^{1/(D+1)} = t^{1/3} in 2D (physics.md section 8;
//! Pathak, Jabeen, Das, Rajesh, PRL 112, 038001 (2014)), with E ~ t^{-2/3} and
//! N_a ~ t^{2/3}. Viscoelastic restitution grows towards 1 as impacts slow
//! (1 - r ~ u^{1/5}), so deviations at late times are physics, not a bug: this
//! run measures and reports the exponents rather than asserting 1/3.
//!
//! Run: `cargo test --release -p granular-engine --test viscoelastic_explosion_scaling -- --ignored --nocapture`
//! (env `VISCO_SIDE`, `VISCO_TMAX`, `VISCO_SEEDS`, `VISCO_OUT` directory for
//! `explosion_R.csv`, `explosion_R.svg`, `explosion_snapshot.svg`).

use engine::soft::scene::{run_with_state, RunOptions};
use engine::soft::ViscoelasticSpec;
use engine::spec::SampleGrid;
use std::fmt::Write as _;

fn env(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Least-squares slope of log y against log x, with its standard error.
fn loglog_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxx: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    let icpt = my - slope * mx;
    let res: f64 = lx
        .iter()
        .zip(&ly)
        .map(|(a, b)| (b - icpt - slope * a).powi(2))
        .sum();
    let se = (res / (n - 2.0) / sxx).sqrt();
    (slope, se, icpt)
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, (var / n).sqrt())
}

#[test]
#[ignore]
fn explosion_radius_exponent_2d() {
    let side = env("VISCO_SIDE", 300.0);
    let t_max = env("VISCO_TMAX", 5000.0);
    let seeds = env("VISCO_SEEDS", 3.0) as u64;
    let out = std::env::var("VISCO_OUT").unwrap_or_else(|_| "/tmp".into());
    let (t_lo, t_hi) = (env("VISCO_FIT_LO", 100.0), t_max);
    let spec = ViscoelasticSpec::new(
        2,
        side,
        SampleGrid {
            t_max,
            t_first: 0.1,
            samples: 60,
        },
    );
    let mut exps = [vec![], vec![], vec![]];
    let mut mean_r = vec![0.0; 61];
    let mut snapshot = None;
    for seed in 1..=seeds {
        let t0 = std::time::Instant::now();
        let (r, state) =
            run_with_state(&spec, seed, &engine::output::Silent, &RunOptions::default()).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        let sel: Vec<usize> = (0..r.time.len())
            .filter(|&k| r.time[k] >= t_lo && r.time[k] <= t_hi)
            .collect();
        let t: Vec<f64> = sel.iter().map(|&k| r.time[k]).collect();
        for (q, name) in ["R", "Na", "E"].iter().enumerate() {
            let y: Vec<f64> = sel.iter().map(|&k| r.series(name).unwrap()[k]).collect();
            exps[q].push(loglog_fit(&t, &y).0);
        }
        for (m, v) in mean_r.iter_mut().zip(r.series("R").unwrap()) {
            *m += v / seeds as f64;
        }
        println!(
            "seed {seed}: N = {}, steps {}, contacts {}, wall {wall:.1} s, R(t_max) = {:.2}, Na = {}, exponents R {:.4} Na {:.4} E {:.4}; notes {:?}",
            r.n_particles,
            r.events,
            r.collisions,
            r.series("R").unwrap().last().unwrap(),
            r.series("Na").unwrap().last().unwrap(),
            exps[0].last().unwrap(),
            exps[1].last().unwrap(),
            exps[2].last().unwrap(),
            &r.notes[2..]
        );
        if seed == 1 {
            snapshot = Some((r.time.clone(), state));
        }
    }
    for (q, name) in ["R", "Na", "E"].iter().enumerate() {
        let (m, se) = mean_se(&exps[q]);
        println!("{name} ~ t^x over [{t_lo}, {t_hi}]: x = {m:.4} +- {se:.4} (mean +- stderr over {seeds} seeds)");
    }
    let (time, state) = snapshot.unwrap();
    // Local exponent of the mean R over each decade-half window.
    let sel: Vec<usize> = (1..time.len()).filter(|&k| time[k] >= 1.0).collect();
    let mut csv = String::from("t,R_mean\n");
    for &k in &sel {
        writeln!(csv, "{},{}", time[k], mean_r[k]).unwrap();
    }
    std::fs::write(format!("{out}/explosion_R.csv"), &csv).unwrap();
    for w in [(1.0, 10.0), (10.0, 100.0), (100.0, 1000.0), (1000.0, t_max)] {
        let s: Vec<usize> = sel
            .iter()
            .copied()
            .filter(|&k| time[k] >= w.0 && time[k] <= w.1)
            .collect();
        if s.len() > 2 {
            let (a, e, _) = loglog_fit(
                &s.iter().map(|&k| time[k]).collect::<Vec<_>>(),
                &s.iter().map(|&k| mean_r[k]).collect::<Vec<_>>(),
            );
            println!(
                "local exponent of mean R over [{}, {}]: {a:.4} +- {e:.4}",
                w.0, w.1
            );
        }
    }
    // Figure 1: log-log R(t) with the fitted line and a t^{1/3} guide.
    let (lx0, lx1) = (1f64.log10(), t_max.log10());
    let ys: Vec<f64> = sel.iter().map(|&k| mean_r[k].log10()).collect();
    let (ly0, ly1) = (
        ys.iter().cloned().fold(f64::MAX, f64::min) - 0.05,
        ys.iter().cloned().fold(f64::MIN, f64::max) + 0.05,
    );
    let px = |lx: f64| 60.0 + (lx - lx0) / (lx1 - lx0) * 520.0;
    let py = |ly: f64| 340.0 - (ly - ly0) / (ly1 - ly0) * 300.0;
    let mut svg = String::from(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="620" height="400" font-family="sans-serif" font-size="12"><rect width="620" height="400" fill="white"/><rect x="60" y="40" width="520" height="300" fill="none" stroke="black"/>"#,
    );
    for d in (lx0.ceil() as i32)..=(lx1.floor() as i32) {
        write!(
            svg,
            r#"<text x="{}" y="358" text-anchor="middle">1e{d}</text>"#,
            px(d as f64)
        )
        .unwrap();
    }
    let mut ly = (ly0 * 10.0).ceil() / 10.0;
    while ly <= ly1 {
        write!(
            svg,
            r#"<text x="54" y="{}" text-anchor="end">{:.0}</text>"#,
            py(ly) + 4.0,
            10f64.powf(ly)
        )
        .unwrap();
        ly += 0.2;
    }
    for (&k, &y) in sel.iter().zip(&ys) {
        write!(
            svg,
            r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="steelblue"/>"#,
            px(time[k].log10()),
            py(y)
        )
        .unwrap();
    }
    let s: Vec<usize> = sel.iter().copied().filter(|&k| time[k] >= t_lo).collect();
    let (a, e, c) = loglog_fit(
        &s.iter().map(|&k| time[k]).collect::<Vec<_>>(),
        &s.iter().map(|&k| mean_r[k]).collect::<Vec<_>>(),
    );
    let l = |lt: f64| (c + a * lt * std::f64::consts::LN_10) / std::f64::consts::LN_10;
    write!(svg, r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="crimson" stroke-width="1.5"/>"#, px(t_lo.log10()), py(l(t_lo.log10())), px(lx1), py(l(lx1))).unwrap();
    // t^{1/3} guide through the fit at t_lo.
    let g = |lt: f64| l(t_lo.log10()) + (lt - t_lo.log10()) / 3.0;
    write!(svg, r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="gray" stroke-dasharray="5,4"/>"#, px(t_lo.log10()), py(g(t_lo.log10())), px(lx1), py(g(lx1))).unwrap();
    write!(svg, r#"<text x="320" y="24" text-anchor="middle">2D viscoelastic explosion, L = {side}, N = {}, {seeds} seeds: mean R(t)</text><text x="320" y="385" text-anchor="middle">t</text><text x="80" y="60" fill="crimson">fit t &gt;= {t_lo}: R ~ t^{a:.3} (+- {e:.3})</text><text x="80" y="76" fill="gray">dashed: t^(1/3)</text></svg>"#, state.active.len()).unwrap();
    std::fs::write(format!("{out}/explosion_R.svg"), svg).unwrap();
    // Figure 2: snapshot at t_max, active vs resting particles.
    let sc = 560.0 / side;
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="600" height="620" font-family="sans-serif" font-size="12"><rect width="600" height="620" fill="white"/><text x="300" y="16" text-anchor="middle">seed 1 at t = {t_max}: active (red) and resting (gray) particles</text>"#
    );
    for (p, &a) in state.positions.iter().zip(&state.active) {
        write!(
            svg,
            r#"<circle cx="{:.1}" cy="{:.1}" r="{:.2}" fill="{}"/>"#,
            20.0 + p[0] * sc,
            40.0 + p[1] * sc,
            sc.max(0.8),
            if a { "crimson" } else { "#bbb" }
        )
        .unwrap();
    }
    svg.push_str("</svg>");
    std::fs::write(format!("{out}/explosion_snapshot.svg"), svg).unwrap();
}
