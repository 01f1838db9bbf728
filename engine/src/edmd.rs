//! The event loop of event-driven molecular dynamics for equal hard spheres
//! of unit diameter in a periodic box, generic over the collision law.
//!
//! Each particle holds one collision candidate (partner, time, and the
//! partner's collision counter at prediction) and its next cell-crossing
//! time; the calendar orders particles by the earlier of the two. A
//! collision whose partner has collided since the prediction is stale and
//! triggers a fresh prediction when it reaches the top. A cell crossing does
//! not change a trajectory, so it keeps the candidate and scans only the slab
//! of cells that newly became neighbours. Particles are advanced lazily: an
//! event touches only the particles involved, never all N.

use crate::checkpoint::{exactly, malformed, Checkpoint, Reader, Writer};
use crate::error::EngineError;
use crate::events::predict::{exit_time, pair_time, pair_time_unbranched};
use crate::events::{EventQueue, NO_PARTNER};
use crate::geometry::cells::Neighbourhood;
use crate::geometry::vector::{norm2, scale, sub, Vector};
use crate::geometry::{CellGrid, PeriodicBox};
use crate::laws::{CollisionLaw, Smooth};
use crate::observe::explosion::ScatteringTally;
use crate::output::Progress;
use crate::particles::Particles;
use crate::prefetch::prefetch;
use crate::spec::{Restitution, SceneSpec};

const NIL: u32 = u32::MAX;
/// Collisions within one "burst" window after which the run is declared collapsed.
const COLLAPSE_BURST: u64 = 200_000;
/// Collision rate, in units of the Enskog rate at the current temperature,
/// above which a law that can collapse is declared collapsed.
const COLLAPSE_RATE_FACTOR: f64 = 1000.0;
/// Collisions per particle between two checks of the collision rate.
const RATE_WINDOW_PER_PARTICLE: u64 = 20;

/// What the event loop keeps for one particle besides its kinematics, in
/// one record: handling a particle's event then touches one or two cache
/// lines instead of one per array (a miss each at large N).
#[derive(Clone, Copy, Debug)]
struct EventSlot {
    /// Time of the collision candidate (infinity: none).
    c_time: f64,
    /// Time of the next cell crossing.
    x_time: f64,
    /// Candidate partner (`NO_PARTNER`: none).
    c_partner: u32,
    /// The partner's collision counter when the candidate was predicted.
    c_count: u32,
    /// The cell the particle is linked into.
    cell: u32,
    /// Previous particle in the cell's list.
    prev: u32,
    /// Axis and direction of the next crossing: 2 axis + (dir > 0).
    x_code: u8,
}

impl EventSlot {
    /// Whether the particle's next event is its crossing (ties go to the
    /// crossing), not the collision with its candidate.
    #[inline(always)]
    fn crosses_first(&self) -> bool {
        self.x_time <= self.c_time
    }
}

impl Default for EventSlot {
    fn default() -> Self {
        Self {
            c_time: f64::INFINITY,
            x_time: f64::INFINITY,
            c_partner: NO_PARTNER,
            c_count: 0,
            cell: 0,
            prev: NIL,
            x_code: 0,
        }
    }
}

/// One realization's hard-sphere dynamics.
pub struct Edmd<const D: usize, L: CollisionLaw<D>> {
    pub bx: PeriodicBox<D>,
    pub grid: CellGrid<D>,
    pub p: Particles<D>,
    pub law: L,
    /// Contact distance (diameter 1).
    sigma: f64,
    /// First particle of each cell's list (linked through `Kinematics::link`).
    head: Vec<u32>,
    /// Per-particle event state (the collision counters live in
    /// `Kinematics::stamp`, next to what a neighbour scan reads).
    ev: Vec<EventSlot>,
    queue: EventQueue,
    /// Whether the loop asks for memory ahead: prefetches for upcoming
    /// events (see [`Self::prefetch_upcoming`]) and, in 3D scans, a touch of
    /// each cell's first record (see `scan`). Hints that change no result,
    /// on by default where the state outgrows the L2 cache
    /// ([`crate::prefetch::hints_pay`]).
    pub prefetch: bool,
    /// Current time relative to `origin`.
    now: f64,
    origin: f64,
    pub collisions: u64,
    /// Collisions with at least one active (type I) particle: all of them
    /// unless an explosion's ambient gas moves (lambda > 0), whose own
    /// collisions are not the blast's.
    pub active_collisions: u64,
    pub events: u64,
    /// Cell crossings processed (diagnostics).
    pub crossings: u64,
    /// Collision-burst detector for inelastic collapse.
    burst_start: f64,
    burst_count: u64,
    burst_eps: f64,
    last_pair: (u32, u32),
    /// Enskog collision frequency per particle at T = 1.
    omega0: f64,
    rate_check: bool,
    rate_window_start: f64,
    rate_window_collisions: u64,
    progress_pending: u64,
    /// Events since the last synchronisation (which re-sorts memory by cell).
    events_since_sync: u64,
    /// Stop when a colliding particle is farther than `.1` from `.0` (an
    /// explosion front reaching the periodic boundary).
    pub front_limit: Option<(Vector<D>, f64)>,
    /// Set when `front_limit` stopped the run.
    pub front_reached: bool,
    /// With activity tracking: collisions between two inactive particles are
    /// elastic whatever the law (the ambient gas of an explosion).
    pub ambient_elastic: bool,
    /// Every `.0` collisions, `run_until` returns early (Ok(false) with
    /// `hook_due` set) so a scene can act on the state (hopping).
    pub hook_every: Option<u64>,
    pub hook_due: bool,
    /// Indices of active particles (with activity tracking), in the current
    /// memory order; may hold removed particles, which users skip.
    pub active_list: Vec<u32>,
    /// Particles not removed (aggregation counts down to 1).
    pub alive: usize,
    /// An aggregate reached half the box: the run stops.
    pub aggregate_spans: bool,
    max_radius: f64,
    /// Reduced moment of inertia for merges with rotation.
    pub sticky_q: f64,
    /// Return from `run_until` (Ok(false) with `paused` set) right after
    /// each periodic synchronisation: a safe point for a checkpoint.
    pub pause_at_sync: bool,
    pub paused: bool,
    /// When set (explosions), every collision that involves an active
    /// particle adds the deflection of each particle that was moving before
    /// it; None (the default) costs one branch per collision.
    pub scattering: Option<ScatteringTally>,
}

