//! The `sweep` command line: one subcommand per verb (run, check, status,
//! export, bench, assemble). Errors print as `Error: {:#}` and exit non-zero;
//! machine-readable output (`--json`, `--csv`) goes to stdout, everything
//! else to stderr. Stdout is written through [`sweep::stdout`] (`out!`,
//! `outln!`): when its reader goes away the command stops quietly, status 0.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use sweep::manifest::Manifest;
use sweep::plan::Plan;
use sweep::run::{RunOptions, Shard, WallTime};
use sweep::store::SweepDir;
use sweep::text::counted;
use sweep::{errln, out, outln};

/// Huge pages for the large arrays of a realization (see the module).
#[global_allocator]
static ALLOCATOR: sweep::hugepages::HugePageAlloc = sweep::hugepages::HugePageAlloc;

#[derive(Parser)]
#[command(name = "sweep", version = sweep_version(), about = "Run campaigns of granular-gas simulations from JSON manifests into HDF5 ensembles")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

fn sweep_version() -> &'static str {
    Box::leak(
        sweep::provenance::tool_description()
            .trim_start_matches("sweep ")
            .to_string()
            .into_boxed_str(),
    )
}

#[derive(Args)]
struct OutArg {
    /// Output directory (default: results/<name>/).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// Run (or resume) every job of a manifest and assemble DIR/<name>.h5.
    Run {
        manifest: PathBuf,
        #[command(flatten)]
        out: OutArg,
        /// Worker threads (>= 1). Default: RAYON_NUM_THREADS when set (0: as if
        /// unset), else SLURM_CPUS_PER_TASK, else all cores this process may
        /// use; --jobs overrides both variables. Results are identical for any
        /// number (only the speed changes).
        #[arg(long, value_name = "N", allow_negative_numbers = true,
              value_parser = sweep::args::at_least::<usize>(1, "worker threads"))]
        jobs: Option<usize>,
        /// Discard existing results in the output directory first.
        #[arg(long)]
        fresh: bool,
        /// Run only shard i of n (1-based): every n-th job of the full, ordered job list, skipping finished ones; implies --no-assemble.
        #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
        shard: Option<Shard>,
        /// Do not assemble the ensemble file at the end (see `sweep assemble`).
        #[arg(long)]
        no_assemble: bool,
        /// Plain log lines instead of a progress bar, even on a terminal.
        #[arg(long)]
        plain: bool,
        /// Save a running job's state at most this often (wall time, e.g. 30s, 10m, 2h)
        /// to DIR/checkpoints/; a resumed job continues from its checkpoint.
        #[arg(long, value_name = "TIME", allow_hyphen_values = true)]
        checkpoint_every: Option<WallTime>,
    },
    /// Validate a manifest and print the plan and its estimated cost; runs nothing.
    Check {
        manifest: PathBuf,
        /// Worker threads the wall-time estimate assumes, as `run --jobs N`
        /// (default: the workers `run` would start without --jobs).
        #[arg(long, value_name = "N", allow_negative_numbers = true,
              value_parser = sweep::args::at_least::<usize>(1, "worker threads"))]
        jobs: Option<usize>,
        /// Do not measure the engine's collision rate (use an assumed rate).
        #[arg(long)]
        no_measure: bool,
        /// Print the plan as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// What is done and left, error against run time, seeds for a target error.
    Status {
        /// The sweep's directory, or its manifest (then the directory is
        /// --out, default results/<name>/, as for `run`).
        dir: PathBuf,
        #[command(flatten)]
        out: OutArg,
        /// Relative standard error to reach, e.g. 0.01 (of one observable, see --observable).
        #[arg(long, allow_negative_numbers = true)]
        target_error: Option<f64>,
        /// The observable of --target-error (default: T where stored, else R).
        #[arg(long, requires = "target_error", value_name = "NAME")]
        observable: Option<String>,
        #[arg(long)]
        json: bool,
    },
    /// Print an ensemble file as CSV or JSON on stdout.
    Export {
        file: PathBuf,
        /// Only this point (id or unique prefix).
        #[arg(long)]
        point: Option<String>,
        #[arg(long, conflicts_with = "json")]
        csv: bool,
        #[arg(long)]
        json: bool,
    },
    /// Engine throughput: collisions per second, bytes per particle, set-up time.
    Bench {
        #[arg(long, default_value_t = 3, allow_negative_numbers = true,
              value_parser = sweep::args::count::<usize>(2, 3, "dimensions: disks or spheres"))]
        dim: usize,
        /// Particles (>= 2).
        #[arg(long, default_value_t = 10_000, allow_negative_numbers = true,
              value_parser = sweep::args::at_least::<usize>(2, "particles"))]
        n: usize,
        #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
        phi: f64,
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        r: f64,
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        delta: f64,
        /// Tangential restitution: rough particles (q = 1/2 in 2D, 2/5 in 3D;
        /// -1 runs as smooth, as a scene would).
        #[arg(long, allow_negative_numbers = true)]
        beta: Option<f64>,
        /// Collisions to time (>= 1).
        #[arg(long, default_value_t = 1_000_000, allow_negative_numbers = true,
              value_parser = sweep::args::at_least::<u64>(1, "collisions to time"))]
        collisions: u64,
        #[arg(long)]
        json: bool,
    },
    /// List every manifest key: type, scenes, meaning and unit.
    Keys,
    /// Assemble DIR/<name>.h5 from finished job files (after sharded runs).
    Assemble {
        manifest: PathBuf,
        #[command(flatten)]
        out: OutArg,
    },
    /// Draw one observable of every point (log-log, error bands) as SVG and PNG.
    Plot(sweep::figures::PlotArgs),
    /// Power-law exponent of an observable over a time window, per point, errors from the seeds.
    Fit(sweep::exponents::FitArgs),
    /// Fit the Boudet-Cassagne-Kellay blast law t/t0 = int_0^(R/R0) x^(D/2) e^x dx to R(t).
    Bck(sweep::bck::BckArgs),
    /// Finite-size-scaling collapse of T(t, L): theta and z with bootstrap errors, and plots.
    Collapse(sweep::fss::cli::CollapseArgs),
    /// Viscoelastic head-on collisions: restitution and its error against step and wall time.
    Accuracy(sweep::accuracy::AccuracyArgs),
    /// Run on a Slurm cluster: job arrays of the unfinished jobs, then assembly (docs/cluster.md).
    Slurm(sweep::slurm::SlurmArgs),
}

