//! Typed, documented parameters of every scene. The sweep crate maps
//! manifest keys one-to-one onto these fields; `validate` is the single
//! source of truth for allowed ranges, and reports every problem at once.

use crate::error::ParamError;
use serde::{Deserialize, Serialize};

/// Velocity-dependent normal restitution (Shinde, Das, Rajesh; Pathak et al. 2014):
/// `r(u) = (1 - r0) exp(-(u/delta)^sigma) + r0`, `u = |v_n|`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Restitution {
    /// Restitution of fast collisions, `0 <= r0 <= 1` (`r` in manifests).
    pub r0: f64,
    /// Cross-over normal speed, `delta >= 0` (units of the initial thermal speed).
    /// `delta = 0` with `r0 < 1` allows inelastic collapse.
    pub delta: f64,
    /// Sharpness of the cross-over, `sigma > 0`; `f64::INFINITY` is the cut-off
    /// model (`r = r0` above delta, elastic below).
    pub sigma: f64,
}

impl Restitution {
    pub const fn constant(r0: f64) -> Self {
        Self {
            r0,
            delta: 0.0,
            sigma: f64::INFINITY,
        }
    }

    /// r(u) for normal impact speed `u >= 0`.
    #[inline]
    pub fn at(&self, u: f64) -> f64 {
        if self.r0 == 1.0 {
            return 1.0;
        }
        if self.sigma.is_infinite() {
            if u > self.delta {
                self.r0
            } else {
                1.0
            }
        } else if self.delta == 0.0 {
            self.r0
        } else {
            (1.0 - self.r0) * (-(u / self.delta).powf(self.sigma)).exp() + self.r0
        }
    }

    pub fn validate(&self, errs: &mut Vec<ParamError>) {
        if !(self.r0.is_finite() && (0.0..=1.0).contains(&self.r0)) {
            errs.push(ParamError::new("r", self.r0, "0 <= r <= 1"));
        }
        if !(self.delta.is_finite() && self.delta >= 0.0) {
            errs.push(ParamError::new("delta", self.delta, "delta >= 0 (finite)"));
        }
        if self.sigma.is_nan() || self.sigma <= 0.0 {
            errs.push(ParamError::new(
                "sigma",
                self.sigma,
                "sigma > 0, or \"inf\" for the cut-off model",
            ));
        }
    }

    /// True when the model can dissipate at arbitrarily small speeds, so that
    /// inelastic collapse is possible.
    pub fn allows_collapse(&self) -> bool {
        self.r0 < 1.0 && self.delta == 0.0
    }
}

/// The collision law of a hard-particle scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum LawSpec {
    /// Smooth inelastic spheres (physics.md section 2).
    Smooth(Restitution),
    /// Rough spheres with tangential restitution (section 3).
    Rough {
        restitution: Restitution,
        /// Tangential restitution, -1 (smooth) ..= 1 (perfectly rough).
        beta: f64,
        /// Reduced moment of inertia I/(m d^2/4), 0 < q <= 2/3 (1/2 disk, 2/5 sphere).
        q: f64,
    },
}

impl LawSpec {
    /// Whether collisions exchange energy with rotation: rough with
    /// beta > -1. At beta = -1 the tangential impulse vanishes (the rough
    /// law is then the smooth one bit for bit, `tests/rough_collision_law.rs`)
    /// and every spin keeps its initial value, so K(t) = K0 for ever: such a
    /// gas runs as smooth particles, without spin arrays and without K(t).
    pub fn couples_rotation(&self) -> bool {
        matches!(self, LawSpec::Rough { beta, .. } if *beta != -1.0)
    }

    /// Rough particles whose rotation is decoupled (beta = -1): asked for as
    /// rough, run as smooth (what the run's note and `check` say).
    pub fn rotation_decoupled(&self) -> bool {
        matches!(self, LawSpec::Rough { .. }) && !self.couples_rotation()
    }

    /// r, delta, sigma, and for rough particles beta and q (free cooling and
    /// `sweep bench`, which ran r = 1.5 or beta = 3 as given).
    pub fn validate(&self, errs: &mut Vec<ParamError>) {
        match self {
            LawSpec::Smooth(r) => r.validate(errs),
            LawSpec::Rough {
                restitution,
                beta,
                q,
            } => {
                restitution.validate(errs);
                if !(beta.is_finite() && (-1.0..=1.0).contains(beta)) {
                    errs.push(ParamError::new("beta", beta, "-1 <= beta <= 1"));
                }
                validate_q(*q, errs);
            }
        }
    }

    /// The law a run uses: rough particles at beta = -1 move as smooth ones
    /// (see [`Self::couples_rotation`]), and are run (and benchmarked) so.
    pub fn as_run(&self) -> LawSpec {
        match *self {
            LawSpec::Rough { restitution, .. } if self.rotation_decoupled() => {
                LawSpec::Smooth(restitution)
            }
            law => law,
        }
    }
}

