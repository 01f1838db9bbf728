//! The `viscoelastic_explosion` scene: unit-radius particles at rest at
//! volume fraction phi, hit at the box centre by an isotropic impulse
//! (physics.md section 5), interacting by the viscoelastic force of section 6
//! and integrated with a fixed step.
//!
//! ## Cost: resting particles are free
//! A particle is *moving* once it is an impulse particle or has felt a
//! nonzero force; the set only grows. Forces are evaluated for the moving
//! particles and their neighbour-list neighbours (the *evaluation set*), and
//! only those are integrated. This is exact, not an approximation: a particle
//! outside the set is at its initial position with zero velocity and so are
//! all its neighbours, so (the initial state being free of overlaps) its force
//! is exactly zero. When a force evaluation sets a particle moving, its
//! neighbours join the set before the next stage. Pairs of two non-moving
//! particles are skipped for the same reason.
//!
//! ## Determinism
//! Each particle sums its own forces over its neighbours in ascending index
//! order; the pair force is exactly antisymmetric (see [`super::force`]).
//! The parallel evaluation (rayon, above [`RunOptions::parallel_min`]
//! particles) writes one result per particle and all bookkeeping happens
//! serially afterwards, so the output is bitwise identical for any number of
//! threads.
//!
//! ## Blow-up detection
//! After every step: non-finite positions or velocities, or an overlap beyond
//! [`OVERLAP_LIMIT`] (0.2 radii, twice what validation lets a v0 impact
//! reach), stop the run with [`EngineError::Unstable`]. Every
//! [`ENERGY_CHECK_INTERVAL`] steps the mechanical energy (kinetic plus
//! elastic, `(2/5) rho xi^{5/2}` per contact) is compared with its running
//! minimum: the continuous dynamics never increases it for A > 0 (see
//! [`super::force`]), so growth by more than [`DISSIPATIVE_GROWTH_TOLERANCE`]
//! of the initial energy, far above the integration error at an accepted
//! step, is a blow-up. For A = 0 the energy must stay within
//! [`ELASTIC_DRIFT_TOLERANCE`] of its initial value.
//!
//! ## The periodic boundary
//! Observables are taken by minimum image about the impulse point, and a
//! disturbance that gets to L/2 meets its own periodic images. After every
//! step the active particles are checked: once one is farther than
//! [`ViscoelasticSpec::boundary_distance`] (L/2 minus two diameters) from
//! the impulse point, the run stops with [`StopReason::FrontReachedBoundary`]
//! and its series end at the last sample before, as the hard explosion's
//! do; a note says when. The energy is checked first at that step, so a
//! blow-up that flings particles out is still named as one. A note at the
//! start says when the front can get that far by t_max
//! ([`ViscoelasticSpec::front_reach`]; `sweep check` warns too).

use super::force::{Viscoelastic, CONTACT, RADIUS};
use super::headon::{converged_restitution, head_on};
#[cfg(test)]
use super::integrate::Integrator;
use super::integrate::{Dynamics, Stepper};
use super::neighbours::NeighbourList;
use super::spec::{ViscoelasticSpec, OVERLAP_LIMIT};
use crate::checkpoint::{
    exactly, malformed, offer, Checkpoint, CheckpointSink, NoCheckpoints, Reader, Writer,
};
use crate::error::EngineError;
use crate::geometry::vector::{norm2, Vector};
use crate::geometry::{CellGrid, PeriodicBox};
use crate::observe::explosion;
use crate::output::{snapshot_indices, Progress, Realization, Series, Snapshot, StopReason};
use crate::spec::SceneSpec;
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

/// Steps between two progress reports and checkpoint offers.
pub const CHECKPOINT_STEPS: u64 = 1000;
/// Steps between checks of the mechanical energy.
pub const ENERGY_CHECK_INTERVAL: u64 = 50;
/// A > 0: allowed growth of the mechanical energy above its running minimum,
/// as a fraction of the initial energy. Measured at accepted steps (L = 40,
/// defaults, t = 100, ~200 contacts, h = 0.005 and 0.0061 = t_c / 10, both
/// schemes): no growth at all between checks. A blow-up grows exponentially
/// and passes this threshold within a few steps.
pub const DISSIPATIVE_GROWTH_TOLERANCE: f64 = 1e-3;
/// A = 0: allowed relative drift of the (conserved) mechanical energy.
/// Measured drift in the same runs with A = 0: 3.5e-4 (RK4) and 7.9e-4
/// (Verlet) at h = 0.005, 9.4e-4 and 1.5e-3 at t_c / 10; the drift
/// accumulates over collisions, hence the wide margin.
pub const ELASTIC_DRIFT_TOLERANCE: f64 = 0.05;
/// Neighbour-list skin, in radii.
pub const SKIN: f64 = 0.6 * RADIUS;
/// Offset of the impulse particles from the box centre along their axis:
/// neighbouring impulse particles are 1.5 sqrt(2) = 2.12 apart (no overlap).
pub const IMPULSE_OFFSET: f64 = 1.5 * RADIUS;