/// Reads and validates a manifest: both phases, then the plan. Warnings go to stderr.
fn load(path: &Path) -> Result<(String, Plan)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read manifest {}", path.display()))?;
    let m = Manifest::from_json(&text).with_context(|| format!("manifest {}", path.display()))?;
    let plan = Plan::new(&m).with_context(|| format!("manifest {}", path.display()))?;
    for w in &plan.warnings {
        errln!("warning: {w}");
    }
    Ok((text, plan))
}

fn out_dir(out: &OutArg, plan: &Plan) -> SweepDir {
    SweepDir::new(
        out.out
            .clone()
            .unwrap_or_else(|| Path::new("results").join(&plan.name)),
    )
}

fn main() {
    if let Err(e) = real_main().and_then(|()| sweep::stdout::flush()) {
        if sweep::stdout::is_closed(&e) {
            // The reader of stdout went away (`sweep ... | head`): stop quietly.
            return;
        }
        errln!("Error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    let started = std::time::Instant::now();
    if std::env::var_os("SWEEP_TIMING").is_some() {
        // What loading the process cost before `main` (exec, dynamic linking).
        errln!(
            "timing: main entered (process CPU {:.4} s)",
            sweep::provenance::process_cpu_seconds()
        );
    }
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            manifest,
            out,
            jobs,
            fresh,
            shard,
            no_assemble,
            plain,
            checkpoint_every,
        } => {
            let (text, plan) = load(&manifest)?;
            let budget = sweep::memory::check(&plan).map_err(anyhow::Error::msg)?;
            let dir = out_dir(&out, &plan);
            let mut opts = RunOptions {
                fresh,
                shard,
                assemble: !no_assemble && shard.is_none(),
                plain_progress: plain,
                checkpoint_every: checkpoint_every.map(|w| w.0),
                started: Some(started),
                ..Default::default()
            };
            match jobs {
                Some(j) => opts.jobs = j,
                None => {
                    let (j, from) = sweep::run::default_workers().map_err(anyhow::Error::msg)?;
                    if from != sweep::run::FROM_CORES {
                        errln!(
                            "sweep: {} from {from} (--jobs N overrides it)",
                            counted(j, "worker")
                        );
                    }
                    opts.jobs = j;
                }
            }
            let fit = budget.parallel(opts.jobs);
            if fit < opts.jobs {
                errln!(
                    "sweep: running at most {} at once instead of {}: a job needs up to {}; {}",
                    counted(fit, "job"),
                    opts.jobs,
                    engine::spec::human_bytes(budget.largest),
                    budget.available.as_ref().map_or(String::new(), |a| format!(
                        "{} available ({})",
                        a.amount(),
                        a.source
                    ))
                );
                opts.jobs = fit;
            }
            errln!(
                "sweep `{}`: {}, {} -> {}{}",
                plan.name,
                counted(plan.points.len(), "point"),
                counted(plan.jobs.len(), "job"),
                dir.root.display(),
                shard
                    .map(|s| format!(" (shard {}/{})", s.index, s.count))
                    .unwrap_or_default()
            );
            let s = sweep::run::run(&plan, &text, &dir, &opts)?;
            errln!(
                "sweep: {} run now, {} were already finished, {} unfinished; {:.3e} collisions in {:.3} s \
                 on {}",
                counted(s.ran, "job"),
                s.already_finished,
                s.unfinished,
                s.collisions as f64,
                s.wall_seconds,
                counted(s.workers, "worker"),
            );
            if s.ran > 0 {
                errln!(
                    "sweep: outside the engine: {:.1}% of the CPU time ({:.3} of {:.3} s: start-up, planning, \
                     writing, assembly), {:.1}% of the workers' wall time ({:.3} s in the engine of {} x {:.3} s: \
                     also waiting)",
                    100.0 * s.cpu_outside_engine(),
                    s.process_cpu_seconds - s.engine_cpu_seconds,
                    s.process_cpu_seconds,
                    100.0 * s.wall_outside_engine(),
                    s.cpu_seconds,
                    s.workers,
                    s.wall_seconds
                );
            }
            let varying = plan.varying_keys();
            for e in &s.stopped_early {
                let p = &plan.points[e.point];
                let label = p.label(&varying);
                errln!(
                    "sweep: point {}{}: {}",
                    p.id,
                    if label.is_empty() {
                        label
                    } else {
                        format!(" ({label})")
                    },
                    e.describe()
                );
            }
            if s.checkpoints > 0 || s.resumed > 0 {
                errln!(
                    "sweep: {} continued from a checkpoint; {} written in {:.3} s",
                    counted(s.resumed, "job"),
                    counted(s.checkpoints, "checkpoint"),
                    s.checkpoint_seconds
                );
            }
            if let Some(p) = &s.ensemble {
                errln!("sweep: wrote {}", p.display());
            }
            if !s.failed.is_empty() {
                bail!(
                    "{} job(s) failed (messages in {}/jobs/*.failed); first: {}: {}",
                    s.failed.len(),
                    dir.root.display(),
                    s.failed[0].0,
                    s.failed[0].1
                );
            }
            if s.unfinished > 0 && shard.is_none() && !no_assemble {
                bail!(
                    "{} unfinished; rerun to resume",
                    counted(s.unfinished, "job")
                );
            }
        }
        Command::Check {
            manifest,
            jobs,
            no_measure,
            json,
        } => {
            let (_text, plan) = load(&manifest)?;
            let budget = sweep::memory::check(&plan).map_err(anyhow::Error::msg)?;
            // The workers `sweep run` would start with the same --jobs.
            let cores = match jobs {
                Some(j) => (j, "--jobs"),
                None => sweep::run::default_workers().map_err(anyhow::Error::msg)?,
            };
            let rate = if no_measure {
                None
            } else {
                measure_rate(&plan)
            };
            print_check(&plan, rate, &budget, cores, json)?;
        }
        Command::Status {
            dir,
            out,
            target_error,
            observable,
            json,
        } => {
            let (dir, manifest) = if dir.is_file() {
                let (text, plan) = load(&dir)?;
                (out_dir(&out, &plan).root, Some((dir, text)))
            } else if out.out.is_some() {
                bail!(
                    "--out goes with a manifest: `sweep status MANIFEST --out DIR` or `sweep status DIR` \
                     ({} is not a file)",
                    dir.display()
                );
            } else {
                (dir, None)
            };
            if let Some(t) = target_error {
                if !(t > 0.0 && t < 1.0) {
                    bail!("--target-error {t}: give a relative error between 0 and 1, e.g. 0.01");
                }
            }
            let r = sweep::status::status(
                &SweepDir::new(&dir),
                manifest.as_ref().map(|(p, t)| (p.as_path(), t.as_str())),
                target_error,
                observable.as_deref(),
            )
            .map_err(anyhow::Error::msg)?;
            if json {
                outln!("{}", serde_json::to_string_pretty(&r)?)?;
            } else {
                out!("{}", sweep::status::render(&r))?;
                for line in sweep::slurm::status_lines(&dir) {
                    outln!("{line}")?;
                }
            }
        }
        Command::Export {
            file,
            point,
            csv,
            json,
        } => {
            sweep::store::require_ensemble_file(&file)?;
            sweep::status::warn_if_stale(&file);
            let e = sweep::store::read_ensemble(&file)?;
            let pts = sweep::export::select(&e, point.as_deref()).map_err(anyhow::Error::msg)?;
            if let Some(note) = sweep::export::left_out(&pts, csv || !json) {
                errln!("{note}");
            }
            if csv || !json {
                out!("{}", sweep::export::to_csv(&pts))?;
            } else {
                outln!("{}", sweep::export::to_json(&e, &pts))?;
            }
        }
        Command::Bench {
            dim,
            n,
            phi,
            r,
            delta,
            beta,
            collisions,
            json,
        } => {
            let b = sweep::bench::run(dim, n, phi, r, delta, beta, collisions)?;
            if b.collisions < collisions {
                errln!(
                    "sweep bench: stopped after {} events with {} of the {} collisions asked for \
                     (at most {} events per collision): this gas freezes or clusters, so its rate is \
                     that of a cooling state, not of a thermal gas",
                    b.events,
                    b.collisions,
                    collisions,
                    engine::bench::MAX_EVENTS_PER_COLLISION
                );
            }
            if json {
                outln!("{}", serde_json::to_string_pretty(&b)?)?;
            } else {
                outln!(
                    "{}D N = {} phi = {} r = {} delta = {}{}: {} collisions in {:.3} s = {:.4e} collisions/s; \
                     set-up {:.3} s; peak RSS {:.1} MB = {:.0} bytes/particle ({:.0} above the process baseline, \
                     state {} bytes/particle); memory hints {} (L2 cache {} KiB)",
                    b.dim,
                    b.n,
                    b.phi,
                    b.r,
                    b.delta,
                    b.beta.map_or(String::new(), |x| format!(" beta = {x}")),
                    b.collisions,
                    b.seconds,
                    b.collisions_per_second,
                    b.setup_seconds,
                    b.peak_rss_bytes as f64 / 1e6,
                    b.bytes_per_particle,
                    b.bytes_per_particle_above_baseline,
                    b.state_bytes_per_particle,
                    if b.memory_hints { "on" } else { "off" },
                    b.l2_cache_bytes >> 10
                )?;
            }
        }
        Command::Keys => out!("{}", sweep::manifest::describe_keys())?,
        Command::Plot(a) => sweep::figures::run(&a)?,
        Command::Fit(a) => sweep::exponents::run(&a)?,
        Command::Bck(a) => sweep::bck::run(&a)?,
        Command::Collapse(a) => sweep::fss::cli::run(&a)?,
        Command::Accuracy(a) => sweep::accuracy::run(&a)?,
        Command::Slurm(a) => sweep::slurm::run(&a)?,
        Command::Assemble { manifest, out } => {
            let (text, plan) = load(&manifest)?;
            let dir = out_dir(&out, &plan);
            let p = sweep::run::assemble(&plan, &text, &dir)?;
            errln!("sweep: wrote {}", p.display());
        }
    }
    Ok(())
}

