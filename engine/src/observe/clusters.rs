//! Cluster statistics of a particle configuration (physics.md section 7).
//!
//! The periodic box `[0, L)^D` is cut into `nb = floor(L)` boxes per axis,
//! each of side `L / nb` (>= 1 = the particle diameter d, as close to d as the
//! box allows). A box is *occupied* if it holds at least one particle centre.
//! Two occupied boxes belong to the same cluster when they are **nearest
//! neighbours on the box lattice, i.e. share a face**: 4 neighbours in 2D, 6 in
//! 3D (2D in general), with periodic boundaries. Boxes that only share an edge
//! or a corner are *not* connected (that would be 8 / 26 neighbours, the
//! next-nearest shells); this is the site-percolation convention that
//! "nearest neighbours" in the spec names.
//!
//! * The **mass** of a cluster is the number of particles whose centres lie in
//!   its boxes (several particles in one box all count); its **size in
//!   boxes** is reported too. For ballistic aggregation the clusters are the
//!   aggregates themselves and this module is not needed for them, but
//!   [`log_binned`] serves both.
//! * Connectivity is found with a union-find (disjoint-set forest) with path
//!   compression and union by size; ties and the order of the output are fixed
//!   rules, so the result does not depend on the order of the particles nor on
//!   the hash function.
//! * **Spanning / wrapping**: a cluster *spans* the box when it wraps around
//!   the periodic box, i.e. contains a closed loop of face-neighbour steps with
//!   a non-zero net displacement (a non-zero winding number). This is detected
//!   by displacement tracking in the union-find (each node stores its integer
//!   lattice displacement from its root, as in Newman & Ziff, Phys. Rev. E
//!   64, 016706 (2001)): joining two boxes that already share a root but whose stored
//!   displacements disagree with the actual step closes a winding loop. A
//!   cluster that merely crosses the periodic boundary (e.g. a blob at a
//!   corner) is one ordinary, non-spanning cluster; a naive "touches two
//!   opposite faces" test cannot tell the two apart.
//! * Cost: O(N) time and memory. Only occupied boxes are stored. When the full
//!   box grid is small compared with N (`nb^D <= 8 N + 4096`) a dense array of
//!   labels is used, otherwise a hash map over occupied boxes (L = 1000 in 3D
//!   has 10^9 boxes, which must not be allocated for a few particles).
//!
//! ```
//! use engine::observe::clusters::cluster_stats;
//! // Two particles in neighbouring boxes and one far away, L = 10 (2D).
//! let s = cluster_stats(10.0, &[[0.5, 0.5], [1.5, 0.5], [5.5, 5.5]]);
//! assert_eq!((s.n_clusters, s.largest), (2, 2));
//! assert_eq!(s.mean_size, 1.5);
//! assert!(!s.spans_box);
//! ```

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Summary of the clusters of one configuration. Masses are numbers of
/// particles.
#[derive(Clone, Debug, PartialEq)]
pub struct ClusterStats {
    /// Number of clusters (>= 1 if there is any particle).
    pub n_clusters: usize,
    /// Mass of the largest cluster, M_max (particles).
    pub largest: usize,
    /// Number-average cluster mass, sum m / n_clusters = N / n_clusters: the
    /// plain mean over clusters, the "mean cluster size" series. 0 for an
    /// empty configuration.
    pub mean_size: f64,
    /// Weight-average (mass-weighted) cluster mass, sum m^2 / sum m: the mean
    /// mass of the cluster a randomly chosen *particle* belongs to. 0 when empty.
    pub weight_average_size: f64,
    /// The weight average without the largest cluster,
    /// (sum m^2 - M_max^2) / (sum m - M_max): the percolation-theory mean
    /// cluster size S, finite through the percolation transition. 0 when there is
    /// only one cluster.
    pub weight_average_without_largest: f64,
    /// Size of the largest cluster in boxes (the cluster with mass M_max; ties
    /// as in [`cluster_list`]).
    pub largest_boxes: usize,
    /// Number of occupied boxes.
    pub occupied_boxes: usize,
    /// Boxes per axis, floor(L).
    pub boxes_per_axis: usize,
    /// True if any cluster wraps around the periodic box (non-zero winding).
    pub spans_box: bool,
}