/// The common setting: N equal spheres of diameter 1 in a periodic box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GasSpec {
    /// Dimension, 2 (disks) or 3 (spheres).
    pub dim: usize,
    /// Box side L in particle diameters, L > 1.
    pub side: f64,
    /// Volume fraction phi = N v_D / L^D.
    pub phi: f64,
}

/// Random close packing: the largest phi a random start is asked to reach.
pub fn close_packing(dim: usize) -> f64 {
    match dim {
        2 => 0.82,
        _ => 0.64,
    }
}

/// Volume of a sphere of diameter 1 in D dimensions.
pub fn unit_sphere_volume(dim: usize) -> f64 {
    match dim {
        1 => 1.0,
        2 => std::f64::consts::PI / 4.0,
        _ => std::f64::consts::PI / 6.0,
    }
}

/// Most particles a hard-particle scene holds: particle indices are 32-bit
/// (`u32::MAX` marks "no partner").
pub const MAX_PARTICLES: usize = u32::MAX as usize - 1;

/// Memory model of one realization (peak resident bytes of a `sweep run`
/// job), measured with `/usr/bin/time` on N = 10^6 runs of every scene on
/// the reference machine and rounded up by 10-25 %: 3D smooth free cooling
/// 226 bytes/particle (phi = 0.2, cells included), 2D 215, rough 3D 266,
/// aggregation 3D 245, 2D explosion 209, 2D free cooling with clusters and
/// velocity distribution 241, viscoelastic 2D 330; a process holds about
/// 17 MB before any state. Used to refuse, before running, a job that
/// cannot fit in the memory available.
pub mod memory {
    /// Bytes per particle of a smooth hard-sphere gas, cells not included (2D, 3D).
    pub const HARD_2D: f64 = 215.0;
    pub const HARD_3D: f64 = 225.0;
    /// Bytes per cell of the event loop's grid (head of a cell list, counting sort).
    pub const PER_CELL: f64 = 8.0;
    /// Extra bytes per particle with spin (rough particles, aggregation with rotation).
    pub const SPIN: f64 = 50.0;
    /// Extra bytes per particle for aggregation (mass, radius, removal flags).
    pub const AGGREGATION: f64 = 30.0;
    /// Extra bytes per particle with cluster statistics and with the velocity distribution.
    pub const CLUSTERS: f64 = 40.0;
    pub const VELOCITY_DISTRIBUTION: f64 = 16.0;
    /// Bytes per particle of the viscoelastic scene, and per cell of its grids.
    pub const SOFT: f64 = 400.0;
    pub const SOFT_PER_CELL: f64 = 32.0;
    /// The process before any state (libraries, HDF5, threads), with margin.
    pub const BASELINE: f64 = 64.0e6;
}

/// Estimated peak memory of one hard-particle realization, in bytes (as f64:
/// absurd sizes must not overflow).
fn hard_sphere_bytes(gas: &GasSpec, extra_per_particle: f64) -> f64 {
    let n = gas.n_particles_f64();
    let per = if gas.dim == 2 {
        memory::HARD_2D
    } else {
        memory::HARD_3D
    };
    // Cells: at most 8 per particle (see `CellGrid::for_particles`), at
    // least one diameter wide.
    let cells = (gas.side.floor().powi(gas.dim as i32))
        .min(crate::geometry::cells::MAX_CELLS_PER_PARTICLE as f64 * n.max(1.0));
    memory::BASELINE + n * (per + extra_per_particle) + cells * memory::PER_CELL
}