/// The cell width for a gas of number density `density`: at least the
/// largest diameter, wider in dilute gases, where with cells of one diameter
/// a particle crosses ~mean-free-path cells per collision and crossings
/// dominate. Measured (user CPU time, elastic gases, this project's
/// machine): cells of min(F_D x spacing, mean free path / 2), spacing =
/// density^(-1/D), are 5x faster at n = 0.01 in 2D, 1.7x at phi = 0.05 in 2D,
/// 2.4x at phi = 0.01 in 3D, and change nothing where the free path is
/// shorter than a diameter (phi = 0.2), where one diameter stays best.
pub fn cell_width<const D: usize>(density: f64, max_diameter: f64) -> f64 {
    if density.is_nan() || density <= 0.0 {
        return max_diameter;
    }
    // g2 capped at phi = 0.6: it diverges towards close packing.
    let phi = (density * crate::spec::unit_sphere_volume(D)).min(0.6);
    let free_path = crate::theory::mean_free_path(D, density, phi);
    let occupancy_factor = if D == 2 { 1.5 } else { 1.0 };
    let spacing = density.powf(-1.0 / D as f64);
    max_diameter.max((occupancy_factor * spacing).min(0.5 * free_path))
}

/// One field of every record, as an array (checkpoints store arrays).
fn column<S, T>(records: &[S], field: impl Fn(&S) -> T) -> Vec<T> {
    records.iter().map(field).collect()
}

/// The largest velocity component in magnitude (a cheap speed scale).
#[inline]
fn speed_scale<const D: usize>(v: &Vector<D>) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Events per particle between two re-sorts of particle memory by cell.
const RESORT_EVENTS_PER_PARTICLE: u64 = 40;

/// How many events ahead each stage of [`Edmd::prefetch_upcoming`] looks.
const RECORDS_AHEAD: usize = 3;
const CELLS_AHEAD: usize = 2;
const LISTS_AHEAD: usize = 1;

impl<const D: usize, L: CollisionLaw<D>> Edmd<D, L> {
    /// Builds the calendar for particles at time 0. `time_scale` is a typical
    /// mean free time, used to recognise a collapse (collisions piling up with
    /// no progress of time).
    pub fn new(bx: PeriodicBox<D>, p: Particles<D>, law: L, time_scale: f64) -> Self {
        let max_diameter = p.radius.iter().fold(1.0, |m: f64, r| m.max(2.0 * r));
        let density = p.len() as f64 / bx.side.powi(D as i32);
        let grid =
            CellGrid::for_particles(bx.side, cell_width::<D>(density, max_diameter), p.len());
        let mut s = Self::unscheduled(bx, grid, p, law);
        s.burst_eps = 1e-9 * time_scale.max(1e-300);
        s.omega0 = 1.0 / time_scale.max(1e-300);
        s.max_radius = 0.5 * max_diameter;
        s.sort_by_cell(false);
        s.rebuild_cells(false);
        s.rebuild_active_list();
        s.predict_all();
        s.choose_hints();
        s
    }

    /// Turns the memory hints on where the state outgrows the L2 cache.
    fn choose_hints(&mut self) {
        self.prefetch = crate::prefetch::hints_pay(self.bytes_per_particle() * self.p.len());
    }

    /// The loop at time 0 with nothing predicted, linked or scheduled, and
    /// the scene settings at their defaults.
    fn unscheduled(bx: PeriodicBox<D>, grid: CellGrid<D>, p: Particles<D>, law: L) -> Self {
        let n = p.len();
        let rate_check = law.allows_collapse();
        Self {
            bx,
            grid,
            p,
            law,
            sigma: 1.0,
            head: vec![],
            ev: vec![EventSlot::default(); n],
            queue: EventQueue::new(n, 0.0, 1.0),
            prefetch: false,
            now: 0.0,
            origin: 0.0,
            collisions: 0,
            active_collisions: 0,
            events: 0,
            crossings: 0,
            burst_start: 0.0,
            burst_count: 0,
            burst_eps: 0.0,
            last_pair: (0, 0),
            omega0: 0.0,
            rate_check,
            rate_window_start: 0.0,
            rate_window_collisions: 0,
            progress_pending: 0,
            events_since_sync: 0,
            front_limit: None,
            front_reached: false,
            ambient_elastic: true,
            hook_every: None,
            hook_due: false,
            active_list: vec![],
            alive: n,
            aggregate_spans: false,
            max_radius: 0.5,
            sticky_q: 0.4,
            scattering: None,
            pause_at_sync: false,
            paused: false,
        }
    }

    pub fn len(&self) -> usize {
        self.p.len()
    }

    pub fn is_empty(&self) -> bool {
        self.p.is_empty()
    }

    /// Absolute simulation time.
    pub fn time(&self) -> f64 {
        self.origin + self.now
    }

    /// Reorders particles by cell (a counting sort), so that neighbours are
    /// close in memory: scanning a neighbourhood then touches few cache
    /// lines. Only valid when no events are scheduled (before `predict_all`).
    /// With `keep_cells`, particles keep the cell the event loop has them in
    /// (a particle about to cross sits on a boundary, where recomputing from
    /// its position could disagree with its scheduled crossing).
    fn sort_by_cell(&mut self, keep_cells: bool) {
        let n = self.p.len();
        if self.grid.per_axis == 1 || n < 2 {
            return;
        }
        let mut count = vec![0u32; self.grid.count + 1];
        let cells: Vec<u32> = if keep_cells {
            self.ev.iter().map(|e| e.cell).collect()
        } else {
            self.p
                .kin
                .iter()
                .map(|k| self.grid.cell_of(&self.bx.wrap(&k.pos)) as u32)
                .collect()
        };
        for &c in &cells {
            count[c as usize + 1] += 1;
        }
        for c in 0..self.grid.count {
            count[c + 1] += count[c];
        }
        // (Removed particles keep their place in cell order; they are never linked.)
        let mut order = vec![0u32; n];
        for (i, &c) in cells.iter().enumerate() {
            order[count[c as usize] as usize] = i as u32;
            count[c as usize] += 1;
        }
        drop((cells, count));
        self.p.permute(&order);
        let mut inverse = vec![0u32; n];
        for (k, &i) in order.iter().enumerate() {
            inverse[i as usize] = k as u32;
        }
        let mut done = vec![false; n];
        crate::particles::permute_in_place(&mut self.ev, &order, 1, &mut done);
        for e in &mut self.ev {
            if e.c_partner != NO_PARTNER {
                e.c_partner = inverse[e.c_partner as usize];
            }
        }
    }

    /// Links every particle into its cell: recomputed from (wrapped)
    /// positions, or with `keep_cells` the cells the event loop has them in.
    fn rebuild_cells(&mut self, keep_cells: bool) {
        self.head = vec![NIL; self.grid.count];
        for i in 0..self.p.len() {
            let c = if keep_cells && self.grid.per_axis > 1 {
                self.ev[i].cell as usize
            } else {
                let w = self.bx.wrap(&self.p.kin[i].pos);
                self.p.kin[i].pos = w;
                self.grid.cell_of(&w)
            };
            self.ev[i].cell = c as u32;
            if !self.p.is_removed(i) {
                self.link(i, c);
            }
        }
    }

    #[inline(always)]
    fn link(&mut self, i: usize, c: usize) {
        let h = self.head[c];
        self.p.kin[i].link = h;
        self.ev[i].prev = NIL;
        if h != NIL {
            self.ev[h as usize].prev = i as u32;
        }
        self.head[c] = i as u32;
    }

