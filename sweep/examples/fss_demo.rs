//! Collapse a synthetic ensemble with known exponents and draw the plots:
//! `cargo run -p sweep --example fss_demo -- DIR [THETA Z]`.
use sweep::fss::cli::{execute, render_text, CollapseArgs};
use sweep::fss::reader::write_file;
use sweep::fss::synthetic::{generate, SyntheticSpec};

fn main() -> anyhow::Result<()> {
    let mut a = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(a.next().unwrap_or_else(|| "/tmp/fss_demo".into()));
    let theta: f64 = a.next().map(|s| s.parse()).transpose()?.unwrap_or(1.0);
    let z: f64 = a.next().map(|s| s.parse()).transpose()?.unwrap_or(2.0);
    std::fs::create_dir_all(&dir)?;
    let mut spec = SyntheticSpec::new(theta, z);
    spec.params.insert("scene".into(), "synthetic".into());
    spec.params.insert("phi".into(), "0.1".into());
    let series = generate(&spec);
    let points: Vec<_> = series
        .into_iter()
        .map(|s| (format!("L{}", s.l), s))
        .collect();
    let file = dir.join("synthetic.h5");
    write_file(&file, "T", &points)?;
    let args = CollapseArgs::new(vec![file]);
    let t = std::time::Instant::now();
    let reports = execute(&args)?;
    print!("{}", render_text(&reports));
    if std::env::var_os("FSS_JSON").is_some() {
        println!("{}", sweep::fss::cli::render_json(&reports)?);
    }
    eprintln!("({:.2} s)", t.elapsed().as_secs_f64());
    Ok(())
}