/// One cluster.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cluster {
    /// Number of particles in the cluster's boxes.
    pub mass: usize,
    /// Number of occupied boxes in the cluster.
    pub boxes: usize,
    /// True if the cluster wraps around the periodic box (non-zero winding).
    pub wraps: bool,
}

/// Cluster statistics of `positions` in the periodic box `[0, side)^D`
/// (positions outside are wrapped). See the module documentation for the
/// definitions.
///
/// # Panics
/// If `side` is not finite or `side < 1` (no box of side >= d fits), if
/// `floor(side)^D` does not fit in a `u64`, or if a position is not finite.
pub fn cluster_stats<const D: usize>(side: f64, positions: &[[f64; D]]) -> ClusterStats {
    let nb = boxes_per_axis(side);
    summarize(&cluster_list(side, positions), nb)
}

/// Every cluster of `positions`, sorted by decreasing mass, ties by decreasing
/// size in boxes, then by the smallest linear box index in the cluster
/// (a canonical order: independent of the particle order). Masses sum to
/// `positions.len()`. Panics as [`cluster_stats`].
pub fn cluster_list<const D: usize>(side: f64, positions: &[[f64; D]]) -> Vec<Cluster> {
    let nb = boxes_per_axis(side);
    let total = (nb as u64).checked_pow(D as u32).unwrap_or_else(|| {
        panic!("cluster statistics: {nb}^{D} boxes do not fit in a u64; the box side L = {side} is too large")
    });
    let dense = total <= 8 * positions.len() as u64 + 4096;
    clusters_with(side, positions, dense)
}

/// Statistics from a cluster list (as returned by [`cluster_list`]) and the
/// number of boxes per axis.
pub fn summarize(clusters: &[Cluster], boxes_per_axis: usize) -> ClusterStats {
    let n_clusters = clusters.len();
    let sum_m: f64 = clusters.iter().map(|c| c.mass as f64).sum();
    let sum_m2: f64 = clusters.iter().map(|c| (c.mass as f64).powi(2)).sum();
    let (largest, largest_boxes) = clusters
        .iter()
        .map(|c| (c.mass, c.boxes))
        .max()
        .unwrap_or((0, 0));
    let ratio = |num: f64, den: f64| if den > 0.0 { num / den } else { 0.0 };
    let l = largest as f64;
    ClusterStats {
        n_clusters,
        largest,
        mean_size: ratio(sum_m, n_clusters as f64),
        weight_average_size: ratio(sum_m2, sum_m),
        weight_average_without_largest: ratio(sum_m2 - l * l, sum_m - l),
        largest_boxes,
        occupied_boxes: clusters.iter().map(|c| c.boxes).sum(),
        boxes_per_axis,
        spans_box: clusters.iter().any(|c| c.wraps),
    }
}

/// Number of boxes per axis, floor(L). Panics if `side` is not finite or < 1.
pub fn boxes_per_axis(side: f64) -> usize {
    assert!(
        side.is_finite() && side >= 1.0,
        "cluster statistics: box side L = {side} must be finite and >= 1 (the particle diameter)"
    );
    side.floor() as usize
}