/// "2.3 GB", "512 MB": a byte count for messages (decimal units).
pub fn human_bytes(bytes: f64) -> String {
    let units = ["bytes", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut x = bytes;
    let mut k = 0;
    while x >= 1000.0 && k + 1 < units.len() {
        x /= 1000.0;
        k += 1;
    }
    if k == 0 {
        format!("{x:.0} {}", units[0])
    } else {
        format!("{x:.1} {}", units[k])
    }
}

impl GasSpec {
    /// N as a real number (no saturation for absurd boxes).
    pub fn n_particles_f64(&self) -> f64 {
        (self.phi * self.side.powi(self.dim as i32) / unit_sphere_volume(self.dim)).round()
    }

    /// For scenes that start only from random insertion (no lattice start):
    /// phi at most the insertion limit. Checked only when the gas is
    /// otherwise valid (`errs` empty), so one problem gets one message.
    pub fn validate_insertable(&self, scene: &str, why: &str, errs: &mut Vec<ParamError>) {
        let limit = crate::init::insertion_limit(self.dim);
        if errs.is_empty() && self.phi > limit {
            errs.push(ParamError::new(
                "phi",
                self.phi,
                format!("0 < phi <= {limit} for {scene} in {}D ({why})", self.dim),
            ));
        }
    }

    /// For scenes that start dense gases from a lattice (above the
    /// random-insertion limit): the lattice must hold N unit spheres
    /// without overlap, which depends on L as well as phi (a lattice needs
    /// whole cells). Checked only when the gas is otherwise valid.
    pub fn validate_lattice(&self, errs: &mut Vec<ParamError>) {
        let limit = crate::init::insertion_limit(self.dim);
        if !errs.is_empty() || self.phi <= limit {
            return;
        }
        if let Err(nn) = crate::init::lattice_fits(self.dim, self.side, self.n_particles()) {
            errs.push(ParamError::new(
                "phi",
                self.phi,
                format!(
                    "a start this dense (above the random-insertion limit {limit} in {}D) is built \
                     from a lattice (FCC in 3D, staggered rows in 2D), and none holds N = {} in a box \
                     of side L = {} (nearest-neighbour distance {nn:.4} < 1): lower phi or change L",
                    self.dim,
                    self.n_particles(),
                    self.side
                ),
            ));
        }
    }

    /// N = round(phi L^D / v_D).
    pub fn n_particles(&self) -> usize {
        (self.phi * self.side.powi(self.dim as i32) / unit_sphere_volume(self.dim)).round() as usize
    }

    /// Number density N / L^D actually realised.
    pub fn number_density(&self) -> f64 {
        self.n_particles() as f64 / self.side.powi(self.dim as i32)
    }

    /// The phi actually realised after rounding N.
    pub fn realised_phi(&self) -> f64 {
        self.number_density() * unit_sphere_volume(self.dim)
    }

    pub fn validate(&self, errs: &mut Vec<ParamError>) {
        let dim_ok = self.dim == 2 || self.dim == 3;
        if !dim_ok {
            errs.push(ParamError::new(
                "dim",
                self.dim,
                "dim = 2 (disks) or 3 (spheres)",
            ));
        }
        if !(self.side.is_finite() && self.side > 2.0) {
            errs.push(ParamError::new(
                "L",
                self.side,
                "L > 2 particle diameters (finite)",
            ));
        }
        // Found: `"dim": 4` hid `"L": -5` and `"phi": 0.9`. Without a
        // dimension, phi is held to the loosest bound (disks'), and the
        // checks of N, which need one, are left out.
        let phi_dim = if dim_ok { self.dim } else { 2 };
        let cp = close_packing(phi_dim);
        if !(self.phi.is_finite() && self.phi > 0.0 && self.phi < cp) {
            let other = if dim_ok {
                String::new()
            } else {
                format!("; {} in 3D", close_packing(3))
            };
            errs.push(ParamError::new(
                "phi",
                self.phi,
                format!("0 < phi < {cp} (random close packing in {phi_dim}D{other})"),
            ));
        } else if dim_ok && self.side.is_finite() && self.n_particles_f64() > MAX_PARTICLES as f64 {
            let n = self.n_particles_f64();
            let bytes = hard_sphere_bytes(self, 0.0);
            let memory = if bytes.is_finite() {
                format!("about {} of memory", human_bytes(bytes))
            } else {
                "more memory than any machine has".to_string()
            };
            errs.push(ParamError::new(
                "L",
                self.side,
                format!(
                    "at most {MAX_PARTICLES} particles (32-bit particle indices): phi = {} and L = {} \
                     give N = {n:.3e}, which would also need {memory}; lower L or phi",
                    self.phi,
                    crate::error::readable_number(self.side.to_string()),
                ),
            ));
        } else if dim_ok && self.side.is_finite() && self.side > 2.0 && self.n_particles() < 2 {
            errs.push(ParamError::new(
                "phi",
                self.phi,
                format!(
                    "phi * L^D / v_D >= 2 so the box holds at least two particles (L = {})",
                    self.side
                ),
            ));
        }
    }
}

/// Sample times: t = 0, then `samples` times log-spaced from `t_first` to `t_max`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleGrid {
    /// Last sample time, > 0 (natural units: m = d = 1, T(0) = 1).
    pub t_max: f64,
    /// First non-zero sample time, 0 < t_first <= t_max.
    pub t_first: f64,
    /// Number of log-spaced samples after t = 0, >= 1.
    pub samples: usize,
}

impl SampleGrid {
    pub fn times(&self) -> Vec<f64> {
        let mut t = Vec::with_capacity(self.samples + 1);
        t.push(0.0);
        if self.samples == 1 || self.t_first >= self.t_max {
            t.push(self.t_max);
            return t;
        }
        let a = self.t_first.ln();
        let b = self.t_max.ln();
        for k in 0..self.samples {
            let x = a + (b - a) * k as f64 / (self.samples - 1) as f64;
            t.push(if k + 1 == self.samples {
                self.t_max
            } else {
                x.exp()
            });
        }
        t
    }