/// Tuning that does not change results.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    /// Evaluation sets at least this large are evaluated in parallel with
    /// rayon (results are identical either way).
    pub parallel_min: usize,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self { parallel_min: 2048 }
    }
}

/// Runs one realization of the viscoelastic explosion.
///
/// Series: `R` (radius of disturbance), `Na` (active particles: impulse
/// particles and all that have ever overlapped another), `E` (kinetic
/// energy), `Pr` (radial momentum about the impulse point), at `grid.times()`.
/// `collisions` counts contact onsets seen at step states; `events` counts
/// integration steps; `initial_collision_time` is
/// [`ViscoelasticSpec::initial_collision_time`] (kinetic theory).
pub fn run(
    spec: &ViscoelasticSpec,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Realization, EngineError> {
    run_with(spec, seed, progress, &RunOptions::default())
}

/// [`run`] with explicit tuning options.
pub fn run_with(
    spec: &ViscoelasticSpec,
    seed: u64,
    progress: &dyn Progress,
    options: &RunOptions,
) -> Result<Realization, EngineError> {
    run_with_state(spec, seed, progress, options).map(|(r, _)| r)
}

/// The particles at the end of a run (for snapshots: moving vs resting).
#[derive(Clone, Debug, PartialEq)]
pub struct FinalState {
    /// Positions wrapped into the box, `dim` components each.
    pub positions: Vec<Vec<f64>>,
    pub velocities: Vec<Vec<f64>>,
    /// Active (impulse or has overlapped another particle).
    pub active: Vec<bool>,
    /// The impulse point (box centre).
    pub centre: Vec<f64>,
}

/// [`run_with`], also returning the final state.
pub fn run_with_state(
    spec: &ViscoelasticSpec,
    seed: u64,
    progress: &dyn Progress,
    options: &RunOptions,
) -> Result<(Realization, FinalState), EngineError> {
    run_full(spec, seed, progress, options, None, &mut NoCheckpoints)
}

/// [`run`], continuing from `resume` (a checkpoint of this spec and seed)
/// and offering checkpoints to `sink` after every sample and every
/// [`CHECKPOINT_STEPS`] steps. The result is bitwise identical to [`run`]'s.
pub fn run_resumable(
    spec: &ViscoelasticSpec,
    seed: u64,
    progress: &dyn Progress,
    resume: Option<Checkpoint>,
    sink: &mut dyn CheckpointSink,
) -> Result<Realization, EngineError> {
    run_full(spec, seed, progress, &RunOptions::default(), resume, sink).map(|(r, _)| r)
}

fn run_full(
    spec: &ViscoelasticSpec,
    seed: u64,
    progress: &dyn Progress,
    options: &RunOptions,
    resume: Option<Checkpoint>,
    sink: &mut dyn CheckpointSink,
) -> Result<(Realization, FinalState), EngineError> {
    let errs = spec.validate();
    if !errs.is_empty() {
        return Err(EngineError::InvalidParameters(errs));
    }
    match (spec.dim, resume) {
        (2, None) => Scene::<2>::new(spec, seed, options)?.run(progress, sink, seed),
        (2, Some(c)) => Scene::<2>::restore(spec, seed, options, c)?.run(progress, sink, seed),
        (_, None) => Scene::<3>::new(spec, seed, options)?.run(progress, sink, seed),
        (_, Some(c)) => Scene::<3>::restore(spec, seed, options, c)?.run(progress, sink, seed),
    }
}

const MAX_PARTNERS: usize = 12;

/// Contact partners `j > i` of a particle at a step state (ascending).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Partners {
    n: u8,
    j: [u32; MAX_PARTNERS],
}

impl Partners {
    const EMPTY: Self = Self {
        n: 0,
        j: [0; MAX_PARTNERS],
    };
    fn slice(&self) -> &[u32] {
        &self.j[..self.n as usize]
    }
}

