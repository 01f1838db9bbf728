//! A Verlet neighbour list built on the shared [`CellGrid`]: for each
//! particle, every other particle within `2 R + skin`, sorted by index so the
//! force on a particle is always summed in the same order (determinism for
//! any thread count). The list stays valid while no particle has moved more
//! than `skin / 2` since it was built; [`NeighbourList::needs_rebuild`] checks
//! that over the particles that move.

use crate::geometry::{vector::Vector, CellGrid, PeriodicBox};
use rayon::prelude::*;

/// Particle counts above which the build runs in parallel.
const PARALLEL_BUILD: usize = 20_000;

/// Compressed rows: the neighbours of `i` are `indices[offsets[i]..offsets[i + 1]]`.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    pub offsets: Vec<usize>,
    pub indices: Vec<u32>,
    /// List range `2 R + skin`.
    pub range: f64,
    pub skin: f64,
    /// Positions at the last build.
    reference: Vec<f64>,
    /// Number of builds so far.
    pub builds: u64,
}

impl NeighbourList {
    /// Builds the list of all pairs closer than `contact + skin`.
    pub fn build<const D: usize>(
        bx: &PeriodicBox<D>,
        x: &[Vector<D>],
        contact: f64,
        skin: f64,
    ) -> Self {
        let mut nl = Self {
            range: contact + skin,
            skin,
            ..Default::default()
        };
        nl.rebuild(bx, x);
        nl
    }

    /// Rebuilds from the current positions.
    pub fn rebuild<const D: usize>(&mut self, bx: &PeriodicBox<D>, x: &[Vector<D>]) {
        let n = x.len();
        let grid = CellGrid::<D>::new(bx.side, self.range);
        // Counting sort of particles by cell (stable: ascending index in each cell).
        let cell: Vec<u32> = x.iter().map(|p| grid.cell_of(&bx.wrap(p)) as u32).collect();
        let mut start = vec![0usize; grid.count + 1];
        for &c in &cell {
            start[c as usize + 1] += 1;
        }
        for c in 0..grid.count {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; n];
        for (i, &c) in cell.iter().enumerate() {
            members[fill[c as usize]] = i as u32;
            fill[c as usize] += 1;
        }
        let r2 = self.range * self.range;
        let row = |i: usize| -> Vec<u32> {
            let mut out = Vec::new();
            grid.for_each_neighbour(cell[i] as usize, |c| {
                for &j in &members[start[c]..start[c + 1]] {
                    if j as usize != i {
                        let d = bx.min_image(&x[i], &x[j as usize]);
                        if crate::geometry::vector::norm2(&d) < r2 {
                            out.push(j);
                        }
                    }
                }
            });
            out.sort_unstable();
            out
        };
        let rows: Vec<Vec<u32>> = if n >= PARALLEL_BUILD {
            (0..n).into_par_iter().map(row).collect()
        } else {
            (0..n).map(row).collect()
        };
        self.offsets.clear();
        self.offsets.reserve(n + 1);
        self.offsets.push(0);
        self.indices.clear();
        for r in &rows {
            self.indices.extend_from_slice(r);
            self.offsets.push(self.indices.len());
        }
        self.reference.clear();
        self.reference
            .extend(x.iter().flat_map(|p| p.iter().copied()));
        self.builds += 1;
    }

    /// Neighbours of `i`, ascending.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// True when some particle of `moving` has moved more than
    /// `skin / 2 - margin` since the build (`margin` covers the motion within
    /// the coming step).
    pub fn needs_rebuild<const D: usize>(
        &self,
        bx: &PeriodicBox<D>,
        x: &[Vector<D>],
        moving: &[u32],
        margin: f64,
    ) -> bool {
        let lim = 0.5 * self.skin - margin;
        if lim <= 0.0 {
            return true;
        }
        let lim2 = lim * lim;
        moving.iter().any(|&i| {
            let i = i as usize;
            let mut r = [0.0; D];
            r.copy_from_slice(&self.reference[i * D..(i + 1) * D]);
            crate::geometry::vector::norm2(&bx.min_image(&x[i], &r)) > lim2
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force_and_is_sorted() {
        let bx = PeriodicBox::<2>::new(12.0);
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 12.0
        };
        let x: Vec<[f64; 2]> = (0..60).map(|_| [rnd(), rnd()]).collect();
        let nl = NeighbourList::build(&bx, &x, 2.0, 0.5);
        for i in 0..x.len() {
            let brute: Vec<u32> = (0..x.len() as u32)
                .filter(|&j| {
                    j as usize != i
                        && crate::geometry::vector::norm2(&bx.min_image(&x[i], &x[j as usize]))
                            < 6.25
                })
                .collect();
            assert_eq!(nl.of(i), brute.as_slice(), "particle {i}");
        }
    }
}