    #[inline(always)]
    fn unlink(&mut self, i: usize) {
        let c = self.ev[i].cell as usize;
        let (p, n) = (self.ev[i].prev, self.p.kin[i].link);
        if p == NIL {
            self.head[c] = n;
        } else {
            self.p.kin[p as usize].link = n;
        }
        if n != NIL {
            self.ev[n as usize].prev = p;
        }
    }

    /// Predicts every particle's event afresh, then builds a new calendar
    /// whose bucket width is matched to the predicted event rate.
    fn predict_all(&mut self) {
        let n = self.p.len();
        for i in 0..n {
            if self.p.kin[i].vel == [0.0; D] || self.p.is_removed(i) {
                // At rest: it can only be hit, and whoever moves will find it.
                self.ev[i].c_time = f64::INFINITY;
                self.ev[i].c_partner = NO_PARTNER;
                self.ev[i].x_time = f64::INFINITY;
            } else {
                self.predict_events(i);
            }
        }
        self.rebuild_queue();
    }

    /// A new calendar holding every particle's current event, with the
    /// bucket width matched to the present event rate.
    fn rebuild_queue(&mut self) {
        let n = self.p.len();
        let (mut sum, mut count) = (0.0, 0usize);
        for i in 0..n {
            let t = self.ev[i].c_time.min(self.ev[i].x_time);
            if t.is_finite() {
                sum += t - self.now;
                count += 1;
            }
        }
        // About two events per bucket: a particle's next event is typically
        // `mean` ahead, so the system as a whole has one every mean / count.
        let width = if count > 0 {
            2.0 * (sum / count as f64) / count as f64
        } else {
            1.0
        };
        self.queue = EventQueue::new(n, self.now, width.max(1e-300));
        for i in 0..n {
            self.schedule(i);
        }
    }

    /// Earliest collision of `i` (already advanced to `now`, at `ri`) with
    /// the particles of the cells of `nb`, compared against the current
    /// best. At large N every cell head and every first record is a cache
    /// miss; walking the lists cell after cell would take these misses one
    /// after another. So the heads are read first, then (from
    /// where the state outgrows the L2 cache: `Self::prefetch`) the
    /// first record of every non-empty cell is touched (independent loads
    /// the processor overlaps), and only then are the lists walked and the
    /// pair times computed, on records already arriving. Used in 3D only
    /// (see `predict_events`).
    #[inline(always)]
    fn scan(&self, i: usize, ri: &Vector<D>, nb: &Neighbourhood<D>, best: &mut (f64, u32)) {
        // The non-empty cells, compacted without a branch (about two cells
        // in three are empty at phi = 0.2: "empty?" is a coin flip).
        // (32 slots and a masked index: no bounds check per cell.)
        if nb.wraps {
            // Each cell with the code of its periodic image shift.
            let mut cells = [(0u32, 0u8); 32];
            let mut count = 0;
            nb.for_each(|c, code| {
                let h = self.head[c];
                cells[count & 31] = (h, code);
                count += usize::from(h != NIL);
            });
            self.touch_first_records(cells[..count].iter().map(|&(h, _)| h));
            for &(h, code) in &cells[..count] {
                self.scan_list::<true>(i, h, ri, &nb.shift(code), best);
            }
            return;
        }
        let mut heads = [NIL; 32];
        let mut count = 0;
        let mut keep = |h: u32| {
            heads[count & 31] = h;
            count += usize::from(h != NIL);
        };
        if nb.in_rows_of_three() {
            // Most sets: the heads of a row are adjacent, read as one slice
            // (one bounds check per row).
            nb.for_each_row(|first| {
                let row: &[u32; 3] = self.head[first..first + 3].try_into().unwrap();
                row.iter().for_each(|&h| keep(h));
            });
        } else {
            nb.for_each(|c, _| keep(self.head[c]));
        }
        self.touch_first_records(heads[..count].iter().copied());
        for &h in &heads[..count] {
            self.scan_list::<false>(i, h, ri, &[0.0; D], best);
        }
    }

    /// With `Self::prefetch`, a load of the first record of each
    /// list in `heads` (independent loads whose misses overlap; see `scan`).
    #[inline(always)]
    fn touch_first_records(&self, heads: impl Iterator<Item = u32>) {
        if self.prefetch {
            let mut touched = 0u32;
            for h in heads {
                touched ^= self.p.kin[h as usize].link;
            }
            std::hint::black_box(touched);
        }
    }

    /// Earliest collision of `i` (at `ri`) with the particles of the cell
    /// list starting at `h`, whose periodic image is shifted by `shift`,
    /// compared against the current best.
    /// Without `WRAPS` the shift is zero and not added (the same values:
    /// adding +0.0 changes at most the sign of a zero, which no pair time
    /// depends on).
    #[inline(always)]
    fn scan_list<const WRAPS: bool>(
        &self,
        i: usize,
        h: u32,
        ri: &Vector<D>,
        shift: &Vector<D>,
        best: &mut (f64, u32),
    ) {
        // Equal spheres (no radii stored) decided once per list, not per pair.
        if self.p.radius.is_empty() {
            self.scan_list_as::<true, WRAPS>(i, h, ri, shift, best)
        } else {
            self.scan_list_as::<false, WRAPS>(i, h, ri, shift, best)
        }
    }

    /// [`Self::scan_list`] with the contact distance of equal spheres
    /// (`EQUAL`) or from the radii.
    #[inline(always)]
    fn scan_list_as<const EQUAL: bool, const WRAPS: bool>(
        &self,
        i: usize,
        h: u32,
        ri: &Vector<D>,
        shift: &Vector<D>,
        best: &mut (f64, u32),
    ) {
        let vi = self.p.kin[i].vel;
        let mut j = h;
        while j != NIL {
            let ju = j as usize;
            let kj = &self.p.kin[ju];
            if ju != i {
                let mut dr = [0.0; D];
                let dt = self.now - kj.time;
                for k in 0..D {
                    let x = kj.pos[k] + dt * kj.vel[k];
                    dr[k] = ri[k] - if WRAPS { x + shift[k] } else { x };
                }
                let dv = sub(&vi, &kj.vel);
                let contact = if EQUAL {
                    self.sigma
                } else {
                    self.p.radius[i] + self.p.radius[ju]
                };
                let speed = || speed_scale(&vi) + speed_scale(&kj.vel);
                // The same time bit for bit either way. Branch-free pays in
                // 3D (branchy is 11% slower, r = 0.1, N = 10^4) but not in
                // 2D, where the branchy one is faster side by side: 5-9% for
                // r = 0.1 at N = 10^4 (8.6% fewer instructions, 15% more
                // mispredictions), 2-3% elastic at 10^5. A disk has a third
                // of a sphere's neighbours, and in a clustered gas the
                // branches are well predicted.
                let t = if D == 2 {
                    pair_time(&dr, &dv, contact, speed)
                } else {
                    pair_time_unbranched(&dr, &dv, contact, speed)
                };
                if self.now + t < best.0 {
                    *best = (self.now + t, j);
                }
            }
            j = kj.link;
        }
    }