#[derive(Clone, Copy)]
struct Eval<const D: usize> {
    force: Vector<D>,
    overlap: f64,
    partners: Partners,
}

/// The particle system as the integrators see it.
struct Soft<const D: usize> {
    bx: PeriodicBox<D>,
    law: Viscoelastic,
    nl: NeighbourList,
    /// Impulse particle or has felt a force (monotone).
    moving: Vec<bool>,
    moving_list: Vec<u32>,
    /// Ever overlapped (or impulse).
    active: Vec<bool>,
    in_eval: Vec<bool>,
    eval: Vec<u32>,
    scratch: Vec<Eval<D>>,
    partners: Vec<Partners>,
    /// The next evaluation is at a step state: count contact onsets.
    record: bool,
    onsets: u64,
    /// Largest overlap of the evaluations since the last reset.
    max_overlap: f64,
    parallel_min: usize,
}

impl<const D: usize> Soft<D> {
    fn force_on(&self, i: usize, x: &[Vector<D>], v: &[Vector<D>]) -> Eval<D> {
        let mut out = Eval {
            force: [0.0; D],
            overlap: 0.0,
            partners: Partners::EMPTY,
        };
        let mi = self.moving[i];
        for &j in self.nl.of(i) {
            let ju = j as usize;
            if !mi && !self.moving[ju] {
                continue; // both at their initial, overlap-free positions
            }
            let d = self.bx.min_image(&x[i], &x[ju]);
            let mut w = [0.0; D];
            for k in 0..D {
                w[k] = v[i][k] - v[ju][k];
            }
            if let Some(p) = self.law.pair(&d, &w) {
                for k in 0..D {
                    out.force[k] += p.force[k];
                }
                out.overlap = out.overlap.max(p.overlap);
                if ju > i && (out.partners.n as usize) < MAX_PARTNERS {
                    out.partners.j[out.partners.n as usize] = j;
                    out.partners.n += 1;
                }
            }
        }
        out
    }

    /// Recomputes the evaluation set from the moving particles.
    fn rebuild_eval(&mut self) {
        for &i in &self.eval {
            self.in_eval[i as usize] = false;
        }
        self.eval.clear();
        for k in 0..self.moving_list.len() {
            let i = self.moving_list[k] as usize;
            self.join(i);
            for n in 0..self.nl.of(i).len() {
                let j = self.nl.of(i)[n] as usize;
                self.join(j);
            }
        }
    }

    #[inline]
    fn join(&mut self, i: usize) {
        if !self.in_eval[i] {
            self.in_eval[i] = true;
            self.eval.push(i as u32);
        }
    }

    fn set_moving(&mut self, i: usize) {
        if !self.moving[i] {
            self.moving[i] = true;
            self.moving_list.push(i as u32);
            self.join(i);
            for n in 0..self.nl.of(i).len() {
                let j = self.nl.of(i)[n] as usize;
                self.join(j);
            }
        }
    }

    /// The largest distance from `centre` of an active particle farther
    /// than `limit`, if any. Every active particle is in the evaluation set
    /// at the end of the step that activated it (the set only grows within
    /// a step), and stays there while it moves; one that never moves keeps
    /// the position it had then. So checking the set at every step state
    /// misses no active particle.
    fn beyond(&self, x: &[Vector<D>], centre: &Vector<D>, limit: f64) -> Option<f64> {
        let far2 = self
            .eval
            .iter()
            .map(|&i| i as usize)
            .filter(|&i| self.active[i])
            .map(|i| norm2(&self.bx.min_image(&x[i], centre)))
            .fold(0.0, f64::max);
        (far2 > limit * limit).then(|| far2.sqrt())
    }

    /// Kinetic plus elastic energy.
    fn mechanical_energy(&self, x: &[Vector<D>], v: &[Vector<D>]) -> f64 {
        let mut e = 0.0;
        for &i in &self.moving_list {
            let i = i as usize;
            e += 0.5 * norm2(&v[i]);
            for &j in self.nl.of(i) {
                let ju = j as usize;
                if self.moving[ju] && ju < i {
                    continue;
                }
                let r2 = norm2(&self.bx.min_image(&x[i], &x[ju]));
                if r2 < CONTACT * CONTACT {
                    e += self.law.potential(CONTACT - r2.sqrt());
                }
            }
        }
        e
    }
}