/// What a short benchmark of one free-cooling point measured
/// (`engine::bench`, 2e5 collisions): the collision rate without the
/// set-up, and per particle what a job pays besides its collisions: random
/// insertion, and at each sample time a synchronisation and the optional
/// observables. Timing set-up and collisions together on so short a run
/// made the rate 4-9x too low for N ~ 2e5 (found with 3D rough spheres,
/// N = 190 986).
#[derive(Clone, Copy, Debug)]
struct Calibration {
    rate: f64,
    insertion_per_particle: f64,
    sample_per_particle: f64,
}

impl Calibration {
    /// CPU seconds a job of point `p` spends outside its collisions: its
    /// set-up (insertion, or above the insertion limit a lattice melted by
    /// elastic collisions, at the measured rate) and its sample times.
    fn overhead(&self, p: &sweep::plan::Point) -> f64 {
        let engine::SceneSpec::FreeCooling(fc) = &p.spec else {
            return 0.0;
        };
        let n = p.n_particles as f64;
        n * (self.insertion_per_particle + fc.grid.samples as f64 * self.sample_per_particle)
            + melting_collisions(&fc.gas) / self.rate
    }
}

/// Elastic collisions the set-up spends melting a lattice (0 below the
/// insertion limit, where particles are inserted at random).
fn melting_collisions(gas: &engine::spec::GasSpec) -> f64 {
    if gas.phi > engine::init::insertion_limit(gas.dim) {
        engine::scenes::start::lattice_melting_collisions(gas.n_particles()) as f64
    } else {
        0.0
    }
}

