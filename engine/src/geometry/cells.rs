//! A uniform grid of cubic cells over the periodic box. A cell is at least as
//! wide as the largest particle diameter, so two particles can touch only if
//! their cells are equal or adjacent (the 3^D neighbourhood). When the box is
//! narrower than three cells, the grid degenerates to a single cell and every
//! pair is a neighbour (tiny boxes, N = 2).

use super::vector::Vector;

#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize> {
    /// Cells along each axis (1, or >= 3).
    pub per_axis: usize,
    /// Cell width = L / per_axis >= the interaction range.
    pub width: f64,
    /// Total number of cells, per_axis^D.
    pub count: usize,
}

/// Most cells per particle a grid for `n` particles gets (see
/// [`CellGrid::for_particles`]).
pub const MAX_CELLS_PER_PARTICLE: usize = 8;

impl<const D: usize> CellGrid<D> {
    /// The finest grid over a box of side `side` whose cells are at least
    /// `min_width` wide and which has at most [`MAX_CELLS_PER_PARTICLE`]
    /// cells per particle. In a dilute gas (phi below about 0.1 in 2D, 0.06
    /// in 3D) cells of one diameter would be mostly empty: every O(cells)
    /// pass (re-sorting memory, rebuilding the cell lists) would cost far
    /// more than the particles, and the head array alone could exceed the
    /// memory of the particles (found with phi = 1e-4, L = 300 in 3D:
    /// 2.7e7 cells for 5157 particles ran at 100 collisions/s). Coarser
    /// cells are still correct (cells are at least `min_width` wide).
    pub fn for_particles(side: f64, min_width: f64, n: usize) -> Self {
        let cells = (MAX_CELLS_PER_PARTICLE * n.max(1)) as f64;
        let width = min_width.max(side / cells.powf(1.0 / D as f64));
        Self::new(side, width)
    }

    /// The finest grid over a box of side `side` whose cells are at least
    /// `min_width` wide.
    pub fn new(side: f64, min_width: f64) -> Self {
        let mut per_axis = (side / min_width).floor() as usize;
        // Guard against round-off making a cell a hair narrower than min_width.
        while per_axis > 0 && side / (per_axis as f64) < min_width {
            per_axis -= 1;
        }
        if per_axis < 3 {
            per_axis = 1;
        }
        // Keep the number of cells addressable by u32 (and memory bounded).
        let max_axis = (u32::MAX as f64).powf(1.0 / D as f64).floor() as usize;
        per_axis = per_axis.min(max_axis).max(1);
        Self::with_per_axis(side, per_axis)
    }

    /// The grid of `per_axis` cells along each axis over a box of side
    /// `side` (restoring a grid [`CellGrid::new`] chose).
    pub fn with_per_axis(side: f64, per_axis: usize) -> Self {
        Self {
            per_axis,
            width: side / per_axis as f64,
            count: per_axis.pow(D as u32),
        }
    }

    /// Integer coordinates of the cell holding point `p` (clamped into the grid).
    #[inline]
    pub fn coords_of(&self, p: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for k in 0..D {
            let x = (p[k] / self.width).floor();
            c[k] = if x < 0.0 {
                0
            } else {
                (x as usize).min(self.per_axis - 1)
            };
        }
        c
    }

    #[inline]
    pub fn index(&self, c: &[usize; D]) -> usize {
        let mut idx = 0;
        for k in (0..D).rev() {
            idx = idx * self.per_axis + c[k];
        }
        idx
    }

    #[inline]
    pub fn coords(&self, mut idx: usize) -> [usize; D] {
        let mut c = [0usize; D];
        for k in 0..D {
            c[k] = idx % self.per_axis;
            idx /= self.per_axis;
        }
        c
    }

    #[inline]
    pub fn cell_of(&self, p: &Vector<D>) -> usize {
        self.index(&self.coords_of(p))
    }

