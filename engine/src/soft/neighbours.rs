//! A Verlet neighbour list built on the shared [`CellGrid`]: for each
//! particle, every other particle within `2 R + skin`, sorted by index so the
//! force on a particle is always summed in the same order (determinism for
//! any thread count). The list stays valid while no particle has moved more
//! than `skin / 2` since it was built; [`NeighbourList::needs_rebuild`] checks
//! that over the particles that move.
//!
//! Resting particles cost nothing after the first build: pairs of two
//! particles that have never moved cannot change, so [`NeighbourList::update`]
//! recomputes only the rows of moving particles and mirrors them into the
//! rows of their resting neighbours (old and new), at a cost independent of
//! the number of resting particles.

use crate::checkpoint::{exactly, malformed, Reader, Writer};
use crate::error::EngineError;
use crate::geometry::vector::{norm2, Vector};
use crate::geometry::{CellGrid, PeriodicBox};
use rayon::prelude::*;

/// Particle counts above which the full build runs in parallel.
const PARALLEL_BUILD: usize = 20_000;

#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    rows: Vec<Vec<u32>>,
    /// List range `2 R + skin`.
    pub range: f64,
    pub skin: f64,
    /// Positions at the last build (of the rows that were rebuilt).
    reference: Vec<f64>,
    /// Number of builds and updates so far.
    pub builds: u64,
    // Cell binning, reused between updates.
    cell: Vec<u32>,
    start: Vec<usize>,
    members: Vec<u32>,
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

    fn bin<const D: usize>(&mut self, bx: &PeriodicBox<D>, x: &[Vector<D>]) -> CellGrid<D> {
        let grid = CellGrid::<D>::for_particles(bx.side, self.range, x.len());
        // Counting sort of particles by cell (stable: ascending index in each cell).
        self.cell.clear();
        self.cell
            .extend(x.iter().map(|p| grid.cell_of(&bx.wrap(p)) as u32));
        self.start.clear();
        self.start.resize(grid.count + 1, 0);
        for &c in &self.cell {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..grid.count {
            self.start[c + 1] += self.start[c];
        }
        let mut fill = self.start.clone();
        self.members.clear();
        self.members.resize(x.len(), 0);
        for (i, &c) in self.cell.iter().enumerate() {
            self.members[fill[c as usize]] = i as u32;
            fill[c as usize] += 1;
        }
        grid
    }

    /// All particles within range of `i`, ascending (needs a current binning).
    fn query<const D: usize>(
        &self,
        grid: &CellGrid<D>,
        bx: &PeriodicBox<D>,
        x: &[Vector<D>],
        i: usize,
    ) -> Vec<u32> {
        let r2 = self.range * self.range;
        let mut out = Vec::new();
        grid.for_each_neighbour(self.cell[i] as usize, |c| {
            for &j in &self.members[self.start[c]..self.start[c + 1]] {
                if j as usize != i && norm2(&bx.min_image(&x[i], &x[j as usize])) < r2 {
                    out.push(j);
                }
            }
        });
        out.sort_unstable();
        out
    }

    /// Rebuilds every row from the current positions.
    pub fn rebuild<const D: usize>(&mut self, bx: &PeriodicBox<D>, x: &[Vector<D>]) {
        let n = x.len();
        let grid = self.bin(bx, x);
        let this = &*self;
        let rows: Vec<Vec<u32>> = if n >= PARALLEL_BUILD {
            (0..n)
                .into_par_iter()
                .map(|i| this.query(&grid, bx, x, i))
                .collect()
        } else {
            (0..n).map(|i| this.query(&grid, bx, x, i)).collect()
        };
        self.rows = rows;
        self.reference.clear();
        self.reference
            .extend(x.iter().flat_map(|p| p.iter().copied()));
        self.builds += 1;
    }

    /// Brings the list up to date when only the particles flagged in
    /// `moving` (listed in `moving_list`) have moved since the full build.
    /// Gives exactly the rows a full rebuild would. Resting particles are
    /// found in the cell bins of the full build (they have not moved);
    /// moving ones in a sorted (cell, index) table rebuilt here, so the cost
    /// is O(M log M) for M moving particles, independent of N.
    pub fn update<const D: usize>(
        &mut self,
        bx: &PeriodicBox<D>,
        x: &[Vector<D>],
        moving: &[bool],
        moving_list: &[u32],
    ) {
        let grid = CellGrid::<D>::for_particles(bx.side, self.range, x.len());
        let mut table: Vec<(u32, u32)> = moving_list
            .iter()
            .map(|&m| (grid.cell_of(&bx.wrap(&x[m as usize])) as u32, m))
            .collect();
        table.sort_unstable();
        let r2 = self.range * self.range;
        let query = |&(cm, m): &(u32, u32)| -> Vec<u32> {
            let mu = m as usize;
            let mut out = Vec::new();
            grid.for_each_neighbour(cm as usize, |c| {
                for &j in &self.members[self.start[c]..self.start[c + 1]] {
                    let ju = j as usize;
                    if !moving[ju] && norm2(&bx.min_image(&x[mu], &x[ju])) < r2 {
                        out.push(j);
                    }
                }
                let lo = table.partition_point(|e| e.0 < c as u32);
                for &(cj, j) in &table[lo..] {
                    if cj != c as u32 {
                        break;
                    }
                    if j != m && norm2(&bx.min_image(&x[mu], &x[j as usize])) < r2 {
                        out.push(j);
                    }
                }
            });
            out.sort_unstable();
            out
        };
        let fresh: Vec<(u32, Vec<u32>)> = table.iter().map(|e| (e.1, query(e))).collect();
        // Resting particles whose rows change: neighbours of a moving particle, old or new.
        let mut pairs: Vec<(u32, u32)> = Vec::new(); // (resting k, moving m) within range now
        let mut touched: Vec<u32> = Vec::new();
        for (m, row) in &fresh {
            for &k in row {
                if !moving[k as usize] {
                    pairs.push((k, *m));
                    touched.push(k);
                }
            }
            for &k in &self.rows[*m as usize] {
                if !moving[k as usize] {
                    touched.push(k);
                }
            }
        }
        touched.sort_unstable();
        touched.dedup();
        pairs.sort_unstable();
        let mut p = 0;
        for &k in &touched {
            let row = &mut self.rows[k as usize];
            row.retain(|&j| !moving[j as usize]);
            while p < pairs.len() && pairs[p].0 < k {
                p += 1;
            }
            while p < pairs.len() && pairs[p].0 == k {
                row.push(pairs[p].1);
                p += 1;
            }
            row.sort_unstable();
        }
        for (m, row) in fresh {
            let m = m as usize;
            self.rows[m] = row;
            self.reference[m * D..(m + 1) * D].copy_from_slice(&x[m]);
        }
        self.builds += 1;
    }

    /// Appends the list (rows, build positions, the binning of the last
    /// full build that `update` relies on) to a checkpoint.
    pub(crate) fn save(&self, w: &mut Writer) {
        w.len(self.rows.len());
        for row in &self.rows {
            w.u32s(row);
        }
        w.f64(self.range);
        w.f64(self.skin);
        w.f64s(&self.reference);
        w.u64(self.builds);
        w.u32s(&self.cell);
        w.u64s(&self.start.iter().map(|&s| s as u64).collect::<Vec<_>>());
        w.u32s(&self.members);
    }

    /// The list [`NeighbourList::save`] wrote, for `n` particles.
    pub(crate) fn restore(r: &mut Reader, n: usize) -> Result<Self, EngineError> {
        let rows = r.len(8)?;
        let rows = (0..rows).map(|_| r.u32s()).collect::<Result<Vec<_>, _>>()?;
        let rows = exactly(rows, n, "neighbour rows")?;
        let (range, skin) = (r.f64()?, r.f64()?);
        let reference = r.f64s()?;
        let builds = r.u64()?;
        let cell = exactly(r.u32s()?, n, "neighbour cells")?;
        let start: Vec<usize> = r.u64s()?.into_iter().map(|s| s as usize).collect();
        let members = exactly(r.u32s()?, n, "cell members")?;
        let bad = rows
            .iter()
            .flatten()
            .chain(&members)
            .any(|&j| j as usize >= n)
            || start.windows(2).any(|w| w[0] > w[1])
            || start.last().is_some_and(|&s| s > n)
            || cell.iter().any(|&c| c as usize + 1 >= start.len());
        if bad {
            return Err(malformed("neighbour list"));
        }
        Ok(Self {
            rows,
            range,
            skin,
            reference,
            builds,
            cell,
            start,
            members,
        })
    }

    /// Neighbours of `i`, ascending.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.rows[i]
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
            norm2(&bx.min_image(&x[i], &r)) > lim2
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize, side: f64, mut s: u64) -> Vec<[f64; 2]> {
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * side
        };
        (0..n).map(|_| [rnd(), rnd()]).collect()
    }

    fn brute(bx: &PeriodicBox<2>, x: &[[f64; 2]], i: usize) -> Vec<u32> {
        (0..x.len() as u32)
            .filter(|&j| j as usize != i && norm2(&bx.min_image(&x[i], &x[j as usize])) < 6.25)
            .collect()
    }

    #[test]
    fn matches_brute_force_and_is_sorted() {
        let bx = PeriodicBox::<2>::new(12.0);
        let x = points(60, 12.0, 12345);
        let nl = NeighbourList::build(&bx, &x, 2.0, 0.5);
        for i in 0..x.len() {
            assert_eq!(nl.of(i), brute(&bx, &x, i).as_slice(), "particle {i}");
        }
    }

    #[test]
    fn partial_update_equals_full_rebuild() {
        let bx = PeriodicBox::<2>::new(15.0);
        let mut x = points(120, 15.0, 99);
        let mut nl = NeighbourList::build(&bx, &x, 2.0, 0.5);
        let mut moving = vec![false; x.len()];
        let mut list = vec![];
        let shifts = points(120, 3.0, 7);
        for round in 0..4 {
            for i in (round * 7..x.len()).step_by(11) {
                if !moving[i] {
                    moving[i] = true;
                    list.push(i as u32);
                }
            }
            for &i in &list {
                let i = i as usize;
                x[i] = bx.wrap(&[x[i][0] + shifts[i][0] - 1.5, x[i][1] + shifts[i][1] - 1.5]);
            }
            nl.update(&bx, &x, &moving, &list);
            for i in 0..x.len() {
                assert_eq!(
                    nl.of(i),
                    brute(&bx, &x, i).as_slice(),
                    "round {round}, particle {i}"
                );
            }
        }
    }
}