impl<const D: usize> Soft<D> {
    /// Appends the state that outlives a step to a checkpoint (the
    /// evaluation scratch and the per-step overlap maximum are rebuilt).
    fn save(&self, w: &mut Writer) {
        self.nl.save(w);
        w.bools(&self.moving);
        w.u32s(&self.moving_list);
        w.bools(&self.active);
        w.u32s(&self.eval);
        w.len(self.partners.len());
        for p in &self.partners {
            w.u32s(p.slice());
        }
        w.u64(self.onsets);
    }

    /// The state [`Soft::save`] wrote, for `n` particles.
    fn restore(
        bx: PeriodicBox<D>,
        law: Viscoelastic,
        parallel_min: usize,
        r: &mut Reader,
        n: usize,
    ) -> Result<Self, EngineError> {
        let nl = NeighbourList::restore(r, n)?;
        let moving = exactly(r.bools()?, n, "moving")?;
        let moving_list = r.u32s()?;
        let active = exactly(r.bools()?, n, "active")?;
        let eval = r.u32s()?;
        if moving_list.iter().chain(&eval).any(|&i| i as usize >= n) {
            return Err(malformed("particle index"));
        }
        if r.len(8)? != n {
            return Err(malformed("contact lists"));
        }
        let mut partners = Vec::with_capacity(n);
        for _ in 0..n {
            let j = r.u32s()?;
            if j.len() > MAX_PARTNERS {
                return Err(malformed("contacts"));
            }
            let mut p = Partners::EMPTY;
            p.n = j.len() as u8;
            p.j[..j.len()].copy_from_slice(&j);
            partners.push(p);
        }
        let mut in_eval = vec![false; n];
        for &i in &eval {
            in_eval[i as usize] = true;
        }
        Ok(Self {
            bx,
            law,
            nl,
            moving,
            moving_list,
            active,
            in_eval,
            eval,
            scratch: Vec::new(),
            partners,
            record: false,
            onsets: r.u64()?,
            max_overlap: 0.0,
            parallel_min,
        })
    }
}

impl<const D: usize> Dynamics<D> for Soft<D> {
    fn active(&self) -> &[u32] {
        &self.eval
    }

    fn accelerations(&mut self, x: &[Vector<D>], v: &[Vector<D>], acc: &mut [Vector<D>]) {
        let mut scratch = std::mem::take(&mut self.scratch);
        {
            let this = &*self;
            if this.eval.len() >= this.parallel_min {
                this.eval
                    .par_iter()
                    .map(|&i| this.force_on(i as usize, x, v))
                    .collect_into_vec(&mut scratch);
            } else {
                scratch.clear();
                scratch.extend(this.eval.iter().map(|&i| this.force_on(i as usize, x, v)));
            }
        }
        let record = std::mem::replace(&mut self.record, false);
        let mut newly = Vec::new();
        for (k, r) in scratch.iter().enumerate() {
            let i = self.eval[k] as usize;
            acc[i] = r.force; // unit mass
            if r.overlap > 0.0 {
                self.active[i] = true;
                self.max_overlap = self.max_overlap.max(r.overlap);
            }
            if !self.moving[i] && r.force.iter().any(|&f| f != 0.0) {
                newly.push(i);
            }
            if record {
                let old = self.partners[i];
                let (mut a, b) = (0, old.slice());
                for &j in r.partners.slice() {
                    while a < b.len() && b[a] < j {
                        a += 1;
                    }
                    if a >= b.len() || b[a] != j {
                        self.onsets += 1;
                    }
                }
                self.partners[i] = r.partners;
            }
        }
        self.scratch = scratch;
        let before = self.eval.len();
        for i in newly {
            self.set_moving(i);
        }
        for k in before..self.eval.len() {
            acc[self.eval[k] as usize] = [0.0; D];
        }
    }
}

struct Scene<const D: usize> {
    spec: ViscoelasticSpec,
    soft: Soft<D>,
    stepper: Stepper<D>,
    centre: Vector<D>,
    notes: Vec<String>,
    clock: Clock,
    /// Index of the next sample to take.
    next: usize,
}

/// Where the integration is and what it has recorded so far.
struct Clock {
    /// R, Na, E, Pr.
    series: [Vec<f64>; 4],
    /// Mechanical energy at t = 0 and its running minimum (blow-up checks).
    e0: f64,
    e_min: f64,
    steps: u64,
    /// The step grid restarts at every sample time: t = t_base + k h.
    t_base: f64,
    k: u64,
    t: f64,
    /// Configurations kept so far (wrapped positions, activity).
    snapshots: Vec<Snapshot>,
}