fn measure_rate(plan: &Plan) -> Option<Calibration> {
    if plan.scene == sweep::manifest::Scene::Aggregation {
        return measure_aggregation_rate(plan);
    }
    let p = calibration_point(
        plan.points
            .iter()
            .filter(|p| matches!(p.spec, engine::SceneSpec::FreeCooling(_))),
    )?;
    let engine::SceneSpec::FreeCooling(fc) = p.spec else {
        return None;
    };
    let n = fc.gas.n_particles();
    let rep = engine::bench::run_with_extras(fc.gas.dim, n, fc.gas.phi, fc.law, 200_000, fc.extras)
        .ok()?;
    if !(rep.collisions > 1000 && rep.seconds > 0.0) {
        return None;
    }
    let rate = rep.collisions_per_second();
    let insertion = (rep.setup_seconds - melting_collisions(&fc.gas) / rate).max(0.0);
    Some(Calibration {
        rate,
        insertion_per_particle: insertion / n as f64,
        sample_per_particle: rep.sample_seconds / n as f64,
    })
}

/// The point a rate is measured on: the largest that sets up quickly
/// (N <= 2e5), else the smallest.
fn calibration_point<'a>(
    points: impl Iterator<Item = &'a sweep::plan::Point> + Clone,
) -> Option<&'a sweep::plan::Point> {
    points
        .clone()
        .filter(|p| p.n_particles <= 200_000)
        .max_by_key(|p| p.n_particles)
        .or_else(|| points.min_by_key(|p| p.n_particles))
}