    pub fn validate(&self, errs: &mut Vec<ParamError>) {
        if !(self.t_max.is_finite() && self.t_max > 0.0) {
            errs.push(ParamError::new("t_max", self.t_max, "t_max > 0 (finite)"));
        }
        if !(self.t_first.is_finite() && self.t_first > 0.0 && self.t_first <= self.t_max) {
            errs.push(ParamError::new(
                "t_first",
                self.t_first,
                format!(
                    "0 < t_first <= t_max (here t_max = {})",
                    crate::error::readable_number(self.t_max.to_string())
                ),
            ));
        } else if self.samples > 1 && self.t_first >= self.t_max {
            // `times` then gives one sample: a file whose `samples`
            // attribute said 5 held t = 0 and t_max only (found by a review).
            errs.push(ParamError::new(
                "t_first",
                self.t_first,
                "t_first < t_max when samples > 1 (t_first = t_max leaves room for one sample: give samples = 1, or a smaller t_first)",
            ));
        }
        if self.samples == 0 || self.samples > 100_000 {
            errs.push(ParamError::new(
                "samples",
                self.samples,
                "1 <= samples <= 100000",
            ));
        }
    }
}

/// Which optional O(N)-per-sample observables to compute.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Extras {
    /// Cluster statistics (boxes of side d, union-find).
    pub clusters: bool,
    /// Velocity distribution of one component and the kurtosis of the speed.
    pub velocity_distribution: bool,
}

/// Free cooling of a homogeneous granular gas (physics.md sections 1-3, 7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FreeCoolingSpec {
    pub gas: GasSpec,
    pub law: LawSpec,
    /// Initial rotational temperature K(0) for rough particles (None: K(0) = T(0) = 1).
    pub k0: Option<f64>,
    pub grid: SampleGrid,
    /// Stop after this many collisions (safety net for campaigns), None = no limit.
    pub max_collisions: Option<u64>,
    pub extras: Extras,
}

impl FreeCoolingSpec {
    pub fn validate(&self) -> Vec<ParamError> {
        let mut errs = vec![];
        self.gas.validate(&mut errs);
        self.gas.validate_lattice(&mut errs);
        self.law.validate(&mut errs);
        validate_k0(self.k0, &mut errs);
        self.grid.validate(&mut errs);
        validate_max_collisions(self.max_collisions, &mut errs);
        errs
    }
}

/// A granular explosion (physics.md section 5): a gas at rest hit by an
/// isotropic impulse at the box centre (2D: four particles along the axes,
/// 3D: six), with smooth inelastic collisions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExplosionSpec {
    /// Box and density (phi up to the random-insertion limit: 0.45 in 2D, 0.25 in 3D).
    pub gas: GasSpec,
    /// Speed of each impulse particle, v0 > 0 (the unit of velocity).
    pub v0: f64,
    /// Normal restitution model (the literature uses delta = 1e-4 v0).
    pub restitution: Restitution,
    /// Ambient temperature variant: the other particles (type E) start with
    /// Gaussian velocities of total variance (lambda v0)^2; E-E collisions
    /// are elastic, a collision with an impulse-born (type I) particle is
    /// inelastic and turns the E particle into I. 0 <= lambda; 0 = at rest.
    pub lambda: f64,
    /// Hopping variant (2D): every `n_check` collisions, each moving particle
    /// with at least 8 neighbours in the 8 surrounding squares whose velocity
    /// relative to the local centre of mass satisfies
    /// (v - v_cm) . v_cm/|v_cm| > kappa |v_cm| leaves the plane. None = off.
    /// kappa >= 0 (finite): see [`KAPPA_RANGE`].
    pub kappa: Option<f64>,
    /// Collisions between two hopping checks, >= 1 (default 100).
    pub n_check: u64,
    pub grid: SampleGrid,
    /// Number of configuration snapshots (positions and activity) to keep,
    /// at log-spaced sample times; 0 keeps none.
    pub snapshots: usize,
    pub max_collisions: Option<u64>,
}

/// How far an explosion front can get from the impulse point by time `t`,
/// for impulse speed `v0` and particles of diameter `d` (in the scene's
/// length unit): max(v0 t, 2 d + 7 sqrt(d v0 t)). Not v0 t alone: early on
/// each contact passes the motion a diameter ahead at once, and the front
/// ran at up to 5.7 v0 in the first collision times; later it falls behind
/// v0 t (R ~ t^(1/2) or slower). Measured (session 12, the farthest moving
/// particle over 2-3 seeds up to t = 60 d/v0): (R - 2d) / sqrt(d v0 t) at
/// most 6.5 for hard disks (phi 0.05-0.4), 4.3 for hard spheres (phi
/// 0.05-0.25), both at r = 1 and 0.5, and 5.4 for viscoelastic disks (A = 0
/// and 0.028, phi 0.1-0.4). For `sweep check`'s warning, not a bound proven.
pub fn explosion_front_reach(v0: f64, t: f64, d: f64) -> f64 {
    let ballistic = v0 * t;
    ballistic.max(d * (2.0 + 7.0 * (ballistic / d).sqrt()))
}