    /// Earliest collision of `i` with anyone when the grid is one cell
    /// (tiny boxes, L < 3 cell widths): all pairs, and for each pair the
    /// 3^D periodic images around the minimum image. In a box this small the
    /// image that collides need not be the nearest one at prediction time
    /// (found with N = 2 at L = 2.5: only the minimum image was tried, and
    /// pairs moving apart in it never collided again); the re-prediction
    /// scheduled by [`Self::predict_crossing`] keeps the images tried valid.
    fn scan_all(&self, i: usize, ri: &Vector<D>, best: &mut (f64, u32)) {
        let vi = self.p.kin[i].vel;
        let side = self.bx.side;
        for (ju, kj) in self.p.kin.iter().enumerate() {
            if ju != i && !self.p.is_removed(ju) {
                let dr0 = self.bx.min_image(ri, &kj.position_at(self.now));
                let dv = sub(&vi, &kj.vel);
                let contact = self.contact(i, ju);
                for m in 0..3usize.pow(D as u32) {
                    let mut dr = dr0;
                    let mut rest = m;
                    for x in dr.iter_mut() {
                        *x += ((rest % 3) as f64 - 1.0) * side;
                        rest /= 3;
                    }
                    let t = pair_time(&dr, &dv, contact, || {
                        speed_scale(&vi) + speed_scale(&kj.vel)
                    });
                    if self.now + t < best.0 {
                        *best = (self.now + t, ju as u32);
                    }
                }
            }
        }
    }

    /// The next cell-crossing of `i` (already advanced to `now`), whose cell
    /// has coordinates `cc`.
    #[inline(always)]
    fn predict_crossing(&mut self, i: usize, cc: &[usize; D]) {
        if self.grid.per_axis == 1 {
            // One cell: no crossings, but a re-prediction once `i` has moved
            // a quarter of the distance (1.5 L - contact) per axis that any
            // image not tried by `scan_all` is away (half of what the pair
            // may move together), so a prediction never misses an image.
            let vmax = self.p.kin[i].vel.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let reach = 0.25 * (1.5 * self.bx.side - 2.0 * self.max_radius);
            self.ev[i].x_time = if vmax > 0.0 {
                self.now + reach / vmax
            } else {
                f64::INFINITY
            };
            return;
        }
        let w = self.grid.width;
        // The earliest exit over the axes, through selects (see `exit_time`).
        let k0 = &self.p.kin[i];
        let mut best = f64::INFINITY;
        let mut code = 0u8;
        for k in 0..D {
            let (t, up) = exit_time(k0.pos[k], k0.vel[k], cc[k] as f64 * w, w);
            let earlier = t < best;
            best = if earlier { t } else { best };
            code = if earlier {
                (2 * k) as u8 + up as u8
            } else {
                code
            };
        }
        self.ev[i].x_time = self.now + best;
        self.ev[i].x_code = code;
    }

    #[inline(always)]
    fn schedule(&mut self, i: usize) {
        let t = self.ev[i].c_time.min(self.ev[i].x_time);
        self.queue.set(i, t);
    }

    /// Full prediction of particle `i`: every neighbour cell, and the crossing.
    fn predict_full(&mut self, i: usize) {
        self.predict_events(i);
        self.schedule(i);
    }

    /// The collision candidate and crossing of `i` from a scan of its whole
    /// neighbourhood, without touching the calendar.
    fn predict_events(&mut self, i: usize) {
        self.p.advance(i, self.now);
        let ri = self.p.kin[i].pos;
        let mut best = (f64::INFINITY, NO_PARTNER);
        // Decoded once, for the neighbourhood and the crossing.
        let cc = self.grid.coords(self.ev[i].cell as usize);
        if self.grid.per_axis == 1 {
            self.scan_all(i, &ri, &mut best);
        } else {
            if D == 2 {
                // Nine cells (three for a crossing) are walked directly: the
                // batching of `scan` costs more than it saves on so few
                // (measured: 2D 8-16% faster, where crossings outnumber
                // collisions 2.5 to 1; in 3D batching is 5-10% faster). The
                // fixed 3 x 3 loops of `for_each_neighbour_image` also beat
                // `Neighbourhood`'s general ones here (9% in 2D).
                self.grid
                    .for_each_neighbour_image(&cc, self.bx.side, |nc, sh| {
                        self.scan_list::<true>(i, self.head[nc], &ri, sh, &mut best)
                    });
            } else {
                let nb = self.grid.neighbourhood(&cc, self.bx.side);
                self.scan(i, &ri, &nb, &mut best);
            }
        }
        self.set_candidate(i, best);
        self.predict_crossing(i, &cc);
    }

    #[inline(always)]
    fn set_candidate(&mut self, i: usize, best: (f64, u32)) {
        self.ev[i].c_time = best.0;
        self.ev[i].c_partner = best.1;
        if best.1 != NO_PARTNER {
            self.ev[i].c_count = self.p.kin[best.1 as usize].stamp;
        }
    }

    #[inline(always)]
    fn candidate_valid(&self, i: usize) -> bool {
        let j = self.ev[i].c_partner;
        j == NO_PARTNER || self.ev[i].c_count == self.p.kin[j as usize].stamp
    }

    fn cross(&mut self, i: usize) {
        if self.grid.per_axis == 1 {
            // The re-prediction of a one-cell grid (see `predict_crossing`).
            self.predict_full(i);
            return;
        }
        self.p.advance(i, self.now);
        let code = self.ev[i].x_code as usize;
        let axis = code / 2;
        let dir: i32 = if code % 2 == 1 { 1 } else { -1 };
        let n = self.grid.per_axis;
        let mut cc = self.grid.coords(self.ev[i].cell as usize);
        if dir > 0 {
            if cc[axis] == n - 1 {
                cc[axis] = 0;
                self.p.kin[i].pos[axis] -= self.bx.side;
            } else {
                cc[axis] += 1;
            }
        } else if cc[axis] == 0 {
            cc[axis] = n - 1;
            self.p.kin[i].pos[axis] += self.bx.side;
        } else {
            cc[axis] -= 1;
        }
        self.unlink(i);
        let nc = self.grid.index(&cc);
        self.ev[i].cell = nc as u32;
        self.link(i, nc);
        if self.candidate_valid(i) {
            let ri = self.p.kin[i].pos;
            let mut best = (self.ev[i].c_time, self.ev[i].c_partner);
            if D == 2 {
                // Three cells: walked directly, as in `predict_events`.
                self.grid
                    .for_each_new_neighbour_image(&cc, axis, dir, self.bx.side, |c, sh| {
                        self.scan_list::<true>(i, self.head[c], &ri, sh, &mut best)
                    });
            } else {
                let nb = self.grid.new_slab(&cc, axis, dir, self.bx.side);
                self.scan(i, &ri, &nb, &mut best);
            }
            self.set_candidate(i, best);
            self.predict_crossing(i, &cc);
            self.schedule(i);
        } else {
            self.predict_full(i);
        }
    }