    /// Calls `f` with every cell of the 3^D neighbourhood of `cell` (itself
    /// included), each once.
    #[inline]
    pub fn for_each_neighbour(&self, cell: usize, mut f: impl FnMut(usize)) {
        if self.per_axis == 1 {
            f(0);
            return;
        }
        let c = self.coords(cell);
        let n = self.per_axis;
        let total = 3usize.pow(D as u32);
        for m in 0..total {
            let mut rest = m;
            let mut idx = 0;
            let mut stride = 1;
            for k in 0..D {
                let off = rest % 3; // 0 -> -1, 1 -> 0, 2 -> +1
                rest /= 3;
                let ck = (c[k] + n + off - 1) % n;
                idx += ck * stride;
                stride *= n;
            }
            f(idx);
        }
    }

    /// Calls `f` with the 3^(D-1) cells that enter the neighbourhood when a
    /// particle moves from `cell` one step along `axis` in direction `dir`
    /// (+1 or -1): the far slab of the new neighbourhood. The event loop uses
    /// [`Self::for_each_new_neighbour_image`]; this plain version is the
    /// tests' reference for it.
    #[cfg(test)]
    fn for_each_new_neighbour(
        &self,
        new_cell: usize,
        axis: usize,
        dir: i32,
        mut f: impl FnMut(usize),
    ) {
        if self.per_axis == 1 {
            return;
        }
        let c = self.coords(new_cell);
        let n = self.per_axis;
        let total = 3usize.pow(D as u32 - 1);
        for m in 0..total {
            let mut rest = m;
            let mut idx = 0;
            let mut stride = 1;
            for k in 0..D {
                let ck = if k == axis {
                    if dir > 0 {
                        (c[k] + 1) % n
                    } else {
                        (c[k] + n - 1) % n
                    }
                } else {
                    let off = rest % 3;
                    rest /= 3;
                    (c[k] + n + off - 1) % n
                };
                idx += ck * stride;
                stride *= n;
            }
            f(idx);
        }
    }
}

impl<const D: usize> CellGrid<D> {
    /// Per-axis neighbour cell offsets (already multiplied by the axis
    /// stride) and the periodic image shift that brings a particle of that
    /// cell next to one in the cell at coordinates `cc`: (lo, same, hi).
    /// Takes coordinates, not an index: the event loop decodes a cell once
    /// per event (integer divisions) and reuses it for the crossing.
    #[inline(always)]
    fn axis_images(&self, cc: &[usize; D], side: f64) -> ([[usize; 3]; D], [[f64; 3]; D]) {
        let n = self.per_axis;
        let mut idx = [[0usize; 3]; D];
        let mut sh = [[0.0f64; 3]; D];
        let mut stride = 1;
        for k in 0..D {
            let ck = cc[k];
            let (lo, slo) = if ck == 0 {
                (n - 1, -side)
            } else {
                (ck - 1, 0.0)
            };
            let (hi, shi) = if ck == n - 1 {
                (0, side)
            } else {
                (ck + 1, 0.0)
            };
            idx[k] = [lo * stride, ck * stride, hi * stride];
            sh[k] = [slo, 0.0, shi];
            stride *= n;
        }
        (idx, sh)
    }

    /// Calls `f(cell, shift)` for the 3^D neighbourhood of the cell at
    /// coordinates `cc`, where `shift` is the periodic image shift to add to
    /// the positions of that cell's particles. Requires `per_axis >= 3`.
    #[inline(always)]
    pub fn for_each_neighbour_image(
        &self,
        cc: &[usize; D],
        side: f64,
        mut f: impl FnMut(usize, &[f64; D]),
    ) {
        let (idx, sh) = self.axis_images(cc, side);
        if D == 2 {
            for b in 0..3 {
                for a in 0..3 {
                    let mut s = [0.0; D];
                    s[0] = sh[0][a];
                    s[1] = sh[1][b];
                    f(idx[0][a] + idx[1][b], &s);
                }
            }
        } else {
            for c in 0..3 {
                for b in 0..3 {
                    for a in 0..3 {
                        let mut s = [0.0; D];
                        s[0] = sh[0][a];
                        s[1] = sh[1][b];
                        s[2] = sh[2][c];
                        f(idx[0][a] + idx[1][b] + idx[2][c], &s);
                    }
                }
            }
        }
    }

