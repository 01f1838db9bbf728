//! Particle state. The kinematic record a prediction reads (position, its
//! local time, velocity) is kept together per particle, so scanning a
//! neighbour costs one cache line rather than three; everything else is a
//! separate array that exists only when a law or scene needs it, so a smooth
//! gas of equal spheres carries no rotational state at all.
//!
//! Positions are stored at each particle's own last-update time: moving
//! particles are advanced lazily, only when an event touches them.

use crate::checkpoint::{empty_or, Reader, Writer};
use crate::error::EngineError;
use crate::geometry::vector::{add_scaled, Vector};

/// Number of angular-velocity components in D dimensions: 1 in 2D (a scalar
/// about z), 3 in 3D.
pub const fn spin_components(d: usize) -> usize {
    d * (d - 1) / 2
}

/// Where a particle is, when, and how fast it moves, plus the two words of
/// event-loop state read whenever the particle is: the next particle in its
/// cell's list and its collision counter. Aligned to a cache line (in 3D
/// the record is exactly 64 bytes), so that scanning a neighbour costs one
/// line, not two or three.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Kinematics<const D: usize> {
    /// Position at local time `time`.
    pub pos: Vector<D>,
    /// Local time of `pos`, relative to the simulation's time origin.
    pub time: f64,
    pub vel: Vector<D>,
    /// Next particle in the same cell (event loop; `u32::MAX`: none).
    pub link: u32,
    /// Collisions this particle has had, wrapping (event loop: a prediction
    /// made with an older value is stale).
    pub stamp: u32,
}

impl<const D: usize> Kinematics<D> {
    #[inline(always)]
    pub fn position_at(&self, t: f64) -> Vector<D> {
        add_scaled(&self.pos, t - self.time, &self.vel)
    }
}

#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    pub kin: Vec<Kinematics<D>>,
    /// Angular velocities, `spin_components(D)` per particle; empty for smooth laws.
    pub spin: Vec<f64>,
    /// Whether each particle has collided at least once (explosions); empty
    /// when a scene does not track activity.
    pub active: Vec<bool>,
    /// Particles taken out of the system (hopping out of the plane, merged
    /// into an aggregate); empty when a scene never removes any.
    pub removed: Vec<bool>,
    /// Radii (ballistic aggregation); empty = all 1/2.
    pub radius: Vec<f64>,
    /// Masses (ballistic aggregation); empty = all 1.
    pub mass: Vec<f64>,
}

impl<const D: usize> Particles<D> {
    /// Particles at rest in time at t = 0.
    pub fn new(pos: Vec<Vector<D>>, vel: Vec<Vector<D>>, spin: Vec<f64>) -> Self {
        let kin = pos
            .into_iter()
            .zip(vel)
            .map(|(pos, vel)| Kinematics {
                pos,
                time: 0.0,
                vel,
                link: u32::MAX,
                stamp: 0,
            })
            .collect();
        Self {
            kin,
            spin,
            active: vec![],
            removed: vec![],
            radius: vec![],
            mass: vec![],
        }
    }

    pub fn len(&self) -> usize {
        self.kin.len()
    }

    pub fn is_empty(&self) -> bool {
        self.kin.is_empty()
    }

    /// Position of particle `i` at time `t` (not wrapped into the box).
    #[inline(always)]
    pub fn position_at(&self, i: usize, t: f64) -> Vector<D> {
        self.kin[i].position_at(t)
    }

    /// Moves particle `i` forward to time `t`.
    #[inline(always)]
    pub fn advance(&mut self, i: usize, t: f64) {
        let k = &mut self.kin[i];
        k.pos = k.position_at(t);
        k.time = t;
    }

    /// Whether particle `i` has been taken out of the system.
    #[inline(always)]
    pub fn is_removed(&self, i: usize) -> bool {
        !self.removed.is_empty() && self.removed[i]
    }

    #[inline(always)]
    pub fn radius_of(&self, i: usize) -> f64 {
        if self.radius.is_empty() {
            0.5
        } else {
            self.radius[i]
        }
    }

    #[inline(always)]
    pub fn mass_of(&self, i: usize) -> f64 {
        if self.mass.is_empty() {
            1.0
        } else {
            self.mass[i]
        }
    }

    pub fn velocities(&self) -> impl Iterator<Item = &Vector<D>> {
        self.kin.iter().map(|k| &k.vel)
    }

    /// Angular velocity of particle `i` (empty slice without spin).
    #[inline(always)]
    pub fn spin_of(&self, i: usize) -> &[f64] {
        let s = spin_components(D);
        if self.spin.is_empty() {
            &[]
        } else {
            &self.spin[i * s..(i + 1) * s]
        }
    }

    /// Mutable velocities and spins of two distinct particles.
    #[inline(always)]
    pub fn pair_mut(
        &mut self,
        i: usize,
        j: usize,
    ) -> (&mut Vector<D>, &mut Vector<D>, &mut [f64], &mut [f64]) {
        debug_assert!(i != j);
        let s = spin_components(D);
        let (ki, kj) = two_mut(&mut self.kin, i, j);
        let (wi, wj): (&mut [f64], &mut [f64]) = if self.spin.is_empty() {
            (&mut [], &mut [])
        } else {
            let (a, b) = two_chunks_mut(&mut self.spin, i, j, s);
            (a, b)
        };
        (&mut ki.vel, &mut kj.vel, wi, wj)
    }