impl Clock {
    fn new(e0: f64) -> Self {
        Self {
            series: Default::default(),
            e0,
            e_min: e0,
            steps: 0,
            t_base: 0.0,
            k: 0,
            t: 0.0,
            snapshots: vec![],
        }
    }

    fn save(&self, w: &mut Writer) {
        for v in &self.series {
            w.f64s(v);
        }
        for x in [self.e0, self.e_min, self.t_base, self.t] {
            w.f64(x);
        }
        for x in [self.steps, self.k] {
            w.u64(x);
        }
        w.len(self.snapshots.len());
        for sn in &self.snapshots {
            w.f64(sn.time);
            w.len(sn.dim);
            w.f64s(&sn.positions);
            w.bools(&sn.active);
        }
    }

    fn restore(r: &mut Reader, samples: usize) -> Result<Self, EngineError> {
        let mut series: [Vec<f64>; 4] = Default::default();
        for v in series.iter_mut() {
            *v = exactly(r.f64s()?, samples, "series")?;
        }
        let [e0, e_min, t_base, t] = [r.f64()?, r.f64()?, r.f64()?, r.f64()?];
        if r.version < 2 {
            r.f64()?; // the previous sample time of the measured collision time
        }
        let [steps, k] = [r.u64()?, r.u64()?];
        if r.version < 2 {
            // Contact onsets at that sample, whether the boundary was noted,
            // the measured initial collision time (now kinetic theory).
            r.u64()?;
            let boundary_noted = r.bool()?;
            r.bool()?;
            r.f64()?;
            if boundary_noted {
                return Err(past_the_boundary());
            }
        }
        let n_snap = r.len(8)?;
        let mut snapshots = Vec::with_capacity(n_snap);
        for _ in 0..n_snap {
            let time = r.f64()?;
            let dim = r.u64()? as usize;
            let positions = r.f64s()?;
            let active = r.bools()?;
            if dim == 0 || positions.len() != dim * active.len() {
                return Err(crate::checkpoint::malformed("snapshot"));
            }
            snapshots.push(Snapshot {
                time,
                dim,
                positions,
                active,
            });
        }
        Ok(Self {
            series,
            e0,
            e_min,
            steps,
            t_base,
            k,
            t,
            snapshots,
        })
    }
}