    /// Calls `f(cell, shift)` for the 3^(D-1) cells that enter the
    /// neighbourhood when a particle moves into the cell at coordinates `cc`
    /// one step along `axis` in direction `dir` (+1 or -1), with the periodic
    /// image shift of each (as in [`Self::for_each_neighbour_image`]).
    #[inline(always)]
    pub fn for_each_new_neighbour_image(
        &self,
        cc: &[usize; D],
        axis: usize,
        dir: i32,
        side: f64,
        mut f: impl FnMut(usize, &[f64; D]),
    ) {
        let (mut idx, mut sh) = self.axis_images(cc, side);
        let far = if dir > 0 { 2 } else { 0 };
        idx[axis] = [idx[axis][far]; 3];
        sh[axis] = [sh[axis][far]; 3];
        // Along `axis` only the far layer: iterate the other axes fully.
        if D == 2 {
            let o = 1 - axis;
            for a in 0..3 {
                let mut s = [0.0; D];
                s[axis] = sh[axis][0];
                s[o] = sh[o][a];
                f(idx[axis][0] + idx[o][a], &s);
            }
        } else {
            let (o1, o2) = match axis {
                0 => (1, 2),
                1 => (0, 2),
                _ => (0, 1),
            };
            for b in 0..3 {
                for a in 0..3 {
                    let mut s = [0.0; D];
                    s[axis] = sh[axis][0];
                    s[o1] = sh[o1][a];
                    s[o2] = sh[o2][b];
                    f(idx[axis][0] + idx[o1][a] + idx[o2][b], &s);
                }
            }
        }
    }
}

/// The cells a prediction scans, as per-axis choices: along axis k the
/// cells `idx[k][0..extent[k]]` (strides included) with periodic image shifts
/// `shift[k][..]`. A cell of the set is named by a code holding its choice
/// on axis k in bits 2k..2k+2, so a candidate carries one byte instead of
/// its shift vector.
#[derive(Clone, Copy, Debug)]
pub struct Neighbourhood<const D: usize> {
    idx: [[usize; 3]; D],
    shift: [[f64; 3]; D],
    extent: [usize; D],
    /// Whether any cell of the set is across the periodic boundary (every
    /// shift is zero otherwise: most sets, at any but the smallest N).
    pub wraps: bool,
}

impl<const D: usize> Neighbourhood<D> {
    /// Calls `f(cell, code)` for every cell of the set, in the order of
    /// [`CellGrid::for_each_neighbour_image`] (axis 0 fastest).
    #[inline(always)]
    pub fn for_each(&self, mut f: impl FnMut(usize, u8)) {
        let (idx, e) = (&self.idx, &self.extent);
        if D == 2 {
            for b in 0..e[1] {
                for a in 0..e[0] {
                    f(idx[0][a] + idx[1][b], (a | b << 2) as u8);
                }
            }
        } else {
            for c in 0..e[2] {
                for b in 0..e[1] {
                    for a in 0..e[0] {
                        f(
                            idx[0][a] + idx[1][b] + idx[2][c],
                            (a | b << 2 | c << 4) as u8,
                        );
                    }
                }
            }
        }
    }

    /// Whether the set is rows of three consecutive cells (along axis 0, the
    /// fastest index) with no periodic image among them: then
    /// [`Self::for_each_row`] names it by the rows' first cells.
    #[inline(always)]
    pub fn in_rows_of_three(&self) -> bool {
        !self.wraps && self.extent[0] == 3
    }