/// How far the front of an inelastic hard-particle blast in a gas at rest
/// can get by time `t` (unit diameter and masses): it soon sweeps the gas
/// up into a shell that keeps its radial momentum, the 2D impulse of the
/// 2D particles at v0 (the snowplough, R ~ t^(1/(D+1)), physics.md section
/// 8), so R^(D+1) = (D+1) P t / (n w_D) with w_D the unit ball's volume,
/// and then, once its front has slowed to about delta, its collisions turn
/// elastic (the cut-off) and it spreads as an elastic blast, t^(2/(D+2)),
/// from there. Measured (session 13: the farthest moving particle of 2
/// seeds, snapshots at log-spaced times to t = 2 x 10^4 - 10^5; delta 10^-4
/// to 10^-2, sigma = 2 and inf, hopping): it stays within
/// 2 + 15 l + C (...)^(1/(D+1)), l the free path through the gas at rest,
/// C = 2.2 up to r = 0.5 and rising to 3.2 at r = 0.9, at phi 0.1 - 0.4 in
/// 2D and 0.1 - 0.2 in 3D (at most 0.80 of it in those runs; a review's
/// 120 realizations reached 0.85 at phi = 0.4, r = 0.9, delta = 10^-2, and
/// 0.92 at phi = 0.45, outside the gate), where the front first outruns
/// the shell's law (t of 10 - 100) and then settles to about 1.6 times the
/// law's radius (r = 0.1). None outside what was measured: r > 0.9 (the
/// blast stays elastic longer), phi < 0.1 (the fastest particles run ahead
/// ballistically for many free paths) or above 0.4 (0.2 in 3D), sigma < 1, or
/// delta > 10^-2 v0.
pub fn inelastic_front_reach(
    gas: &GasSpec,
    restitution: &Restitution,
    v0: f64,
    t: f64,
) -> Option<f64> {
    let r = restitution.r0;
    let measured = r <= 0.9
        && (0.1..=if gas.dim == 2 { 0.4 } else { 0.2 }).contains(&gas.phi)
        && restitution.sigma >= 1.0
        && v0 > 0.0
        && restitution.delta <= 1e-2 * v0;
    if !measured {
        return None;
    }
    let d = gas.dim as f64;
    let n = gas.phi / unit_sphere_volume(gas.dim);
    let ball = unit_sphere_volume(gas.dim) * 2f64.powi(gas.dim as i32);
    let free_path = v0 * crate::theory::impulse_mean_free_time(gas.dim, n, v0, 1.0);
    let c = 2.2 + (r - 0.5).max(0.0) / 0.4;
    let a = c * ((d + 1.0) * 2.0 * d * v0 / (n * ball)).powf(1.0 / (d + 1.0));
    let offset = 2.0 + 15.0 * free_path;
    // The bound's own front speed, a t^(1/(D+1)) / ((D+1) t), comes down to delta at t_delta.
    let t_delta = if restitution.delta > 0.0 {
        (a / ((d + 1.0) * restitution.delta)).powf((d + 1.0) / d)
    } else {
        f64::INFINITY
    };
    Some(if t <= t_delta {
        offset + a * t.powf(1.0 / (d + 1.0))
    } else {
        (offset + a * t_delta.powf(1.0 / (d + 1.0))) * (t / t_delta).powf(2.0 / (d + 2.0))
    })
}

/// "the front can get 26.1 from the impulse point by t_max (...)", with
/// `reach` from [`ExplosionSpec::front_reach`] (or the viscoelastic one)
/// and `ballistic` = v0 t_max: the words the warning of `sweep check` and
/// the start note of both explosion scenes share.
pub fn front_reach_text(reach: f64, ballistic: f64) -> String {
    if reach > ballistic {
        format!(
            "the front can get {reach:.1} from the impulse point by t_max (more than v0 t_max = {ballistic}: \
             early on it outruns v0)"
        )
    } else if reach < ballistic {
        format!(
            "the front of this inelastic blast can get about {reach:.0} from the impulse point by t_max \
             (it sweeps the gas up into a shell, R ~ t^(1/(D+1)))"
        )
    } else {
        format!("the front can get v0 t_max = {ballistic} from the impulse point")
    }
}

/// The start note of both explosion scenes when the front can get beyond
/// `limit`, the distance at which the run stops (see [`front_reach_text`]).
pub fn front_reach_note(reach: f64, ballistic: f64, limit: f64) -> Option<String> {
    (reach > limit).then(|| {
        format!(
            "{}, beyond the distance to the boundary ({limit:.1}): the run stops cleanly if it gets there \
             (the series then end early)",
            front_reach_text(reach, ballistic)
        )
    })
}

impl ExplosionSpec {
    /// How far the front can get by t_max: [`explosion_front_reach`] (unit
    /// diameter), or [`inelastic_front_reach`] where it applies and is
    /// smaller (in a gas at rest: with lambda > 0 the ambient gas's own
    /// motion carries the type-I particles on).
    pub fn front_reach(&self) -> f64 {
        let any = explosion_front_reach(self.v0, self.grid.t_max, 1.0);
        let inelastic = (self.lambda == 0.0)
            .then(|| inelastic_front_reach(&self.gas, &self.restitution, self.v0, self.grid.t_max))
            .flatten();
        inelastic.map_or(any, |r| r.min(any))
    }