    fn collide(&mut self, i: usize, j: usize) -> Result<(), EngineError> {
        if L::STICKY {
            let q = self.sticky_q;
            self.merge(i, j, q);
            return Ok(());
        }
        self.p.advance(i, self.now);
        self.p.advance(j, self.now);
        let dr = self.bx.min_image(&self.p.kin[i].pos, &self.p.kin[j].pos);
        let e = scale(1.0 / norm2(&dr).sqrt(), &dr);
        let tracked = !self.p.active.is_empty();
        let ambient_pair = tracked && !self.p.active[i] && !self.p.active[j];
        let (vi, vj, wi, wj) = self.p.pair_mut(i, j);
        // Copied only when the tally is on (explosions).
        let before = if self.scattering.is_some() && !ambient_pair {
            Some((*vi, *vj))
        } else {
            None
        };
        if ambient_pair && self.ambient_elastic {
            // Two ambient (type E) particles of an explosion: elastic.
            Smooth::new(Restitution::constant(1.0)).collide(vi, vj, wi, wj, &e);
        } else {
            self.law.collide(vi, vj, wi, wj, &e);
        }
        if let (Some(tally), Some((bi, bj))) = (self.scattering.as_mut(), before) {
            tally.add(&bi, vi);
            tally.add(&bj, vj);
        }
        self.p.kin[i].stamp = self.p.kin[i].stamp.wrapping_add(1);
        self.p.kin[j].stamp = self.p.kin[j].stamp.wrapping_add(1);
        self.collisions += 1;
        self.active_collisions += u64::from(!ambient_pair);
        self.progress_pending += 1;
        if tracked && !ambient_pair {
            // A collision involving an active (type I) particle activates both.
            for k in [i, j] {
                if !self.p.active[k] {
                    self.p.active[k] = true;
                    self.active_list.push(k as u32);
                }
            }
        }
        if let (Some((c, radius)), false) = (self.front_limit, ambient_pair) {
            for k in [i, j] {
                if norm2(&self.bx.min_image(&self.p.kin[k].pos, &c)) > radius * radius {
                    self.front_reached = true;
                }
            }
        }
        self.check_burst(i, j)?;
        if self.rate_check
            && self.collisions - self.rate_window_collisions
                >= RATE_WINDOW_PER_PARTICLE * self.p.len() as u64
        {
            self.check_rate(i, j)?;
        }
        self.predict_full(i);
        self.predict_full(j);
        Ok(())
    }

    /// A law that dissipates at any speed can collapse: collisions pile up
    /// far faster than kinetic theory allows at the current temperature.
    fn check_rate(&mut self, i: usize, j: usize) -> Result<(), EngineError> {
        let n = self.p.len() as f64;
        let per_particle = 2.0 * (self.collisions - self.rate_window_collisions) as f64 / n;
        let elapsed = self.time() - self.rate_window_start;
        let temperature = self.p.velocities().map(norm2).sum::<f64>() / (D as f64 * n);
        let expected = self.omega0 * temperature.sqrt();
        if elapsed <= 0.0 || per_particle / elapsed > COLLAPSE_RATE_FACTOR * expected {
            return Err(EngineError::InelasticCollapse {
                time: self.time(),
                particles: vec![i, j],
                collisions: self.collisions - self.rate_window_collisions,
                last_interval: elapsed,
                remedy: self.collapse_remedy(),
            });
        }
        self.rate_window_start = self.time();
        self.rate_window_collisions = self.collisions;
        Ok(())
    }

    /// Takes particle `i` out of the system: it stops, leaves its cell and
    /// the calendar, and every prediction involving it becomes stale.
    pub fn remove(&mut self, i: usize) {
        if self.p.removed.is_empty() {
            self.p.removed = vec![false; self.p.len()];
        }
        if self.p.removed[i] {
            return;
        }
        self.p.advance(i, self.now);
        self.p.removed[i] = true;
        self.p.kin[i].vel = [0.0; D];
        if !self.p.active.is_empty() {
            self.p.active[i] = false;
        }
        self.unlink(i);
        self.p.kin[i].stamp = self.p.kin[i].stamp.wrapping_add(1);
        self.ev[i].c_time = f64::INFINITY;
        self.ev[i].c_partner = NO_PARTNER;
        self.ev[i].x_time = f64::INFINITY;
        self.queue.set(i, f64::INFINITY);
    }

    /// Whether the event loop's cells are the cells of `grid` (a grid
    /// over the same box).
    pub fn cells_are(&self, grid: &CellGrid<D>) -> bool {
        grid.per_axis == self.grid.per_axis
    }

    /// The other particles in the 3^D squares of `squares` around `i`'s
    /// square (its own square excluded), at the current time: the hopping
    /// rule's neighbours (physics.md section 5: squares of side d; a grid
    /// of floor(L) squares per axis, as the cluster boxes). Where the event
    /// loop's cells are those squares (one diameter wide: every gas above
    /// phi of about 0.12 in 2D) they are read off its cell lists. Where its
    /// cells are wider ([`cell_width`], dilute gases), the cells that cover
    /// the squares are scanned and their particles kept by square: until
    /// session 13 the cells themselves were taken for the squares, so that
    /// at phi = 0.05 particles 2.3 d away counted as neighbours.
    pub fn surrounding(&self, i: usize, squares: &CellGrid<D>, out: &mut Vec<usize>) {
        out.clear();
        if self.cells_are(squares) {
            let own = self.ev[i].cell as usize;
            self.grid.for_each_neighbour(own, |c| {
                if c != own {
                    let mut j = self.head[c];
                    while j != NIL {
                        out.push(j as usize);
                        j = self.p.kin[j as usize].link;
                    }
                }
            });
            return;
        }
        let square_of =
            |k: usize| squares.coords_of(&self.bx.wrap(&self.p.position_at(k, self.now)));
        let (ns, nc) = (squares.per_axis, self.grid.per_axis);
        let own = square_of(i);
        // Per axis, the event cells that overlap the three squares (each
        // square, narrower than a cell, overlaps at most two).
        // (At most 6 per axis, in a fixed array: this runs for every moving
        // particle at every check.)
        let mut cells = [[0usize; 6]; D];
        let mut count = [0usize; D];
        for k in 0..D {
            for o in [ns - 1, 0, 1] {
                let q = (own[k] + o) % ns;
                let lo = q as f64 * squares.width;
                for x in [lo, lo + squares.width] {
                    let c = ((x / self.grid.width).floor() as usize).min(nc - 1);
                    // The far edge of a square ending on a cell boundary
                    // belongs to the next cell, which it does not overlap.
                    if x > lo && c as f64 * self.grid.width >= x {
                        continue;
                    }
                    if !cells[k][..count[k]].contains(&c) {
                        cells[k][count[k]] = c;
                        count[k] += 1;
                    }
                }
            }
        }
        let near = |a: usize, b: usize| {
            let d = (a + ns - b) % ns;
            d <= 1 || d == ns - 1
        };
        let total: usize = count.iter().product();
        for m in 0..total {
            let (mut rest, mut c) = (m, [0usize; D]);
            for k in 0..D {
                c[k] = cells[k][rest % count[k]];
                rest /= count[k];
            }
            let mut j = self.head[self.grid.index(&c)];
            while j != NIL {
                let q = square_of(j as usize);
                if q != own && (0..D).all(|k| near(q[k], own[k])) {
                    out.push(j as usize);
                }
                j = self.p.kin[j as usize].link;
            }
        }
    }