/// Log-binned cluster-mass distribution with integer-aligned bins.
///
/// Edges are the distinct integers `ceil(10^(k / n_bins_per_decade))`,
/// k = 0, 1, ..., starting at 1 and ending at the first edge > `max_mass`;
/// bin `i` holds the masses `edges[i] <= m < edges[i + 1]`, and its width is
/// the number of integer masses in it, `edges[i + 1] - edges[i]` (>= 1, so the
/// first bins are single masses 1, 2, 3, ... until the logarithmic spacing
/// exceeds one). Returns `(edges, density)` with `edges.len() = density.len() + 1`
/// and
///
/// ```text
/// N(m) = (number of clusters in the bin) / (bin width) / n0
/// ```
///
/// the number of clusters of mass m per unit mass per initial particle, so
/// that `sum_i N_i * width_i * n0` is the number of clusters and
/// `sum_m m N(m) = 1` when every mass is in range. Pass `max_mass = n0` (the
/// initial number of particles) so that every realization and time shares the
/// same edges. Masses 0 or above `max_mass` are not counted.
///
/// # Panics
/// If `n_bins_per_decade == 0`, `max_mass == 0` or `n0 == 0`.
pub fn log_binned(
    masses: &[usize],
    n_bins_per_decade: usize,
    max_mass: usize,
    n0: usize,
) -> (Vec<f64>, Vec<f64>) {
    let edges = log_mass_edges(n_bins_per_decade, max_mass);
    assert!(
        n0 > 0,
        "log_binned: n0 (the initial particle number) must be > 0"
    );
    let mut counts = vec![0usize; edges.len() - 1];
    for &m in masses {
        if m == 0 || m > max_mass {
            continue;
        }
        // Largest i with edges[i] <= m.
        let i = edges.partition_point(|&e| e <= m) - 1;
        counts[i] += 1;
    }
    let density = counts
        .iter()
        .zip(edges.windows(2))
        .map(|(&c, w)| c as f64 / (w[1] - w[0]) as f64 / n0 as f64)
        .collect();
    (edges.into_iter().map(|e| e as f64).collect(), density)
}

/// The integer bin edges of [`log_binned`].
pub fn log_mass_edges(n_bins_per_decade: usize, max_mass: usize) -> Vec<usize> {
    assert!(
        n_bins_per_decade > 0,
        "log_binned: n_bins_per_decade must be > 0"
    );
    assert!(max_mass > 0, "log_binned: max_mass must be > 0");
    let mut edges = vec![1usize];
    let mut k = 1u32;
    while *edges.last().unwrap() <= max_mass {
        let x = 10f64.powf(k as f64 / n_bins_per_decade as f64);
        // Round values within round-off of an integer (10^(10/10) etc.).
        let e = if (x - x.round()).abs() < 1e-9 * x {
            x.round()
        } else {
            x.ceil()
        } as usize;
        if e > *edges.last().unwrap() {
            edges.push(e);
        }
        k += 1;
    }
    edges
}

// ---------------------------------------------------------------------------
// Implementation.