    /// The first cell of every row of three, in the order of
    /// [`Self::for_each`] (valid when [`Self::in_rows_of_three`]).
    #[inline(always)]
    pub fn for_each_row(&self, mut f: impl FnMut(usize)) {
        debug_assert!(self.in_rows_of_three());
        let (idx, e) = (&self.idx, &self.extent);
        if D == 2 {
            for b in 0..e[1] {
                f(idx[0][0] + idx[1][b]);
            }
        } else {
            for c in 0..e[2] {
                for b in 0..e[1] {
                    f(idx[0][0] + idx[1][b] + idx[2][c]);
                }
            }
        }
    }

    /// The periodic image shift of the cell named `code`.
    #[inline(always)]
    pub fn shift(&self, code: u8) -> Vector<D> {
        let mut s = [0.0; D];
        for k in 0..D {
            s[k] = self.shift[k][((code >> (2 * k)) & 3) as usize];
        }
        s
    }
}

impl<const D: usize> CellGrid<D> {
    /// The 3^D neighbourhood of `cell` (see [`Self::for_each_neighbour_image`]).
    /// Requires `per_axis >= 3`.
    #[inline(always)]
    pub fn neighbourhood(&self, cc: &[usize; D], side: f64) -> Neighbourhood<D> {
        let (idx, shift) = self.axis_images(cc, side);
        let wraps = shift.iter().any(|s| s[0] != 0.0 || s[2] != 0.0);
        Neighbourhood {
            idx,
            shift,
            extent: [3; D],
            wraps,
        }
    }