    /// How far from the box centre a colliding particle may be before the
    /// front counts as having reached the periodic boundary (a diameter and
    /// a half inside L/2, so no collision across the boundary is missed).
    pub fn boundary_distance(&self) -> f64 {
        0.5 * self.gas.side - 1.5
    }

    /// Whether the kinetic energy E(t) is constant: every collision elastic
    /// (r0 = 1; ambient pairs always are) and nobody leaves (no hopping).
    /// The scene then stores no E, and `check` says so.
    pub fn conserves_energy(&self) -> bool {
        self.restitution.r0 == 1.0 && self.kappa.is_none()
    }

    pub fn validate(&self) -> Vec<ParamError> {
        let mut errs = vec![];
        self.gas.validate(&mut errs);
        self.gas.validate_insertable(
            "explosions",
            "random insertion around the impulse",
            &mut errs,
        );
        if errs.is_empty() && self.gas.n_particles() < 2 * self.gas.dim + 1 {
            errs.push(ParamError::new(
                "L",
                self.gas.side,
                "a box holding more particles than the impulse particles (4 in 2D, 6 in 3D)",
            ));
        }
        if !(self.v0.is_finite() && self.v0 > 0.0) {
            errs.push(ParamError::new("v0", self.v0, "v0 > 0 (finite)"));
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            errs.push(ParamError::new(
                "lambda",
                self.lambda,
                "lambda >= 0 (finite; 0 = gas at rest)",
            ));
        }
        if let Some(k) = self.kappa {
            // kappa < 0 would also remove particles that lag behind the
            // flow of their neighbourhood, which no squeeze pushes out.
            if !(k.is_finite() && k >= 0.0) {
                errs.push(ParamError::new("kappa", k, KAPPA_RANGE));
            }
            if self.gas.dim != 2 {
                errs.push(ParamError::new(
                    "kappa",
                    k,
                    "hopping is defined for dim = 2 only",
                ));
            }
        }
        if self.n_check == 0 {
            errs.push(ParamError::new(
                "n_check",
                self.n_check,
                "n_check >= 1 (collisions between hopping checks)",
            ));
        }
        check_snapshots(self.snapshots, &mut errs);
        self.restitution.validate(&mut errs);
        self.grid.validate(&mut errs);
        validate_max_collisions(self.max_collisions, &mut errs);
        errs
    }
}

/// The allowed hopping thresholds. The rule removes a particle that
/// moves ahead of the mean velocity v_cm of it and its neighbours, along
/// v_cm, by more than kappa |v_cm| (physics.md section 5): at kappa = 0
/// every crowded particle ahead of its neighbourhood's flow leaves, larger
/// kappa asks for more. A negative kappa would remove particles that lag
/// behind the flow too (at kappa <= -1 also ones moving against it), which
/// is no longer a particle squeezed out ahead of its neighbours.
pub const KAPPA_RANGE: &str = "kappa >= 0 (finite; the excess of a particle's velocity over its \
     neighbourhood's mean v_cm, along v_cm, in units of |v_cm|, beyond which it hops; a negative \
     kappa would also remove particles lagging behind the flow)";

/// Ballistic aggregation (physics.md section 4): colliding particles merge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AggregationSpec {
    pub gas: GasSpec,
    /// Track angular momentum of aggregates (K(t) is then produced).
    pub rotation: bool,
    /// Reduced moment of inertia, I = q m a^2, 0 < q <= 2/3 (default 1/2 in 2D, 2/5 in 3D).
    pub q: f64,
    /// Initial rotational temperature with rotation (None: 0, no initial spin).
    pub k0: Option<f64>,
    pub grid: SampleGrid,
    pub max_collisions: Option<u64>,
    /// Cluster statistics here are the aggregates themselves; the velocity
    /// distribution is optional as for free cooling.
    pub extras: Extras,
}

impl AggregationSpec {
    pub fn validate(&self) -> Vec<ParamError> {
        let mut errs = vec![];
        self.gas.validate(&mut errs);
        validate_q(self.q, &mut errs);
        validate_k0(self.k0, &mut errs);
        self.grid.validate(&mut errs);
        validate_max_collisions(self.max_collisions, &mut errs);
        errs
    }
}

/// An optional collision budget of a realization: zero would run nothing.
fn validate_max_collisions(m: Option<u64>, errs: &mut Vec<ParamError>) {
    if m == Some(0) {
        errs.push(ParamError::new(
            "max_collisions",
            0,
            "max_collisions >= 1 (leave it out for no limit)",
        ));
    }
}

/// The reduced moment of inertia of a rough or rotating particle.
fn validate_q(q: f64, errs: &mut Vec<ParamError>) {
    if !(q.is_finite() && q > 0.0 && q <= 2.0 / 3.0) {
        errs.push(ParamError::new(
            "q",
            q,
            "0 < q <= 2/3 (1/2 homogeneous disk, 2/5 sphere)",
        ));
    }
}