/// Aggregation's rate, set-up and samples included: half the merges of one
/// realization of the [`calibration_point`] (growing aggregates collide several times slower than a gas
/// of equal spheres: about 2e5/s against 1e6/s measured for N = 1273 and
/// 5093 in 2D, where the assumed gas rate made `check` 10-40x low).
fn measure_aggregation_rate(plan: &Plan) -> Option<Calibration> {
    let p = calibration_point(plan.points.iter())?;
    let engine::SceneSpec::Aggregation(mut a) = p.spec else {
        return None;
    };
    let half = (a.gas.n_particles() as u64 / 2).max(1);
    a.max_collisions = Some(a.max_collisions.map_or(half, |m| m.min(half)));
    let t0 = std::time::Instant::now();
    let rlz = engine::run(
        &engine::SceneSpec::Aggregation(a),
        0,
        &engine::output::Silent,
    )
    .ok()?;
    let seconds = t0.elapsed().as_secs_f64();
    (rlz.collisions > 100 && seconds > 0.0).then(|| Calibration {
        rate: rlz.collisions as f64 / seconds,
        insertion_per_particle: 0.0,
        sample_per_particle: 0.0,
    })
}

/// Assumed collision rate when not measured (one core of the reference machine).
const ASSUMED_RATE: f64 = 1.0e6;
/// Assumed rate of force-based MD, particle steps per second (one core of
/// the reference machine: 2D about 4e7, 3D about 2e7, measured on explosions
/// whose particles were nearly all moving).
const ASSUMED_PARTICLE_STEP_RATE: f64 = 2.0e7;