    /// Contact distance of a pair: the sum of the radii.
    #[inline(always)]
    fn contact(&self, i: usize, j: usize) -> f64 {
        if self.p.radius.is_empty() {
            self.sigma
        } else {
            self.p.radius[i] + self.p.radius[j]
        }
    }

    /// Ballistic aggregation: `j` merges into `i`, then the aggregate
    /// swallows every particle it overlaps (chain aggregation) before time
    /// moves on. Grows the cell grid when the aggregate outgrows a cell.
    fn merge(&mut self, i: usize, j: usize, q: f64) {
        use crate::laws::sticky::{merge, Body};
        let s = crate::particles::spin_components(D);
        let mut partner = Some(j);
        while let Some(j) = partner.take() {
            self.p.advance(i, self.now);
            self.p.advance(j, self.now);
            let dr = self.bx.min_image(&self.p.kin[i].pos, &self.p.kin[j].pos);
            let pi = self.p.kin[i].pos;
            let body = |k: usize, pos: Vector<D>| Body::<D> {
                pos,
                vel: self.p.kin[k].vel,
                mass: self.p.mass_of(k),
                radius: self.p.radius_of(k),
                spin: self.p.spin_of(k).to_vec(),
            };
            let a = body(i, pi);
            let b = body(j, sub(&pi, &dr));
            let c = merge(&a, &b, q);
            self.remove(j);
            self.p.kin[i].pos = self.bx.wrap(&c.pos);
            self.p.kin[i].vel = c.vel;
            self.p.mass[i] = c.mass;
            self.p.radius[i] = c.radius;
            for k in 0..c.spin.len() {
                self.p.spin[i * s + k] = c.spin[k];
            }
            self.p.kin[i].stamp = self.p.kin[i].stamp.wrapping_add(1);
            self.collisions += 1;
            self.progress_pending += 1;
            self.alive -= 1;
            if 2.0 * c.radius >= 0.5 * self.bx.side {
                self.aggregate_spans = true;
            }
            self.max_radius = self.max_radius.max(c.radius);
            if 2.0 * self.max_radius > self.grid.width && self.grid.per_axis > 1 {
                self.regrid();
            } else {
                self.unlink(i);
                let c = self.grid.cell_of(&self.p.kin[i].pos);
                self.ev[i].cell = c as u32;
                self.link(i, c);
            }
            // Chain aggregation: the first particle the aggregate overlaps.
            let ri = self.p.kin[i].pos;
            let mut found = None;
            self.grid.for_each_neighbour(self.ev[i].cell as usize, |c| {
                let mut k = self.head[c];
                while k != NIL && found.is_none() {
                    let ku = k as usize;
                    if ku != i {
                        let d = self.bx.min_image(&ri, &self.p.position_at(ku, self.now));
                        let reach = self.contact(i, ku);
                        if norm2(&d) < reach * reach {
                            found = Some(ku);
                        }
                    }
                    k = self.p.kin[ku].link;
                }
            });
            partner = found;
        }
        self.predict_full(i);
    }

    /// A coarser cell grid after an aggregate outgrew the cells: every
    /// particle is brought to now and every event predicted afresh.
    fn regrid(&mut self) {
        for i in 0..self.p.len() {
            self.p.advance(i, self.now);
        }
        self.grid = CellGrid::for_particles(self.bx.side, 3.0 * self.max_radius, self.alive);
        self.rebuild_cells(false);
        self.predict_all();
    }

    fn check_burst(&mut self, i: usize, j: usize) -> Result<(), EngineError> {
        let eps = self.burst_eps.max(1e-13 * self.time().abs());
        if self.now - self.burst_start > eps {
            self.burst_start = self.now;
            self.burst_count = 0;
            return Ok(());
        }
        self.burst_count += 1;
        self.last_pair = (i as u32, j as u32);
        if self.burst_count > COLLAPSE_BURST {
            return Err(EngineError::InelasticCollapse {
                time: self.time(),
                particles: vec![i, j],
                collisions: self.burst_count,
                last_interval: self.now - self.burst_start,
                remedy: self.collapse_remedy(),
            });
        }
        Ok(())
    }

    /// What a user can change after a collapse.
    fn collapse_remedy(&self) -> String {
        if self.law.allows_collapse() {
            "raise delta (the restitution cut-off velocity, e.g. delta = 1e-4) so slow collisions \
             become elastic"
                .into()
        } else {
            // Found with r = 0, beta = -0.999, phi = 0.5 in 2D (issue 10).
            "the cut-off delta already makes slow impacts elastic in the normal direction, so these \
             are touching particles that keep colliding (r = 0, or rough particles, which lose \
             energy tangentially at any impact speed): raise r, raise delta or lower phi"
                .into()
        }
    }

    /// Processes events up to and including time `t` (absolute), leaving the
    /// clock at `t`. Stops early (returning Ok(false)) once `max_collisions`
    /// collisions have happened or when `front_limit` is crossed, and pauses
    /// (Ok(false), `paused` set) after a synchronisation with `pause_at_sync`.
    pub fn run_until(
        &mut self,
        t: f64,
        max_collisions: u64,
        progress: &dyn Progress,
    ) -> Result<bool, EngineError> {
        let mut t_rel = t - self.origin;
        while let Some((te, i)) = self.queue.top() {
            if te > t_rel {
                break;
            }
            if self.collisions >= max_collisions {
                self.flush_progress(progress);
                return Ok(false);
            }
            if self.events_since_sync > RESORT_EVENTS_PER_PARTICLE * self.p.len() as u64 {
                // Keeps neighbours close in memory as particles diffuse; a
                // deterministic function of the event count.
                self.now = te;
                self.synchronise(progress);
                if self.pause_at_sync {
                    // Calling again continues exactly as `continue` would.
                    self.paused = true;
                    return Ok(false);
                }
                t_rel = t - self.origin;
                continue;
            }
            self.now = te;
            self.events += 1;
            self.events_since_sync += 1;
            if self.prefetch {
                self.prefetch_upcoming();
            }
            // At large N the particle's records and its partner's are cache
            // misses, each needed only after the previous one arrived; asking
            // for them together overlaps the waits.
            std::hint::black_box(self.p.kin[i].link);
            let e = self.ev[i];
            if !e.crosses_first() && e.c_partner != NO_PARTNER {
                std::hint::black_box(self.ev[e.c_partner as usize].cell);
            }
            if e.crosses_first() {
                self.crossings += 1;
                self.cross(i);
            } else if self.candidate_valid(i) {
                let j = self.ev[i].c_partner as usize;
                self.collide(i, j)?;
                if self.front_reached || self.aggregate_spans || self.alive <= 1 {
                    // The run may end here: its last collisions are counted.
                    self.flush_progress(progress);
                    return Ok(false);
                }
                if let Some(k) = self.hook_every {
                    if self.collisions % k == 0 {
                        self.hook_due = true;
                        return Ok(false);
                    }
                }
                if self.progress_pending >= 8192 {
                    progress.collisions(self.progress_pending);
                    self.progress_pending = 0;
                    if progress.cancelled() {
                        return Err(EngineError::Cancelled { time: self.time() });
                    }
                }
            } else {
                self.predict_full(i);
            }
        }
        self.now = t_rel;
        Ok(true)
    }

