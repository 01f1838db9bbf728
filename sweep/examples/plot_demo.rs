//! Draws a demonstration figure with `sweep::plot` into the directory given
//! as the first argument (default `/tmp/plot_demo`).
use sweep::plot::{Curve, Figure};

fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/plot_demo".into());
    let mut fig = Figure::new("Free cooling, 2D, φ = 0.1")
        .x_label("t")
        .y_label("T(t)")
        .log_x()
        .log_y();
    for (i, l) in [16.0f64, 32.0, 64.0, 128.0].iter().enumerate() {
        let t: Vec<f64> = (0..80)
            .map(|k| 10f64.powf(-1.0 + k as f64 * 0.07))
            .collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| (1.0 + t).powf(-1.0) * (1.0 + (t / l.powi(2))).powf(-0.6))
            .collect();
        let err: Vec<f64> = y
            .iter()
            .enumerate()
            .map(|(k, y)| y * 0.03 * (1.0 + k as f64 / 20.0) / (i + 1) as f64)
            .collect();
        fig = fig.curve(Curve::new(format!("L = {l}"), t, y).err(err));
    }
    fig = fig.power_law("t⁻¹ (θ = 1)", 1.0, -1.0, (1.0, 1e4));
    let paths = fig.save(format!("{dir}/demo_loglog")).expect("save");
    println!("{paths:?}");
    let x: Vec<f64> = (0..30).map(|k| k as f64 * 0.1).collect();
    let y: Vec<f64> = x.iter().map(|x| (x * 2.0).sin()).collect();
    let e = vec![0.1; x.len()];
    let paths = Figure::new("")
        .x_label("x")
        .y_label("sin 2x")
        .curve(Curve::new("data", x.clone(), y).err(e).markers_only())
        .curve(Curve::new("cos", x.clone(), x.iter().map(|x| x.cos()).collect()).line_only())
        .save(format!("{dir}/demo_lin"))
        .expect("save");
    println!("{paths:?}");
    stress(&dir);
}

/// Figures that exercise the layout: every corner covered (legend goes
/// outside), eight curves, a lin-log axis with a sampled power law.
fn stress(dir: &str) {
    let x: Vec<f64> = (0..40).map(|k| 10f64.powf(k as f64 / 13.0)).collect();
    let mut f = Figure::new("Every corner covered: legend outside")
        .x_label("x")
        .y_label("y")
        .log_x()
        .log_y();
    for i in 0..8 {
        let e = -2.0 + i as f64 * 0.6;
        let y: Vec<f64> = x.iter().map(|x| x.powf(e)).collect();
        f = f.curve(
            Curve::new(format!("exponent {e:.1}"), x.clone(), y.clone())
                .err(y.iter().map(|y| 0.2 * y).collect()),
        );
    }
    println!("{:?}", f.save(format!("{dir}/stress_outside")).unwrap());
    let t: Vec<f64> = (1..30).map(|k| k as f64 * 10.0).collect();
    let y: Vec<f64> = t.iter().map(|t| 5.0 * t.powf(-0.5)).collect();
    let f = Figure::new("")
        .x_label("time t")
        .y_label("R(t)")
        .log_y()
        .curve(
            Curve::new("measured", t.clone(), y.clone())
                .err(vec![0.05; t.len()])
                .markers_only(),
        )
        .power_law("5 t^−0.5", 5.0, -0.5, (10.0, 290.0));
    println!("{:?}", f.save(format!("{dir}/stress_linlog")).unwrap());
}