/// `dense` selects a full label grid (`nb^D` entries) instead of a hash map
/// over occupied boxes; both give identical results (tested).
pub(crate) fn clusters_with<const D: usize>(
    side: f64,
    positions: &[[f64; D]],
    dense: bool,
) -> Vec<Cluster> {
    let nb = boxes_per_axis(side);
    let nbu = nb as u64;
    let total = nbu.checked_pow(D as u32).unwrap_or_else(|| {
        panic!("cluster statistics: {nb}^{D} boxes do not fit in a u64; L = {side} is too large")
    });
    let width = side / nb as f64;

    let mut index = if dense {
        BoxIndex::Dense(vec![u32::MAX; total as usize])
    } else {
        BoxIndex::Sparse(HashMap::with_capacity_and_hasher(
            positions.len(),
            Default::default(),
        ))
    };

    // Occupied boxes in order of first appearance: linear id and particle count.
    let mut ids: Vec<u64> = Vec::new();
    let mut counts: Vec<u32> = Vec::new();
    for p in positions {
        let id = linear_id(&box_coords(p, side, width, nb), nbu);
        match index.get(id) {
            Some(k) => counts[k as usize] += 1,
            None => {
                let k = u32::try_from(ids.len()).expect("more than 2^32 occupied boxes");
                index.insert(id, k);
                ids.push(id);
                counts.push(1);
            }
        }
    }

    let n = ids.len();
    let mut uf = UnionFind::<D>::new(n);
    for a in 0..n {
        let ka = coords_of::<D>(ids[a], nbu);
        for axis in 0..D {
            let mut kb = ka;
            kb[axis] = (ka[axis] + 1) % nbu;
            if let Some(b) = index.get(linear_id(&kb, nbu)) {
                let mut step = [0i32; D];
                step[axis] = 1;
                uf.union(a, b as usize, step);
            }
        }
    }
    drop(index);

    // Gather per root: mass, boxes, wraps, smallest box id.
    let mut slot = vec![u32::MAX; n];
    let mut out: Vec<(Cluster, u64)> = Vec::new();
    for a in 0..n {
        let (r, _) = uf.find(a);
        let s = &mut slot[r];
        if *s == u32::MAX {
            *s = out.len() as u32;
            out.push((
                Cluster {
                    mass: 0,
                    boxes: 0,
                    wraps: uf.wraps[r],
                },
                ids[a],
            ));
        }
        let (c, min_id) = &mut out[*s as usize];
        c.mass += counts[a] as usize;
        c.boxes += 1;
        *min_id = (*min_id).min(ids[a]);
    }
    out.sort_unstable_by(|(a, ia), (b, ib)| {
        b.mass
            .cmp(&a.mass)
            .then(b.boxes.cmp(&a.boxes))
            .then(ia.cmp(ib))
    });
    out.into_iter().map(|(c, _)| c).collect()
}

/// Box coordinates of a position, after wrapping into [0, L).
#[inline]
fn box_coords<const D: usize>(p: &[f64; D], side: f64, width: f64, nb: usize) -> [u64; D] {
    let mut k = [0u64; D];
    for a in 0..D {
        assert!(
            p[a].is_finite(),
            "cluster statistics: non-finite position {p:?}"
        );
        let x = p[a].rem_euclid(side);
        // rem_euclid can return `side` itself for tiny negative x; clamp.
        k[a] = ((x / width) as usize).min(nb - 1) as u64;
    }
    k
}

#[inline]
fn linear_id<const D: usize>(k: &[u64; D], nb: u64) -> u64 {
    let mut id = 0;
    for a in (0..D).rev() {
        id = id * nb + k[a];
    }
    id
}

#[inline]
fn coords_of<const D: usize>(mut id: u64, nb: u64) -> [u64; D] {
    let mut k = [0u64; D];
    for a in 0..D {
        k[a] = id % nb;
        id /= nb;
    }
    k
}

enum BoxIndex {
    Dense(Vec<u32>),
    Sparse(HashMap<u64, u32, BuildHasherDefault<Mix64>>),
}

impl BoxIndex {
    #[inline]
    fn get(&self, id: u64) -> Option<u32> {
        match self {
            BoxIndex::Dense(v) => Some(v[id as usize]).filter(|&k| k != u32::MAX),
            BoxIndex::Sparse(m) => m.get(&id).copied(),
        }
    }

    #[inline]
    fn insert(&mut self, id: u64, k: u32) {
        match self {
            BoxIndex::Dense(v) => v[id as usize] = k,
            BoxIndex::Sparse(m) => {
                m.insert(id, k);
            }
        }
    }
}

/// A fixed (unseeded) hasher for u64 keys: the SplitMix64 finaliser. Only
/// lookups go through the map (it is never iterated), so the output would be
/// deterministic with any hasher; a fixed one also makes the cost reproducible.
#[derive(Default)]
struct Mix64(u64);

impl Hasher for Mix64 {
    fn finish(&self) -> u64 {
        let mut z = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = self.0.rotate_left(8) ^ b as u64;
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }
}

/// Union-find over occupied boxes with path compression, union by size and
/// displacement tracking: `offset[x]` is the lattice displacement of box x
/// from its parent in an unwrapped embedding of its cluster.
struct UnionFind<const D: usize> {
    parent: Vec<u32>,
    size: Vec<u32>,
    offset: Vec<[i32; D]>,
    wraps: Vec<bool>,
    path: Vec<u32>,
}