    /// Reorders particles so that new particle k is old particle `order[k]`,
    /// in place (a copy of the arrays would be the peak of the memory use).
    pub fn permute(&mut self, order: &[u32]) {
        let mut done = vec![false; order.len()];
        permute_in_place(&mut self.kin, order, 1, &mut done);
        permute_in_place(&mut self.active, order, 1, &mut done);
        permute_in_place(&mut self.removed, order, 1, &mut done);
        permute_in_place(&mut self.radius, order, 1, &mut done);
        permute_in_place(&mut self.mass, order, 1, &mut done);
        permute_in_place(&mut self.spin, order, spin_components(D), &mut done);
    }

    /// Appends every array to a checkpoint (optional arrays as they are:
    /// an absent one costs its empty length).
    pub(crate) fn save(&self, w: &mut Writer) {
        w.len(self.kin.len());
        for k in &self.kin {
            for &x in k.pos.iter().chain([k.time].iter()).chain(k.vel.iter()) {
                w.f64(x);
            }
        }
        w.f64s(&self.spin);
        w.bools(&self.active);
        w.bools(&self.removed);
        w.f64s(&self.radius);
        w.f64s(&self.mass);
    }

    /// The particles [`Particles::save`] wrote.
    pub(crate) fn restore(r: &mut Reader) -> Result<Self, EngineError> {
        let n = r.len(8 * (2 * D + 1))?;
        let mut kin = Vec::with_capacity(n);
        for _ in 0..n {
            let mut k = Kinematics {
                pos: [0.0; D],
                time: 0.0,
                vel: [0.0; D],
                link: u32::MAX,
                stamp: 0,
            };
            for x in k.pos.iter_mut() {
                *x = r.f64()?;
            }
            k.time = r.f64()?;
            for x in k.vel.iter_mut() {
                *x = r.f64()?;
            }
            kin.push(k);
        }
        let spin = empty_or(r.f64s()?, spin_components(D) * n, "spin")?;
        let active = empty_or(r.bools()?, n, "active")?;
        let removed = empty_or(r.bools()?, n, "removed")?;
        let radius = empty_or(r.f64s()?, n, "radius")?;
        let mass = empty_or(r.f64s()?, n, "mass")?;
        Ok(Self {
            kin,
            spin,
            active,
            removed,
            radius,
            mass,
        })
    }

    /// Bytes of heap memory per particle used by these arrays.
    pub fn bytes_per_particle(&self) -> usize {
        let n = self.len().max(1);
        (self.kin.capacity() * std::mem::size_of::<Kinematics<D>>()
            + self.spin.capacity() * 8
            + self.active.capacity()
            + self.removed.capacity()
            + 8 * (self.radius.capacity() + self.mass.capacity()))
            / n
    }
}

/// Reorders `v`, made of `order.len()` chunks of `chunk` values, so that
/// new chunk k is old chunk `order[k]` (a permutation), following its
/// cycles: one chunk of extra memory instead of a second array. An empty
/// `v` (an absent optional array) stays empty. `done` is scratch space of
/// `order.len()` flags.
pub(crate) fn permute_in_place<T: Copy>(
    v: &mut [T],
    order: &[u32],
    chunk: usize,
    done: &mut [bool],
) {
    if v.is_empty() {
        return;
    }
    debug_assert_eq!(v.len(), order.len() * chunk);
    done.fill(false);
    let mut held = Vec::with_capacity(chunk);
    for start in 0..order.len() {
        if done[start] {
            continue;
        }
        held.clear();
        held.extend_from_slice(&v[start * chunk..(start + 1) * chunk]);
        let mut k = start;
        loop {
            done[k] = true;
            let from = order[k] as usize;
            if from == start {
                v[k * chunk..(k + 1) * chunk].copy_from_slice(&held);
                break;
            }
            v.copy_within(from * chunk..(from + 1) * chunk, k * chunk);
            k = from;
        }
    }
}

fn two_mut<T>(v: &mut [T], i: usize, j: usize) -> (&mut T, &mut T) {
    if i < j {
        let (a, b) = v.split_at_mut(j);
        (&mut a[i], &mut b[0])
    } else {
        let (a, b) = v.split_at_mut(i);
        (&mut b[0], &mut a[j])
    }
}

fn two_chunks_mut(v: &mut [f64], i: usize, j: usize, s: usize) -> (&mut [f64], &mut [f64]) {
    if i < j {
        let (a, b) = v.split_at_mut(j * s);
        (&mut a[i * s..(i + 1) * s], &mut b[..s])
    } else {
        let (a, b) = v.split_at_mut(i * s);
        (&mut b[..s], &mut a[j * s..(j + 1) * s])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Stream;

    /// In-place reordering equals gathering into a new array, for plain and
    /// chunked arrays, on random permutations (many cycles of all lengths).
    #[test]
    fn in_place_permutation_equals_a_gather() {
        let mut rng = Stream::new(5);
        for n in [1usize, 2, 7, 100] {
            let mut order: Vec<u32> = (0..n as u32).collect();
            for k in (1..n).rev() {
                order.swap(k, rng.below(k + 1));
            }
            let mut done = vec![false; n];
            for chunk in [1usize, 3] {
                let old: Vec<u32> = (0..(n * chunk) as u32).collect();
                let expected: Vec<u32> = order
                    .iter()
                    .flat_map(|&i| old[i as usize * chunk..(i as usize + 1) * chunk].to_vec())
                    .collect();
                let mut v = old.clone();
                permute_in_place(&mut v, &order, chunk, &mut done);
                assert_eq!(v, expected, "n {n} chunk {chunk}");
            }
        }
    }
}
