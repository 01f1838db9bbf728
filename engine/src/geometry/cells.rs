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

impl<const D: usize> CellGrid<D> {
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
    /// (+1 or -1): the far slab of the new neighbourhood.
    #[inline]
    pub fn for_each_new_neighbour(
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
    fn narrow_box_is_one_cell() {
        let g = CellGrid::<2>::new(2.5, 1.0);
        assert_eq!(g.per_axis, 1);
        let mut n = 0;
        g.for_each_neighbour(0, |_| n += 1);
        assert_eq!(n, 1);
    }
}