    /// The 3^(D-1) cells that enter the neighbourhood when a particle moves
    /// into `new_cell` one step along `axis` in direction `dir` (see
    /// [`Self::for_each_new_neighbour_image`]).
    #[inline(always)]
    pub fn new_slab(&self, cc: &[usize; D], axis: usize, dir: i32, side: f64) -> Neighbourhood<D> {
        let (mut idx, mut shift) = self.axis_images(cc, side);
        let far = if dir > 0 { 2 } else { 0 };
        idx[axis][0] = idx[axis][far];
        shift[axis][0] = shift[axis][far];
        let mut extent = [3; D];
        extent[axis] = 1;
        let wraps = (0..D).any(|k| (0..extent[k]).any(|m| shift[k][m] != 0.0));
        Neighbourhood {
            idx,
            shift,
            extent,
            wraps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbourhood_is_3_to_the_d_distinct_cells() {
        let g = CellGrid::<3>::new(10.0, 1.0);
        assert_eq!(g.per_axis, 10);
        let mut seen = vec![];
        g.for_each_neighbour(0, |c| seen.push(c));
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 27);
        let mut slab = vec![];
        g.for_each_new_neighbour(g.index(&[1, 0, 0]), 0, 1, |c| slab.push(g.coords(c)));
        assert_eq!(slab.len(), 9);
        assert!(slab.iter().all(|c| c[0] == 2));
    }

    #[test]
    fn image_iteration_matches_plain_iteration() {
        let g = CellGrid::<3>::new(5.0, 1.0);
        for cell in [0, 7, g.count - 1] {
            let mut plain = vec![];
            g.for_each_neighbour(cell, |c| plain.push(c));
            let mut img = vec![];
            g.for_each_neighbour_image(&g.coords(cell), 5.0, |c, s| {
                // A particle at the centre of c, shifted, is within 1.5 cells of the centre of `cell`.
                let (a, b) = (g.coords(cell), g.coords(c));
                for k in 0..3 {
                    let d = (b[k] as f64 - a[k] as f64) * g.width + s[k];
                    assert!(d.abs() <= g.width + 1e-12);
                }
                img.push(c)
            });
            plain.sort();
            img.sort();
            assert_eq!(plain, img);
            let mut slab = vec![];
            g.for_each_new_neighbour(cell, 1, -1, |c| slab.push(c));
            let mut slab_img = vec![];
            g.for_each_new_neighbour_image(&g.coords(cell), 1, -1, 5.0, |c, s| {
                let (a, b) = (g.coords(cell), g.coords(c));
                assert!(((b[1] as f64 - a[1] as f64) * g.width + s[1] + g.width).abs() < 1e-12);
                slab_img.push(c)
            });
            slab.sort();
            slab_img.sort();
            assert_eq!(slab, slab_img);
        }
    }

    #[test]
    fn neighbourhoods_match_the_image_iterations() {
        let side = 6.0;
        let g = CellGrid::<3>::new(side, 1.0);
        for cell in [0, 43, g.count - 1] {
            let mut plain = vec![];
            g.for_each_neighbour_image(&g.coords(cell), side, |c, s| plain.push((c, *s)));
            let nb = g.neighbourhood(&g.coords(cell), side);
            let mut coded = vec![];
            nb.for_each(|c, code| coded.push((c, nb.shift(code))));
            assert_eq!(plain, coded);
            for (axis, dir) in [(0, 1), (1, -1), (2, 1)] {
                let mut plain = vec![];
                g.for_each_new_neighbour_image(&g.coords(cell), axis, dir, side, |c, s| {
                    plain.push((c, *s))
                });
                let nb = g.new_slab(&g.coords(cell), axis, dir, side);
                let mut coded = vec![];
                nb.for_each(|c, code| coded.push((c, nb.shift(code))));
                plain.sort_by_key(|p| p.0);
                coded.sort_by_key(|p| p.0);
                assert_eq!(plain, coded);
            }
        }
    }

    /// The rows of three name the same cells in the same order as the
    /// per-cell iteration (the scan keeps the first of equal times, so the
    /// order is part of the result), wherever they apply: every set without
    /// an image except slabs across axis 0; sets with an image never use them.
    #[test]
    fn rows_of_three_are_the_cells_in_order() {
        fn check<const D: usize>(side: f64) {
            let g = CellGrid::<D>::new(side, 1.0);
            let (mut full, mut slabs) = (0, 0);
            for cell in 0..g.count {
                let cc = g.coords(cell);
                let mut sets = vec![(g.neighbourhood(&cc, side), true)];
                for axis in 0..D {
                    for dir in [-1, 1] {
                        sets.push((g.new_slab(&cc, axis, dir, side), false));
                    }
                }
                for (nb, is_full) in sets {
                    let mut cells = vec![];
                    nb.for_each(|c, _| cells.push(c));
                    if !nb.in_rows_of_three() {
                        continue;
                    }
                    assert!(!nb.wraps);
                    let mut rows = vec![];
                    nb.for_each_row(|first| rows.extend(first..first + 3));
                    assert_eq!(rows, cells, "cell {cell}");
                    if is_full {
                        full += 1;
                    } else {
                        slabs += 1;
                    }
                }
            }
            // Interior cells: (n - 2)^D full sets, and slabs along D - 1 axes.
            let inner = (g.per_axis - 2).pow(D as u32);
            assert_eq!(full, inner);
            assert!(slabs >= 2 * (D - 1) * inner, "{slabs}");
        }
        check::<2>(7.0);
        check::<3>(6.0);
    }

    #[test]
    fn dilute_grids_have_a_bounded_number_of_cells() {
        // Dense: the diameter decides (10^3 cells for 1000 particles).
        assert_eq!(CellGrid::<3>::for_particles(10.0, 1.0, 1000).per_axis, 10);
        // phi = 1e-4, L = 300 in 3D: 5157 particles get at most 8 cells each.
        let g = CellGrid::<3>::for_particles(300.0, 1.0, 5157);
        assert!(g.count <= 8 * 5157 && g.per_axis >= 3, "{g:?}");
        assert!(g.width >= 1.0);
        let g = CellGrid::<2>::for_particles(1000.0, 1.0, 10);
        assert!(g.count <= 80 && g.width >= 1.0, "{g:?}");
    }

    #[test]
    fn narrow_box_is_one_cell() {
        let g = CellGrid::<2>::new(2.5, 1.0);
        assert_eq!(g.per_axis, 1);
        let mut n = 0;
        g.for_each_neighbour(0, |_| n += 1);
        assert_eq!(n, 1);
    }
}
