//! `sweep bench`: engine throughput on a thermal state (set-up excluded),
//! plus the process's peak resident memory per particle (VmHWM / N), which
//! includes everything the process holds, not only the particle state
//! (the increase over the RSS before the run is reported too).

use engine::spec::{LawSpec, Restitution};
use serde::Serialize;

/// What `sweep bench --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub dim: usize,
    pub n: usize,
    pub phi: f64,
    pub r: f64,
    pub delta: f64,
    /// Tangential restitution when the particles are rough (None: smooth).
    pub beta: Option<f64>,
    pub side: f64,
    pub collisions: u64,
    pub events: u64,
    pub seconds: f64,
    pub setup_seconds: f64,
    pub collisions_per_second: f64,
    /// Peak resident set size / N (bytes).
    pub bytes_per_particle: f64,
    /// Heap bytes per particle of the dynamics state, as the engine counts it.
    pub state_bytes_per_particle: usize,
    pub peak_rss_bytes: u64,
    /// (peak RSS - RSS before the state was built) / N: the process's fixed
    /// ~10 MB (libraries, HDF5) dominate `bytes_per_particle` at small N.
    pub bytes_per_particle_above_baseline: f64,
    /// Whether the engine prefetched (on where the state is at least 1.5x
    /// the L2 cache, `l2_cache_bytes`): rates of runs on either side of that
    /// line differ in kind.
    pub memory_hints: bool,
    pub l2_cache_bytes: usize,
    pub tool: String,
    pub host: String,
}

pub fn run(
    dim: usize,
    n: usize,
    phi: f64,
    r: f64,
    delta: f64,
    beta: Option<f64>,
    collisions: u64,
) -> Result<BenchResult, engine::EngineError> {
    let baseline = crate::provenance::rss_bytes().unwrap_or(0);
    let restitution = Restitution {
        r0: r,
        delta,
        sigma: f64::INFINITY,
    };
    let law = match beta {
        Some(beta) => LawSpec::Rough {
            restitution,
            beta,
            q: if dim == 2 { 0.5 } else { 0.4 },
        },
        None => LawSpec::Smooth(restitution),
    };
    let rep = engine::bench::run(dim, n, phi, law, collisions)?;
    let rss = crate::provenance::peak_rss_bytes().unwrap_or(0);
    Ok(BenchResult {
        dim,
        n: rep.n,
        phi,
        r,
        delta,
        beta,
        side: rep.side,
        collisions: rep.collisions,
        events: rep.events,
        seconds: rep.seconds,
        setup_seconds: rep.setup_seconds,
        collisions_per_second: rep.collisions_per_second(),
        bytes_per_particle: rss as f64 / rep.n.max(1) as f64,
        state_bytes_per_particle: rep.state_bytes_per_particle,
        peak_rss_bytes: rss,
        bytes_per_particle_above_baseline: rss.saturating_sub(baseline) as f64
            / rep.n.max(1) as f64,
        memory_hints: rep.memory_hints,
        l2_cache_bytes: engine::prefetch::l2_cache_bytes(),
        tool: crate::provenance::tool_description(),
        host: crate::provenance::host(),
    })
}