    /// Reports the collisions not yet reported to `progress`.
    fn flush_progress(&mut self, progress: &dyn Progress) {
        if self.progress_pending > 0 {
            progress.collisions(std::mem::take(&mut self.progress_pending));
        }
    }

    /// Prefetches, in three stages, what the next events will read: the
    /// records of the particle `RECORDS_AHEAD` events ahead; the cell heads
    /// around the one `CELLS_AHEAD` ahead and its partner's records (its
    /// record has arrived by then); the first particle of each of those
    /// cells for the one `LISTS_AHEAD` ahead (its heads have arrived). At
    /// large N each of these is a chain of dependent misses that would
    /// otherwise be waited for one link after another. Only a guess (the
    /// calendar's next entries; a new event can come first): it changes no
    /// state, only what is in cache.
    #[inline(always)]
    fn prefetch_upcoming(&self) {
        if let Some(p) = self.queue.upcoming(RECORDS_AHEAD) {
            prefetch(&self.p.kin, p);
            prefetch(&self.ev, p);
        }
        if self.grid.per_axis == 1 {
            return;
        }
        let rows = self.neighbour_rows();
        if let Some(p) = self.queue.upcoming(CELLS_AHEAD) {
            let e = &self.ev[p];
            let partner = if e.crosses_first() {
                usize::MAX
            } else {
                e.c_partner as usize
            };
            prefetch(&self.p.kin, partner);
            prefetch(&self.ev, partner);
            for s in self.row_starts(p, &rows) {
                prefetch(&self.head, s);
                prefetch(&self.head, s + 2);
            }
        }
        if let Some(p) = self.queue.upcoming(LISTS_AHEAD) {
            // The first record of every cell (the next records of a list are
            // mostly on the following lines after a re-sort). Prefetching the
            // partner's neighbourhood as well cost more than it saved (it
            // overlaps this one).
            for s in self.row_starts(p, &rows) {
                if let Some(&[a, b, h]) = self.head.get(s..s + 3) {
                    prefetch(&self.p.kin, a as usize);
                    prefetch(&self.p.kin, b as usize);
                    prefetch(&self.p.kin, h as usize);
                }
            }
        }
    }

    /// Offsets of the 3^(D-1) rows of cells (along axis 0) of a 3^D
    /// neighbourhood from its centre cell, ignoring the periodic wrap.
    #[inline(always)]
    fn neighbour_rows(&self) -> [isize; 9] {
        let n = self.grid.per_axis as isize;
        let mut rows = [0isize; 9];
        let mut m = 0;
        for dz in if D == 3 { -1..=1 } else { 0..=0 } {
            for dy in -1..=1 {
                rows[m] = dy * n + dz * n * n;
                m += 1;
            }
        }
        rows
    }

    /// The cell whose neighbourhood `i`'s next event scans: its own, or for
    /// a crossing the one it enters (whose new slab is outside its own
    /// neighbourhood). Not wrapped at the periodic boundary (a hint).
    #[inline(always)]
    fn upcoming_cell(&self, i: usize) -> isize {
        let e = &self.ev[i];
        let axis = (e.x_code / 2) as u32;
        let step = (self.grid.per_axis as isize).pow(axis);
        let step = if e.x_code % 2 == 1 { step } else { -step };
        e.cell as isize + if e.crosses_first() { step } else { 0 }
    }

