//! Helpers shared by the `slurm_*` tests: calling `sweep slurm` through the
//! library (the binary's `slurm` subcommand is wired by the lead), local
//! reference runs, and a bitwise comparison of ensemble data.
#![allow(dead_code)]

use clap::Parser;
use hdf5_metno as h5;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Six tiny 2D free-cooling jobs (L = 10, phi = 0.1, t_max = 2).
pub const TINY: &str = r#"{"name":"slurm_tiny","scene":"free_cooling","dim":2,"L":10,"phi":0.1,"r":0.9,"delta":0.0001,"t_max":2,"seeds":6}"#;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: sweep::slurm::SlurmArgs,
}

pub fn sweep_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_sweep"))
}

/// `sweep slurm ARGS...` (through the library, tasks calling the real binary).
///
/// Retried while the submission lock of `DIR/slurm` reads as held: it is an
/// flock of this process, and a child that another test's thread is
/// spawning at that moment holds a copy of the descriptor until it execs,
/// so the next call can find it held for an instant (seen once in session
/// 17's full test runs; one `sweep slurm` per process never sees it).
pub fn slurm(args: &[&str]) -> anyhow::Result<()> {
    let bin = sweep_bin();
    let mut argv = vec!["sweep-slurm"];
    argv.extend_from_slice(args);
    argv.extend_from_slice(&["--sweep-bin", bin.to_str().unwrap()]);
    let cli = Cli::try_parse_from(argv)?;
    for _ in 0..100 {
        match sweep::slurm::run(&cli.args) {
            Err(e)
                if e.to_string()
                    .contains("another `sweep slurm` is writing a submission") =>
            {
                std::thread::sleep(std::time::Duration::from_millis(20))
            }
            r => return r,
        }
    }
    sweep::slurm::run(&cli.args)
}

/// `sweep run MANIFEST --out DIR` locally; returns stderr.
pub fn run_local(manifest: &Path, out: &Path) -> String {
    let o = Command::new(sweep_bin())
        .arg("run")
        .arg(manifest)
        .arg("--out")
        .arg(out)
        .args(["--jobs", "2", "--plain"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "local run failed: {err}");
    err
}

fn same_dataset(a: &h5::Dataset, b: &h5::Dataset) {
    let name = a.name();
    assert_eq!(a.shape(), b.shape(), "{name}: shapes differ");
    if a.dtype().unwrap().is::<u64>() {
        assert_eq!(
            a.read_raw::<u64>().unwrap(),
            b.read_raw::<u64>().unwrap(),
            "{name} differs"
        );
    } else {
        let x: Vec<u64> = a
            .read_raw::<f64>()
            .unwrap()
            .iter()
            .map(|v| v.to_bits())
            .collect();
        let y: Vec<u64> = b
            .read_raw::<f64>()
            .unwrap()
            .iter()
            .map(|v| v.to_bits())
            .collect();
        assert_eq!(x, y, "{name} differs bitwise");
    }
}

/// Every data dataset of `/points/*` (time, seeds, engine seeds, counts and
/// each observable's mean, stderr, realizations, edges) is bitwise equal;
/// only the volatile `wall_seconds` is skipped. Returns the number compared.
pub fn assert_same_data(a: &Path, b: &Path) -> usize {
    let fa = h5::File::open(a).unwrap_or_else(|e| panic!("{}: {e}", a.display()));
    let fb = h5::File::open(b).unwrap_or_else(|e| panic!("{}: {e}", b.display()));
    let pa = fa.group("points").unwrap();
    let pb = fb.group("points").unwrap();
    assert_eq!(pa.member_names().unwrap(), pb.member_names().unwrap());
    let mut n = 0;
    for ga in pa.groups().unwrap() {
        let id = ga.name().rsplit('/').next().unwrap().to_string();
        let gb = pb.group(&id).unwrap();
        assert_eq!(
            ga.member_names().unwrap(),
            gb.member_names().unwrap(),
            "{id}"
        );
        for da in ga.datasets().unwrap() {
            let short = da.name().rsplit('/').next().unwrap().to_string();
            if short == "wall_seconds" {
                continue;
            }
            same_dataset(&da, &gb.dataset(&short).unwrap());
            n += 1;
        }
        for sa in ga.groups().unwrap() {
            let short = sa.name().rsplit('/').next().unwrap().to_string();
            let sb = gb.group(&short).unwrap();
            assert_eq!(
                sa.member_names().unwrap(),
                sb.member_names().unwrap(),
                "{id}/{short}"
            );
            for da in sa.datasets().unwrap() {
                let leaf = da.name().rsplit('/').next().unwrap().to_string();
                same_dataset(&da, &sb.dataset(&leaf).unwrap());
                n += 1;
            }
        }
    }
    assert!(n > 0, "no datasets compared");
    n
}