/// An optional initial rotational temperature.
fn validate_k0(k0: Option<f64>, errs: &mut Vec<ParamError>) {
    if let Some(k) = k0 {
        if !(k.is_finite() && k >= 0.0) {
            errs.push(ParamError::new("K0", k, "K0 >= 0 (finite)"));
        }
    }
}

/// Every scene the engine runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum SceneSpec {
    FreeCooling(FreeCoolingSpec),
    Aggregation(AggregationSpec),
    Explosion(ExplosionSpec),
    /// Force-based MD of viscoelastic particles (physics.md section 6).
    ViscoelasticExplosion(crate::soft::ViscoelasticSpec),
}

impl SceneSpec {
    /// The sample times of the scene.
    pub fn grid(&self) -> SampleGrid {
        match self {
            SceneSpec::FreeCooling(s) => s.grid,
            SceneSpec::Aggregation(s) => s.grid,
            SceneSpec::Explosion(s) => s.grid,
            SceneSpec::ViscoelasticExplosion(s) => s.grid,
        }
    }

    pub fn validate(&self) -> Vec<ParamError> {
        match self {
            SceneSpec::FreeCooling(s) => s.validate(),
            SceneSpec::Aggregation(s) => s.validate(),
            SceneSpec::Explosion(s) => s.validate(),
            SceneSpec::ViscoelasticExplosion(s) => s.validate(),
        }
    }
}

impl SceneSpec {
    /// What a realization's cost is counted in: "collisions" (event-driven
    /// scenes) or "particle steps" (force-based MD).
    pub fn work_unit(&self) -> &'static str {
        match self {
            SceneSpec::ViscoelasticExplosion(_) => "particle steps",
            _ => "collisions",
        }
    }

    /// Estimated work of one realization, in [`Self::work_unit`], for cost
    /// estimates: for event-driven scenes the number of collisions (free
    /// cooling: the Enskog rate integrated along Haff's law, or for rough
    /// particles along the Huthmann-Zippelius equations), for force-based
    /// MD the particle steps.
    pub fn expected_work(&self) -> f64 {
        match self {
            SceneSpec::FreeCooling(s) => {
                let g = &s.gas;
                let (n, phi) = (g.number_density(), g.realised_phi());
                let omega0 = crate::theory::collision_frequency(g.dim, n, phi, 1.0);
                let t = s.grid.t_max;
                let per_particle = match s.law {
                    LawSpec::Smooth(r) => {
                        let c = crate::theory::haff_rate(g.dim, n, phi, r.r0);
                        if c * t < 1e-9 {
                            omega0 * t
                        } else {
                            omega0 * (2.0 / c) * (1.0 + 0.5 * c * t).ln()
                        }
                    }
                    // Rough particles also cool through the tangential
                    // channel: Haff's law at r0 alone overestimated the
                    // count 3-4x at r0 = 0.99 (study 2b of results/README.md).
                    LawSpec::Rough {
                        restitution,
                        beta,
                        q,
                    } => crate::theory::hz_collisions_per_particle(
                        g.dim,
                        n,
                        phi,
                        (restitution.r0, beta, q),
                        s.k0.unwrap_or(1.0),
                        t,
                    ),
                };
                0.5 * g.n_particles() as f64 * per_particle
            }
            // At most N - 1 merges; the event count is dominated by crossings.
            SceneSpec::Aggregation(s) => s.gas.n_particles() as f64,
            // Inelastic front: N_a ~ t^{D/(D+1)}, a few collisions per active
            // particle per unit time at most; elastic grows faster. A crude
            // upper estimate: every particle reached collides ~ v0 t_max times.
            // The ambient gas (lambda > 0) adds its elastic Enskog collisions
            // at temperature (lambda v0)^2 / D; the cold type-I region then
            // costs more still (README: explosions), which this does not see.
            SceneSpec::Explosion(s) => {
                let g = &s.gas;
                let n = g.n_particles() as f64;
                let reach = (s.v0 * s.grid.t_max).min(n);
                let front = n.min(reach.powi(g.dim as i32)) * 10.0;
                let t_ambient = (s.lambda * s.v0).powi(2) / g.dim as f64;
                let omega = crate::theory::collision_frequency(
                    g.dim,
                    g.number_density(),
                    g.realised_phi(),
                    t_ambient,
                );
                front + 0.5 * n * omega * s.grid.t_max
            }
            // Not collisions but particle steps (`work_unit`).
            SceneSpec::ViscoelasticExplosion(s) => s.expected_particle_steps(),
        }
    }
}