    /// Where each row of three cells (offsets `rows`, from
    /// [`Self::neighbour_rows`]) of the neighbourhood `i`'s next event scans
    /// starts in `head`, kept inside the array (a hint's address: rows
    /// across the periodic boundary are not wrapped, just not fetched right).
    #[inline(always)]
    fn row_starts<'a>(
        &'a self,
        i: usize,
        rows: &'a [isize; 9],
    ) -> impl Iterator<Item = usize> + 'a {
        let c = self.upcoming_cell(i);
        let last = self.head.len() as isize - 3;
        rows[..3usize.pow(D as u32 - 1)]
            .iter()
            .map(move |&o| (c + o - 1).clamp(0, last) as usize)
    }

    /// Brings every particle to the current time, moves the time origin to
    /// now (event times shift with it) and re-sorts memory by cell. Done at
    /// sample times and every few events per particle: it keeps time values
    /// small (round-off) and neighbours close in memory. No event is
    /// predicted again, so it costs O(N), not O(N x neighbours).
    pub fn synchronise(&mut self, progress: &dyn Progress) {
        self.flush_progress(progress);
        let now = self.now;
        for i in 0..self.p.len() {
            self.p.advance(i, now);
            self.p.kin[i].time = 0.0;
        }
        for i in 0..self.p.len() {
            self.ev[i].c_time -= now;
            self.ev[i].x_time -= now;
        }
        self.origin += now;
        self.events_since_sync = 0;
        self.burst_start -= now;
        self.now = 0.0;
        self.sort_by_cell(true);
        self.rebuild_cells(true);
        self.rebuild_active_list();
        self.rebuild_queue();
    }

    /// Whether the state is as `synchronise` (or `new`) leaves it: the
    /// calendar and the cell lists are then functions of the per-particle
    /// arrays, rebuilt by [`Edmd::restore`] exactly as they were.
    pub fn is_synchronised(&self) -> bool {
        self.now == 0.0 && self.events_since_sync == 0 && self.progress_pending == 0
    }

    /// Appends the dynamical state to a checkpoint. Only at a synchronised
    /// state (see [`Edmd::is_synchronised`]). The scene's settings
    /// (`front_limit`, `hook_every`, `ambient_elastic`, `sticky_q`,
    /// `pause_at_sync`) are not saved: the scene sets them again.
    pub(crate) fn save(&self, w: &mut Writer) {
        assert!(
            self.is_synchronised(),
            "checkpoint of an unsynchronised event loop"
        );
        debug_assert!(!self.front_reached && !self.aggregate_spans && !self.hook_due);
        w.len(self.grid.per_axis);
        self.p.save(w);
        // Array by array, as the loop once held them (the checkpoint format).
        let ev = &self.ev;
        w.u32s(&column(ev, |e| e.cell));
        w.u32s(&column(&self.p.kin, |k| k.stamp));
        w.f64s(&column(ev, |e| e.c_time));
        w.u32s(&column(ev, |e| e.c_partner));
        w.u32s(&column(ev, |e| e.c_count));
        w.f64s(&column(ev, |e| e.x_time));
        w.u8s(&column(ev, |e| e.x_code));
        for x in [
            self.origin,
            self.burst_start,
            self.burst_eps,
            self.omega0,
            self.rate_window_start,
            self.max_radius,
        ] {
            w.f64(x);
        }
        for x in [
            self.collisions,
            self.events,
            self.crossings,
            self.burst_count,
            self.rate_window_collisions,
            self.last_pair.0 as u64,
            self.last_pair.1 as u64,
            self.alive as u64,
        ] {
            w.u64(x);
        }
        // The scattering tally of an interval a checkpoint splits.
        w.bool(self.scattering.is_some());
        let tally = self.scattering.unwrap_or_default();
        w.f64(tally.sum);
        w.u64(tally.count);
    }

    /// A checkpoint of a scene built on this loop, begun: the header
    /// (scene, seed, time, next sample, collisions) and the loop's state.
    /// The scene appends its own series and finishes it.
    pub(crate) fn checkpoint_writer(&self, scene: &SceneSpec, seed: u64, next: usize) -> Writer {
        let mut w = Writer::new(scene, seed, self.time(), next, self.collisions);
        self.save(&mut w);
        w
    }

    /// The loop a checkpoint begun by [`Edmd::checkpoint_writer`] holds,
    /// the reader positioned at the scene's own part, and the next sample.
    pub(crate) fn resume<'c>(
        c: &'c Checkpoint,
        scene: &SceneSpec,
        seed: u64,
        side: f64,
        law: L,
    ) -> Result<(Self, Reader<'c>, usize), EngineError> {
        let mut r = c.payload(scene, seed)?;
        let bx = PeriodicBox::<D>::new(side);
        let sim = Self::restore(bx, law, &mut r)?;
        Ok((sim, r, c.next_sample()))
    }

    /// The event loop [`Edmd::save`] wrote, with the cell lists linked and
    /// the calendar built as `synchronise` does, so that the next
    /// `run_until` processes exactly the events the saved run would have.
    pub(crate) fn restore(bx: PeriodicBox<D>, law: L, r: &mut Reader) -> Result<Self, EngineError> {
        let per_axis = r.u64()? as usize;
        if per_axis == 0
            || per_axis
                .checked_pow(D as u32)
                .is_none_or(|c| c > u32::MAX as usize)
        {
            return Err(malformed(&format!("{per_axis} cells per axis")));
        }
        let grid = CellGrid::with_per_axis(bx.side, per_axis);
        let mut s = Self::unscheduled(bx, grid, Particles::<D>::restore(r)?, law);
        let n = s.len();
        let cells = exactly(r.u32s()?, n, "cells")?;
        if cells.iter().any(|&c| c as usize >= s.grid.count) {
            return Err(malformed("cell index"));
        }
        let counters = exactly(r.u32s()?, n, "counters")?;
        let c_time = exactly(r.f64s()?, n, "collision times")?;
        let c_partner = exactly(r.u32s()?, n, "partners")?;
        if c_partner
            .iter()
            .any(|&j| j != NO_PARTNER && j as usize >= n)
        {
            return Err(malformed("partner index"));
        }
        let c_count = exactly(r.u32s()?, n, "partner counters")?;
        let x_time = exactly(r.f64s()?, n, "crossing times")?;
        let x_code = exactly(r.u8s()?, n, "crossing codes")?;
        for i in 0..n {
            s.p.kin[i].stamp = counters[i];
            s.ev[i] = EventSlot {
                c_time: c_time[i],
                x_time: x_time[i],
                c_partner: c_partner[i],
                c_count: c_count[i],
                cell: cells[i],
                prev: NIL,
                x_code: x_code[i],
            };
        }
        for x in [
            &mut s.origin,
            &mut s.burst_start,
            &mut s.burst_eps,
            &mut s.omega0,
            &mut s.rate_window_start,
        ] {
            *x = r.f64()?;
        }
        if r.version < 4 {
            // The time by which every particle had collided once, no longer
            // kept (see `FORMAT_VERSION`).
            r.f64()?;
        }
        s.max_radius = r.f64()?;
        for x in [
            &mut s.collisions,
            &mut s.events,
            &mut s.crossings,
            &mut s.burst_count,
            &mut s.rate_window_collisions,
        ] {
            *x = r.u64()?;
        }
        s.last_pair = (r.u64()? as u32, r.u64()? as u32);
        s.alive = r.u64()? as usize;
        // Every collision's unless the scene says otherwise (an explosion
        // with a moving ambient gas stores its own count).
        s.active_collisions = s.collisions;
        let (tallied, sum, count) = (r.bool()?, r.f64()?, r.u64()?);
        s.scattering = tallied.then_some(ScatteringTally { sum, count });
        // As `rebuild_cells(true)` links them, without touching positions.
        s.head = vec![NIL; s.grid.count];
        for i in 0..n {
            if !s.p.is_removed(i) {
                s.link(i, s.ev[i].cell as usize);
            }
        }
        s.rebuild_active_list();
        s.rebuild_queue();
        s.choose_hints();
        Ok(s)
    }

    fn rebuild_active_list(&mut self) {
        self.active_list = (0..self.p.active.len())
            .filter(|&k| self.p.active[k])
            .map(|k| k as u32)
            .collect();
    }

    /// Positions of all particles at the current time, wrapped into the box.
    pub fn positions_now(&self) -> Vec<Vector<D>> {
        (0..self.p.len())
            .map(|i| self.bx.wrap(&self.p.position_at(i, self.now)))
            .collect()
    }

    /// Smallest centre distance over all neighbouring pairs divided by their
    /// contact distance (validation: must never fall below 1 - round-off).
    pub fn min_distance(&self) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..self.p.len() {
            if self.p.is_removed(i) {
                continue;
            }
            let ri = self.p.position_at(i, self.now);
            self.grid.for_each_neighbour(self.ev[i].cell as usize, |c| {
                let mut j = self.head[c];
                while j != NIL {
                    let ju = j as usize;
                    if ju != i {
                        let rj = self.p.position_at(ju, self.now);
                        let d = norm2(&self.bx.min_image(&ri, &rj)).sqrt();
                        best = best.min(d / self.contact(i, ju));
                    }
                    j = self.p.kin[ju].link;
                }
            });
        }
        best
    }

    /// Heap bytes per particle held by the dynamics (particles, cells, calendar).
    pub fn bytes_per_particle(&self) -> usize {
        let n = self.p.len().max(1);
        self.p.bytes_per_particle()
            + (self.head.capacity() * 4 + self.ev.capacity() * std::mem::size_of::<EventSlot>()) / n
            + self.queue.bytes_per_particle()
    }
}