fn uniform(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

impl<const D: usize> Scene<D> {
    fn new(spec: &ViscoelasticSpec, seed: u64, options: &RunOptions) -> Result<Self, EngineError> {
        let l = spec.side;
        let bx = PeriodicBox::<D>::new(l);
        let n = spec.n_particles();
        let centre = [0.5 * l; D];
        let mut x: Vec<Vector<D>> = Vec::with_capacity(n);
        let mut v: Vec<Vector<D>> = Vec::with_capacity(n);
        for k in 0..D {
            for s in [1.0, -1.0] {
                let mut p = centre;
                p[k] += s * IMPULSE_OFFSET;
                let mut u = [0.0; D];
                u[k] = s * spec.v0;
                x.push(p);
                v.push(u);
            }
        }
        let n_imp = x.len();
        // Random sequential insertion with a cell grid (cells >= one diameter).
        let grid = CellGrid::<D>::for_particles(l, CONTACT, n);
        let mut cells: Vec<Vec<u32>> = vec![Vec::new(); grid.count];
        for (i, p) in x.iter().enumerate() {
            cells[grid.cell_of(p)].push(i as u32);
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let max_attempts = 1000 * n as u64 + 100_000;
        let mut attempts = 0u64;
        while x.len() < n {
            attempts += 1;
            if attempts > max_attempts {
                return Err(EngineError::PackingFailed {
                    n,
                    phi: spec.phi,
                    attempts,
                    remedy: format!(
                        "random insertion gave up after {attempts} attempts; lower phi or enlarge the box (L)"
                    ),
                });
            }
            let mut p = [0.0; D];
            for c in p.iter_mut() {
                *c = uniform(&mut rng) * l;
            }
            let p = bx.wrap(&p);
            let mut free = true;
            grid.for_each_neighbour(grid.cell_of(&p), |c| {
                if free {
                    free = cells[c]
                        .iter()
                        .all(|&j| norm2(&bx.min_image(&p, &x[j as usize])) >= CONTACT * CONTACT);
                }
            });
            if free {
                cells[grid.cell_of(&p)].push(x.len() as u32);
                x.push(p);
                v.push([0.0; D]);
            }
        }
        let nl = NeighbourList::build(&bx, &x, CONTACT, SKIN);
        let mut soft = Soft {
            bx,
            law: Viscoelastic {
                rho: spec.rho,
                a_visc: spec.a_visc,
            },
            nl,
            moving: vec![false; n],
            moving_list: Vec::new(),
            active: vec![false; n],
            in_eval: vec![false; n],
            eval: Vec::new(),
            scratch: Vec::new(),
            partners: vec![Partners::EMPTY; n],
            record: false,
            onsets: 0,
            max_overlap: 0.0,
            parallel_min: options.parallel_min.max(1),
        };
        for i in 0..n_imp {
            soft.active[i] = true;
            soft.set_moving(i);
        }
        let stepper = Stepper::new(spec.integrator, x, v);
        let mut notes = vec![format!(
            "viscoelastic explosion: N = {n} unit-radius particles ({n_imp} impulse), realised phi = {:.6}",
            n as f64 * super::spec::particle_volume(D) / bx.volume()
        )];
        let tc = spec.contact_time();
        let mut note = format!(
            "h = {} resolves the fastest expected contact (v0 = {}, t_c = {tc:.4e}) with {:.1} steps ({})",
            spec.h,
            spec.v0,
            tc / spec.h,
            spec.integrator
        );
        if let (Ok(hr), Ok(rf)) = (
            head_on(spec.rho, spec.a_visc, spec.v0, spec.h, spec.integrator),
            converged_restitution(spec.rho, spec.a_visc, spec.v0),
        ) {
            note.push_str(&format!(
                "; a head-on collision at v0 gives r = {:.6} (converged {:.6})",
                hr.restitution, rf.restitution
            ));
        }
        notes.push(note);
        let limit = spec.boundary_distance();
        notes.extend(crate::spec::front_reach_note(
            spec.front_reach(),
            spec.v0 * spec.grid.t_max,
            limit,
        ));
        let clock = Clock::new(soft.mechanical_energy(&stepper.x, &stepper.v));
        Ok(Self {
            spec: *spec,
            soft,
            stepper,
            centre,
            notes,
            clock,
            next: 0,
        })
    }

    fn checkpoint(&self, seed: u64, next: usize) -> Checkpoint {
        let whole = SceneSpec::ViscoelasticExplosion(self.spec);
        let mut w = Writer::new(&whole, seed, self.clock.t, next, self.soft.onsets);
        self.soft.save(&mut w);
        self.stepper.save(&mut w);
        self.clock.save(&mut w);
        w.strs(&self.notes);
        w.finish()
    }

    /// The scene a [`Scene::checkpoint`] saved.
    fn restore(
        spec: &ViscoelasticSpec,
        seed: u64,
        options: &RunOptions,
        c: Checkpoint,
    ) -> Result<Self, EngineError> {
        let mut r = c.payload(&SceneSpec::ViscoelasticExplosion(*spec), seed)?;
        let n = spec.n_particles();
        let bx = PeriodicBox::<D>::new(spec.side);
        let law = Viscoelastic {
            rho: spec.rho,
            a_visc: spec.a_visc,
        };
        let soft = Soft::restore(bx, law, options.parallel_min.max(1), &mut r, n)?;
        let stepper = Stepper::restore(spec.integrator, &mut r, n)?;
        let next = c.next_sample();
        let clock = Clock::restore(&mut r, next)?;
        let notes = r.strs()?;
        r.finish()?;
        let centre = [0.5 * spec.side; D];
        if c.version() < 2
            && soft
                .beyond(&stepper.x, &centre, spec.boundary_distance())
                .is_some()
        {
            return Err(past_the_boundary());
        }
        Ok(Self {
            spec: *spec,
            soft,
            stepper,
            centre,
            notes,
            clock,
            next,
        })
    }

    fn unstable(&self, t: f64, what: String) -> EngineError {
        EngineError::Unstable {
            time: t,
            what,
            remedy: format!(
                "reduce h (now {}; e.g. to {:.1e}) or use the rk4 integrator",
                self.spec.h,
                0.5 * self.spec.h.min(self.spec.max_step())
            ),
        }
    }

    /// The blow-up check on the mechanical energy at time `t` (a step
    /// state); updates the running minimum.
    fn check_energy(&mut self, t: f64) -> Result<(), EngineError> {
        let (spec, e0) = (self.spec, self.clock.e0);
        let e = self
            .soft
            .mechanical_energy(&self.stepper.x, &self.stepper.v);
        if !e.is_finite() {
            return Err(self.unstable(t, "the energy is not finite".into()));
        }
        let e_min = self.clock.e_min;
        if spec.a_visc > 0.0 {
            if e > e_min + DISSIPATIVE_GROWTH_TOLERANCE * e0 {
                return Err(self.unstable(
                    t,
                    format!(
                        "the mechanical energy grew from {e_min:.6e} to {e:.6e} in a dissipative \
                         system (A = {} > 0)",
                        spec.a_visc
                    ),
                ));
            }
            self.clock.e_min = e_min.min(e);
        } else if (e - e0).abs() > ELASTIC_DRIFT_TOLERANCE * e0 {
            return Err(self.unstable(
                t,
                format!("the energy of an elastic system (A = 0) drifted from {e0:.6e} to {e:.6e}"),
            ));
        }
        Ok(())
    }

    fn run(
        mut self,
        progress: &dyn Progress,
        sink: &mut dyn CheckpointSink,
        seed: u64,
    ) -> Result<(Realization, FinalState), EngineError> {
        let spec = self.spec;
        let times = spec.grid.times();
        let h = spec.h;
        // From E <= E(0).
        let v_bound = (2.0 * spec.n_impulse() as f64).sqrt() * spec.v0;
        // Contact onsets handed to `progress` so far (it takes increments).
        let mut reported = self.soft.onsets;
        let snapshot_at = snapshot_indices(times.len(), spec.snapshots);
        let limit = spec.boundary_distance();
        // Samples taken, and where the front stopped the run (time, distance).
        let mut reached = times.len();
        let mut front = None;
        'samples: for (idx, &ts) in times.iter().enumerate().skip(self.next) {
            while self.clock.t < ts {
                let c = &self.clock;
                let next = c.t_base + (c.k + 1) as f64 * h;
                let dt = if next >= ts { ts - c.t } else { h };
                if self.soft.nl.needs_rebuild(
                    &self.soft.bx,
                    &self.stepper.x,
                    &self.soft.moving_list,
                    v_bound * h,
                ) {
                    let soft = &mut self.soft;
                    soft.nl
                        .update(&soft.bx, &self.stepper.x, &soft.moving, &soft.moving_list);
                    soft.rebuild_eval();
                }
                self.soft.record = true;
                self.soft.max_overlap = 0.0;
                self.stepper.step(&mut self.soft, dt);
                let c = &mut self.clock;
                c.steps += 1;
                if next >= ts {
                    c.t = ts;
                    c.t_base = ts;
                    c.k = 0;
                } else {
                    c.k += 1;
                    c.t = next;
                }
                let (t, steps) = (c.t, c.steps);
                if self.soft.max_overlap > OVERLAP_LIMIT {
                    return Err(self.unstable(
                        t,
                        format!(
                            "an overlap of {:.3} radii exceeds the limit {OVERLAP_LIMIT} (a v0 impact overlaps by \
                             {:.3}): particles are passing through each other",
                            self.soft.max_overlap,
                            super::headon::max_overlap(spec.rho, spec.v0)
                        ),
                    ));
                }
                for &i in &self.soft.eval {
                    let i = i as usize;
                    let ok = self.stepper.x[i]
                        .iter()
                        .chain(self.stepper.v[i].iter())
                        .all(|c| c.is_finite());
                    if !ok {
                        return Err(self.unstable(
                            t,
                            format!("particle {i} has a non-finite position or velocity"),
                        ));
                    }
                }
                // The front is checked at every step state, before any
                // checkpoint of it: the sample being approached, and all
                // later ones, would feel the periodic images, so the series
                // end at the last sample. A blow-up also sends particles
                // flying out, so the energy is checked before that stop too
                // (else it could pass for a clean end).
                let far = self.soft.beyond(&self.stepper.x, &self.centre, limit);
                if steps % ENERGY_CHECK_INTERVAL == 0 || far.is_some() {
                    self.check_energy(t)?;
                }
                if let Some(d) = far {
                    front = Some((t, d));
                    reached = idx;
                    break 'samples;
                }
                if steps % CHECKPOINT_STEPS == 0 {
                    progress.collisions(self.soft.onsets - reported);
                    reported = self.soft.onsets;
                    if progress.cancelled() {
                        return Err(EngineError::Cancelled { time: t });
                    }
                    offer(sink, || self.checkpoint(seed, idx));
                }
            }
            let o = explosion::observe(
                &self.soft.bx,
                &self.centre,
                &self.stepper.x,
                &self.stepper.v,
                &self.soft.active,
            );
            let c = &mut self.clock;
            for (v, x) in c.series.iter_mut().zip([
                o.radius,
                o.n_active as f64,
                o.kinetic_energy,
                o.radial_momentum,
            ]) {
                v.push(x);
            }
            if snapshot_at.contains(&idx) {
                c.snapshots.push(Snapshot {
                    time: ts,
                    dim: D,
                    positions: self
                        .stepper
                        .x
                        .iter()
                        .flat_map(|p| self.soft.bx.wrap(p))
                        .collect(),
                    active: self.soft.active.clone(),
                });
            }
            if idx + 1 < times.len() {
                offer(sink, || self.checkpoint(seed, idx + 1));
            }
        }
        progress.collisions(self.soft.onsets - reported);
        let stop = match front {
            Some((t, d)) => {
                self.notes.push(format!(
                    "the front reached the boundary at t = {t:.4e} (an active particle {d:.2} from the impulse \
                     point, within two diameters of L/2 = {}): series end at sample {reached} of {}",
                    0.5 * spec.side,
                    times.len()
                ));
                StopReason::FrontReachedBoundary
            }
            None => StopReason::Completed,
        };
        let names = ["R", "Na", "E", "Pr"];
        let state = FinalState {
            positions: self
                .stepper
                .x
                .iter()
                .map(|p| self.soft.bx.wrap(p).to_vec())
                .collect(),
            velocities: self.stepper.v.iter().map(|p| p.to_vec()).collect(),
            active: self.soft.active.clone(),
            centre: self.centre.to_vec(),
        };
        let n = self.stepper.x.len();
        let out = Realization {
            time: times[..reached].to_vec(),
            series: names
                .iter()
                .zip(self.clock.series)
                .map(|(name, values)| Series {
                    name: name.to_string(),
                    values,
                })
                .collect(),
            histograms: vec![],
            snapshots: self.clock.snapshots,
            n_particles: n,
            collisions: self.soft.onsets,
            events: self.clock.steps,
            initial_collision_time: spec.initial_collision_time(),
            stop,
            notes: self.notes,
        };
        Ok((out, state))
    }
}

/// A version-1 checkpoint (older build) taken after the front had reached
/// the boundary: that build went on, so the samples it holds after that
/// felt the periodic images. Refused, so the job starts again and stops
/// where this build stops.
fn past_the_boundary() -> EngineError {
    EngineError::Checkpoint(
        "a version-1 checkpoint taken after the front reached the periodic boundary (its later samples \
         felt periodic images)"
            .into(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::Silent;
    use crate::spec::SampleGrid;

    /// Bypasses validation to check the runtime detection on steps the
    /// stiffness check would refuse.
    fn unchecked(spec: &ViscoelasticSpec) -> Result<Realization, EngineError> {
        Scene::<2>::new(spec, 3, &RunOptions::default())?
            .run(&Silent, &mut NoCheckpoints, 3)
            .map(|(r, _)| r)
    }

    /// Also where the blow-up first sends a particle past the boundary
    /// limit (Verlet at h = 0.05): the energy is checked before the front
    /// stops the run, so it does not pass for a clean `FrontReachedBoundary`.
    #[test]
    fn runtime_blow_up_is_caught_and_named() {
        let grid = SampleGrid {
            t_max: 20.0,
            t_first: 0.1,
            samples: 5,
        };
        for (integrator, h) in [
            (Integrator::Rk4, 0.05),
            (Integrator::VelocityVerlet, 0.05),
            (Integrator::Rk4, 0.2),
            (Integrator::VelocityVerlet, 0.2),
        ] {
            let spec = ViscoelasticSpec {
                h,
                integrator,
                ..ViscoelasticSpec::new(2, 30.0, grid)
            };
            assert!(!spec.validate().is_empty());
            match unchecked(&spec) {
                Err(EngineError::Unstable { what, remedy, .. }) => {
                    assert!(remedy.contains("reduce h"), "{remedy}");
                    eprintln!("{integrator} h = {h}: {what}");
                }
                other => panic!("{integrator} h = {h}: expected Unstable, got {other:?}"),
            }
        }
    }
}