/// How many jobs `sweep check`'s time estimate runs at once: `cores` (the
/// workers `sweep run` would start without `--jobs`, [`sweep::run::default_workers`]),
/// unless fewer fit in memory (`in_memory`, [`sweep::memory::Budget::parallel`])
/// or the plan has fewer jobs; with the reason when it is below `cores`.
/// The estimate divided by the cores even when memory let one job run at a
/// time (found by a user audit: "up to 1 such jobs at once" and "about 2
/// min on 2 cores").
fn check_workers(cores: usize, in_memory: usize, jobs: usize) -> (usize, Option<&'static str>) {
    let cores = cores.max(1);
    if in_memory < cores && in_memory <= jobs {
        (in_memory.max(1), Some("as many as fit in memory"))
    } else if jobs < cores {
        (jobs.max(1), Some("the plan has no more"))
    } else {
        (cores, None)
    }
}

fn print_check(
    plan: &Plan,
    calibration: Option<Calibration>,
    budget: &sweep::memory::Budget,
    (cores, cores_from): (usize, &str),
    json: bool,
) -> Result<()> {
    // One scene per manifest, so one unit of work.
    let unit = plan.points[0].spec.work_unit();
    let collisions = unit == "collisions";
    let rate = calibration.map(|c| c.rate);
    let r = rate.unwrap_or(if collisions {
        ASSUMED_RATE
    } else {
        ASSUMED_PARTICLE_STEP_RATE
    });
    let mut total_coll = 0.0;
    let mut overhead = 0.0;
    let mut rows = vec![];
    for p in &plan.points {
        let c = sweep::cost::expected_work(&p.spec);
        total_coll += c * p.seeds.len() as f64;
        if let Some(cal) = calibration {
            overhead += cal.overhead(p) * p.seeds.len() as f64;
        }
        rows.push((p, c));
    }
    let cpu = total_coll / r + overhead;
    let (workers, limited_by) = check_workers(cores, budget.parallel(cores), plan.jobs.len());
    let wall = cpu / workers as f64;
    let (note, may_underestimate) = cost_note(plan.scene);
    if json {
        let (work_key, rate_key) = if collisions {
            ("expected_collisions", "collisions_per_second")
        } else {
            ("expected_particle_steps", "particle_steps_per_second")
        };
        let v = serde_json::json!({
            "name": plan.name,
            "scene": plan.scene.name(),
            "points": rows.iter().map(|(p, c)| serde_json::json!({
                "id": p.id, "params": serde_json::from_str::<serde_json::Value>(&p.params_json).unwrap_or_default(),
                "N": p.n_particles, "seeds": p.seeds, work_key: c,
                "memory_bytes": p.spec.estimated_bytes(),
                "cut_off_reached_at": sweep::cost::cut_off_reached(&p.spec),
            })).collect::<Vec<_>>(),
            "memory_bytes_largest_job": budget.largest,
            "memory_bytes_available": budget.available.as_ref().map(|a| a.bytes),
            "jobs": plan.jobs.len(),
            "work_unit": unit,
            work_key: total_coll,
            rate_key: r,
            "rate_measured": rate.is_some(),
            "setup_and_sample_cpu_seconds": overhead,
            "cpu_seconds": cpu,
            "workers": workers,
            "workers_from": cores_from,
            "workers_limited_by": limited_by,
            "wall_seconds": wall,
            "may_underestimate": may_underestimate,
            "estimate_note": note,
            "warnings": plan.warnings,
        });
        outln!("{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    outln!(
        "sweep `{}` (scene {}): {} points, {} jobs",
        plan.name,
        plan.scene,
        plan.points.len(),
        plan.jobs.len()
    )?;
    let varying = plan.varying_keys();
    let common: Vec<&str> = plan.points[0]
        .params
        .iter()
        .map(|(k, _)| *k)
        .filter(|k| *k != "scene" && !varying.contains(k))
        .collect();
    outln!("  common: {}", plan.points[0].label(&common))?;
    outln!(
        "  {:<16}  {:>8}  {:>5}  {:>14}  parameters",
        "point",
        "N",
        "seeds",
        if collisions {
            "collisions/rlz"
        } else {
            "particle steps/rlz"
        }
    )?;
    for (p, c) in &rows {
        outln!(
            "  {:<16}  {:>8}  {:>5}  {:>14.2e}  {}",
            p.id,
            p.n_particles,
            p.seeds.len(),
            c,
            p.label(&varying)
        )?;
    }
    let overhead_text = match calibration {
        // Aggregation's measured rate includes its set-up and samples.
        Some(_) if plan.scene == sweep::manifest::Scene::Aggregation => {
            ", set-up and sample times included".to_string()
        }
        Some(_) => format!(
            " + {} of set-up and sample times",
            sweep::cost::human_seconds(overhead)
        ),
        None => String::new(),
    };
    let on = if cores_from == sweep::run::FROM_CORES {
        format!("{cores} cores")
    } else {
        format!("{} ({cores_from})", counted(cores, "worker"))
    };
    outln!(
        "estimated cost: {:.2e} {unit} at {:.2e} {unit}/s ({}){overhead_text} = {} CPU, about {} on {on}{}",
        total_coll,
        r,
        if rate.is_some() {
            "measured by a short benchmark"
        } else {
            "assumed"
        },
        sweep::cost::human_seconds(cpu),
        sweep::cost::human_seconds(wall),
        limited_by.map_or(String::new(), |why| format!(
            ", {} at a time ({why})",
            counted(workers, "job")
        ))
    )?;
    outln!("{}", budget.describe())?;
    outln!("  ({note}. `sweep status DIR` extrapolates from finished jobs.)")?;
    let slowed: Vec<String> = rows
        .iter()
        .filter_map(|(p, _)| {
            sweep::cost::cut_off_reached(&p.spec).map(|t| format!("{} (from t = {t:.3e})", p.id))
        })
        .collect();
    if !slowed.is_empty() {
        outln!(
            "  (the cut-off delta: by Haff's law the thermal speed falls below delta before t_max at {} \
             of {} points: {}{}; collisions slower than delta are elastic, so these gases keep \
             colliding and can cost many times the estimate: measured 2.4-7.6x at delta = 0.5 and \
             61x at delta = 5, 3D, phi = 0.02, r = 0.7, t_max = 2e4)",
            slowed.len(),
            rows.len(),
            slowed[..slowed.len().min(3)].join(", "),
            if slowed.len() > 3 { ", ..." } else { "" }
        )?;
    }
    Ok(())
}

/// How far a scene's cost estimate can be trusted (measured where stated),
/// the note under `sweep check`'s cost, and whether the work can be far
/// above it (clustered or otherwise inhomogeneous gases collide more than
/// the count of a homogeneous one): `may_underestimate` in `--json`.
fn cost_note(scene: sweep::manifest::Scene) -> (&'static str, bool) {
    match scene {
        sweep::manifest::Scene::FreeCooling => (
            "kinetic theory without clustering: clustered gases collide far more; measured 50x more at \
             L = 200, r = 0.6, t = 1e4 in 2D",
            true,
        ),
        sweep::manifest::Scene::Aggregation => (
            "one merge per collision, N - 1 at most; measured 1.012e4 for two realizations of N = 5093; \
             the rate is that of the first half of one realization, set-up included",
            false,
        ),
        sweep::manifest::Scene::Explosion => (
            "a rough estimate: about 10 collisions for every particle the front can reach, plus the \
             ambient gas's elastic collisions at lambda > 0. In a gas at rest it can be off by several times \
             either way (measured 4x fewer at r = 0.1, 10x fewer at r = 0.5 in 2D at L = 100, t = 500; \
             2x more at r = 0.1 in 2D at L = 200, t = 5000; the shipped 2D and 3D explosion campaigns took \
             3x and 4x the estimated time); at lambda > 0 the region the \
             blast made inelastic clusters and collides far more than this counts (measured 100x more at \
             lambda = 0.1, r = 0.1; 2D, L = 150, t = 1000, where lambda = 0.03 came out about right)",
            true,
        ),
        sweep::manifest::Scene::ViscoelasticExplosion => (
            "an upper bound: every particle within the front's reach by t_max (max(v0 t, 2d + 7 sqrt(d v0 t)), \
             above every front measured) moving at every step, plus the set-up; particles at rest cost nothing",
            false,
        ),
    }
}