impl<const D: usize> UnionFind<D> {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
            offset: vec![[0; D]; n],
            wraps: vec![false; n],
            path: Vec::new(),
        }
    }

    /// Root of x and the displacement of x from the root; compresses the path.
    fn find(&mut self, x: usize) -> (usize, [i32; D]) {
        let mut r = x;
        while self.parent[r] as usize != r {
            self.path.push(r as u32);
            r = self.parent[r] as usize;
        }
        // Nodes nearest the root first: their parent's offset is already
        // relative to the root.
        while let Some(node) = self.path.pop() {
            let node = node as usize;
            let p = self.parent[node] as usize;
            if p != r {
                let po = self.offset[p];
                for k in 0..D {
                    self.offset[node][k] += po[k];
                }
                self.parent[node] = r as u32;
            }
        }
        let off = if x == r { [0; D] } else { self.offset[x] };
        (r, off)
    }

    /// Joins boxes a and b, where b lies at `step` from a (unwrapped).
    fn union(&mut self, a: usize, b: usize, step: [i32; D]) {
        let (ra, oa) = self.find(a);
        let (rb, ob) = self.find(b);
        if ra == rb {
            // Consistent iff ob - oa == step; otherwise a loop with non-zero winding.
            if (0..D).any(|k| ob[k] - oa[k] != step[k]) {
                self.wraps[ra] = true;
            }
            return;
        }
        // Position of rb relative to ra: pos(b) = pos(a) + step, so
        // rb = ra + oa + step - ob.
        let mut d = [0i32; D];
        for k in 0..D {
            d[k] = oa[k] + step[k] - ob[k];
        }
        let (big, small, d) =
            if self.size[ra] > self.size[rb] || (self.size[ra] == self.size[rb] && ra < rb) {
                (ra, rb, d)
            } else {
                (rb, ra, d.map(|x| -x))
            };
        self.parent[small] = big as u32;
        self.offset[small] = d;
        self.size[big] += self.size[small];
        self.wraps[big] |= self.wraps[small];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn centre<const D: usize>(k: [usize; D]) -> [f64; D] {
        k.map(|x| x as f64 + 0.5)
    }

    fn both<const D: usize>(side: f64, p: &[[f64; D]]) -> Vec<Cluster> {
        let a = clusters_with(side, p, true);
        let b = clusters_with(side, p, false);
        assert_eq!(a, b, "dense and sparse box sets disagree");
        a
    }

    #[test]
    fn three_square_blobs_2d() {
        let mut p = Vec::new();
        for i in 0..2 {
            for j in 0..2 {
                p.push(centre([1 + i, 1 + j])); // 4 boxes
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                p.push(centre([6 + i, 6 + j])); // 9 boxes
            }
        }
        p.push(centre([12, 2])); // 1 box
        let c = both(16.0, &p);
        let masses: Vec<usize> = c.iter().map(|c| c.mass).collect();
        assert_eq!(masses, vec![9, 4, 1]);
        let s = cluster_stats(16.0, &p);
        assert_eq!(s.n_clusters, 3);
        assert_eq!(s.largest, 9);
        assert_eq!(s.occupied_boxes, 14);
        assert!((s.mean_size - 14.0 / 3.0).abs() < 1e-12);
        assert!((s.weight_average_size - 98.0 / 14.0).abs() < 1e-12);
        assert!((s.weight_average_without_largest - 17.0 / 5.0).abs() < 1e-12);
        assert!(!s.spans_box);
    }

    #[test]
    fn several_particles_in_one_box_count_as_mass() {
        let p = [[2.1, 2.1], [2.9, 2.9], [2.5, 2.2], [3.5, 2.5], [7.5, 7.5]];
        let c = both(10.0, &p);
        assert_eq!(
            c,
            vec![
                Cluster {
                    mass: 4,
                    boxes: 2,
                    wraps: false
                },
                Cluster {
                    mass: 1,
                    boxes: 1,
                    wraps: false
                },
            ]
        );
        let s = cluster_stats(10.0, &p);
        assert_eq!((s.largest, s.largest_boxes, s.occupied_boxes), (4, 2, 3));
    }

    #[test]
    fn diagonal_boxes_are_not_neighbours() {
        let c = both(10.0, &[centre([3, 3]), centre([4, 4])]);
        assert_eq!(c.len(), 2);
        let c = both(10.0, &[centre([3, 3, 3]), centre([4, 4, 3])]);
        assert_eq!(c.len(), 2);
    }

    #[test]
    fn blob_3d() {
        let mut p = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    p.push(centre([2 + i, 2 + j, 2 + k]));
                }
            }
        }
        p.push(centre([7, 7, 7]));
        p.push(centre([7, 7, 8]));
        let s = cluster_stats(10.0, &p);
        assert_eq!((s.n_clusters, s.largest, s.occupied_boxes), (2, 27, 29));
        assert!(!s.spans_box);
        assert_eq!(both(10.0, &p).len(), 2);
    }

    #[test]
    fn corner_blob_wraps_through_boundary_without_spanning() {
        // Boxes (0,0), (9,0), (0,9), (9,9): one 2x2 blob across both boundaries.
        let p = [
            centre([0, 0]),
            centre([9, 0]),
            centre([0, 9]),
            centre([9, 9]),
        ];
        let c = both(10.0, &p);
        assert_eq!(
            c,
            vec![Cluster {
                mass: 4,
                boxes: 4,
                wraps: false
            }]
        );
    }

    #[test]
    fn full_row_spans_and_gapped_row_does_not() {
        let row: Vec<[f64; 2]> = (0..10).map(|i| centre([i, 4])).collect();
        let c = both(10.0, &row);
        assert_eq!(
            c,
            vec![Cluster {
                mass: 10,
                boxes: 10,
                wraps: true
            }]
        );
        let gapped: Vec<[f64; 2]> = row.iter().copied().filter(|p| p[0] != 5.5).collect();
        let c = both(10.0, &gapped);
        assert_eq!(
            c,
            vec![Cluster {
                mass: 9,
                boxes: 9,
                wraps: false
            }]
        );
        assert!(!cluster_stats(10.0, &gapped).spans_box);
    }

    #[test]
    fn diagonal_staircase_spans() {
        // (i, i) and (i + 1, i): winds once along (1, 1); touches every row and
        // column but no full row or column is occupied.
        let n = 8;
        let mut p = Vec::new();
        for i in 0..n {
            p.push(centre([i, i]));
            p.push(centre([(i + 1) % n, i]));
        }
        let c = both(n as f64, &p);
        assert_eq!(
            c,
            vec![Cluster {
                mass: 16,
                boxes: 16,
                wraps: true
            }]
        );
        // Without one step it is an open path: no spanning.
        let c = both(n as f64, &p[..p.len() - 1]);
        assert_eq!(
            c,
            vec![Cluster {
                mass: 15,
                boxes: 15,
                wraps: false
            }]
        );
    }

    #[test]
    fn non_integer_side_uses_wider_boxes() {
        // L = 10.5: 10 boxes of side 1.05. x = 10.4 is in box 9, which touches box 0.
        let p = [[10.4, 3.0], [0.2, 3.0], [1.06, 3.0], [2.2, 3.0]];
        let c = both(10.5, &p);
        // Boxes 9, 0, 1 (1.06 / 1.05 > 1), 2 (2.2 / 1.05 = 2.09): one chain.
        assert_eq!(
            c,
            vec![Cluster {
                mass: 4,
                boxes: 4,
                wraps: false
            }]
        );
        assert_eq!(cluster_stats(10.5, &p).boxes_per_axis, 10);
    }

    #[test]
    fn positions_outside_are_wrapped() {
        let p = [[-0.5, 2.5], [-1e-18, 2.5], [10.5, 2.5], [21.5, 2.5]];
        // Boxes 9, 9 (clamped), 0, 1: one cluster.
        let c = both(10.0, &p);
        assert_eq!(
            c,
            vec![Cluster {
                mass: 4,
                boxes: 3,
                wraps: false
            }]
        );
    }

    #[test]
    fn tiny_boxes_wrap_onto_themselves() {
        // Two boxes per axis: a pair along x is a ring. One box: self-neighbour.
        let c = both(2.0, &[[0.5, 0.5], [1.5, 0.5]]);
        assert_eq!(
            c,
            vec![Cluster {
                mass: 2,
                boxes: 2,
                wraps: true
            }]
        );
        let c = both(1.5, &[[0.5, 0.5]]);
        assert_eq!(
            c,
            vec![Cluster {
                mass: 1,
                boxes: 1,
                wraps: true
            }]
        );
    }

    #[test]
    fn dense_and_sparse_agree_on_random_configurations() {
        let mut rng = crate::random::Stream::new(8);
        for &(side, n) in &[(30.0, 8_000), (30.5, 14_000), (40.0, 400)] {
            let p: Vec<[f64; 3]> = (0..n)
                .map(|_| std::array::from_fn(|_| rng.uniform() * side))
                .collect();
            let c = both(side, &p);
            assert_eq!(c.iter().map(|c| c.mass).sum::<usize>(), n);
        }
        let p: Vec<[f64; 2]> = (0..3_000)
            .map(|_| std::array::from_fn(|_| rng.uniform() * 70.0))
            .collect();
        both(70.0, &p);
    }

    #[test]
    fn empty_configuration() {
        let s = cluster_stats::<3>(10.0, &[]);
        assert_eq!((s.n_clusters, s.largest, s.occupied_boxes), (0, 0, 0));
        assert_eq!((s.mean_size, s.weight_average_size), (0.0, 0.0));
        assert!(!s.spans_box);
    }

    #[test]
    fn huge_box_is_sparse() {
        // L = 1000 in 3D: 10^9 boxes, never allocated.
        let p = [[0.5, 0.5, 0.5], [999.5, 0.5, 0.5], [500.0, 500.0, 500.0]];
        let s = cluster_stats(1000.0, &p);
        assert_eq!((s.n_clusters, s.largest), (2, 2));
    }

    #[test]
    #[should_panic(expected = "must be finite and >= 1")]
    fn side_below_one_panics() {
        cluster_stats(0.5, &[[0.1, 0.1]]);
    }

    #[test]
    fn log_edges_are_integer_aligned() {
        assert_eq!(
            log_mass_edges(10, 30),
            vec![1, 2, 3, 4, 6, 7, 8, 10, 13, 16, 20, 26, 32]
        );
        assert_eq!(log_mass_edges(1, 100), vec![1, 10, 100, 1000]);
        assert_eq!(log_mass_edges(1, 1), vec![1, 10]);
    }

    #[test]
    fn log_binned_density() {
        // Edges 1, 10, 100, 1000; n0 = 50.
        let masses = [1, 1, 5, 9, 10, 99, 500, 2000];
        let (edges, dens) = log_binned(&masses, 1, 999, 50);
        assert_eq!(edges, vec![1.0, 10.0, 100.0, 1000.0]);
        assert!((dens[0] - 4.0 / 9.0 / 50.0).abs() < 1e-15);
        assert!((dens[1] - 2.0 / 90.0 / 50.0).abs() < 1e-15);
        assert!((dens[2] - 1.0 / 900.0 / 50.0).abs() < 1e-15);
        // Sum of N * width * n0 = clusters in range (2000 is beyond max_mass).
        let n: f64 = dens
            .iter()
            .zip(edges.windows(2))
            .map(|(d, w)| d * (w[1] - w[0]) * 50.0)
            .sum();
        assert!((n - 7.0).abs() < 1e-12);
    }
}