impl SceneSpec {
    /// Estimated peak memory of one realization, in bytes (see [`memory`]).
    pub fn estimated_bytes(&self) -> f64 {
        use memory::*;
        match self {
            SceneSpec::FreeCooling(s) => {
                let spin = s.law.couples_rotation();
                hard_sphere_bytes(
                    &s.gas,
                    if spin { SPIN } else { 0.0 } + extras_bytes(&s.extras),
                )
            }
            SceneSpec::Aggregation(s) => hard_sphere_bytes(
                &s.gas,
                AGGREGATION + if s.rotation { SPIN } else { 0.0 } + extras_bytes(&s.extras),
            ),
            SceneSpec::Explosion(s) => {
                // Snapshots: positions and flags, held by the realization and its job record.
                let snapshots = 2.0
                    * s.snapshots as f64
                    * (8.0 * s.gas.dim as f64 + 1.0)
                    * s.gas.n_particles_f64();
                hard_sphere_bytes(&s.gas, 0.0) + snapshots
            }
            SceneSpec::ViscoelasticExplosion(s) => {
                let n = (s.phi * s.side.powi(s.dim as i32)
                    / crate::soft::spec::particle_volume(s.dim))
                .round();
                let cells = (s.side / 2.0)
                    .floor()
                    .powi(s.dim as i32)
                    .min(crate::geometry::cells::MAX_CELLS_PER_PARTICLE as f64 * n.max(1.0));
                BASELINE + n * SOFT + cells * SOFT_PER_CELL
            }
        }
    }
}

fn extras_bytes(e: &Extras) -> f64 {
    let mut b = 0.0;
    if e.clusters {
        b += memory::CLUSTERS;
    }
    if e.velocity_distribution {
        b += memory::VELOCITY_DISTRIBUTION;
    }
    b
}

/// Snapshots a realization may keep (explosions, hard or viscoelastic).
pub const MAX_SNAPSHOTS: usize = 64;

/// The snapshot count check shared by the explosion scenes.
pub(crate) fn check_snapshots(snapshots: usize, errs: &mut Vec<ParamError>) {
    if snapshots > MAX_SNAPSHOTS {
        errs.push(ParamError::new(
            "snapshots",
            snapshots,
            format!("0 <= snapshots <= {MAX_SNAPSHOTS}"),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_estimates_cover_the_measured_peaks() {
        // Measured peak RSS (bytes/particle, N = 10^6, process baseline
        // included): 3D smooth 243, 2D smooth 232 (see `memory`).
        let fc = |dim: usize, side: f64| {
            SceneSpec::FreeCooling(FreeCoolingSpec {
                gas: GasSpec {
                    dim,
                    side,
                    phi: 0.2,
                },
                law: LawSpec::Smooth(Restitution::constant(0.9)),
                k0: None,
                grid: SampleGrid {
                    t_max: 1.0,
                    t_first: 0.1,
                    samples: 5,
                },
                max_collisions: None,
                extras: Extras::default(),
            })
        };
        let b3 = fc(3, 137.8).estimated_bytes() / 1e6;
        let b2 = fc(2, 1982.0).estimated_bytes() / 1e6;
        assert!((243.0..350.0).contains(&b3), "{b3}");
        assert!((232.0..350.0).contains(&b2), "{b2}");
        // N = 10^10 is refused by name, with the memory it would take.
        let mut e = vec![];
        GasSpec {
            dim: 3,
            side: 2970.0,
            phi: 0.2,
        }
        .validate(&mut e);
        let msg = e[0].to_string();
        assert!(
            msg.starts_with("L = 2970 is out of range: at most 4294967294 particles"),
            "{msg}"
        );
        assert!(
            msg.contains("N = 1.001e10") && msg.contains("2.5 TB of memory"),
            "{msg}"
        );
        assert_eq!(human_bytes(2.5e12), "2.5 TB");
        assert_eq!(human_bytes(512.0), "512 bytes");
    }

    #[test]
    fn restitution_models() {
        let cut = Restitution {
            r0: 0.1,
            delta: 1e-4,
            sigma: f64::INFINITY,
        };
        assert_eq!(cut.at(1e-3), 0.1);
        assert_eq!(cut.at(1e-5), 1.0);
        let smooth = Restitution {
            r0: 0.5,
            delta: 1.0,
            sigma: 2.0,
        };
        assert!((smooth.at(1.0) - (0.5 * (-1.0f64).exp() + 0.5)).abs() < 1e-15);
        assert!((smooth.at(0.0) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn grid_is_log_spaced_with_zero() {
        let g = SampleGrid {
            t_max: 100.0,
            t_first: 0.01,
            samples: 5,
        };
        let t = g.times();
        assert_eq!(t.len(), 6);
        assert_eq!(t[0], 0.0);
        assert!((t[1] - 0.01).abs() < 1e-15 && t[5] == 100.0);
        assert!((t[3] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn gas_validation_names_fields() {
        let mut e = vec![];
        GasSpec {
            dim: 3,
            side: 10.0,
            phi: 0.7,
        }
        .validate(&mut e);
        assert_eq!(e[0].field, "phi");
        assert!(e[0].to_string().contains("0.64"));
    }
}
