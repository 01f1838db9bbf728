//! Cluster statistics (physics.md section 7) against an independent
//! brute-force reference: an O(N^2) breadth-first flood fill over particles,
//! two particles being connected when their boxes coincide or share a face
//! (periodic). Spanning is checked in the reference by assigning unwrapped box
//! coordinates along the search: a cluster wraps iff some edge closes a loop
//! with a non-zero net displacement. Configurations are random, at box
//! occupations around the site-percolation thresholds (0.593 in 2D, 0.312 in
//! 3D, Stauffer & Aharony), so both spanning and non-spanning cases occur.

use engine::observe::clusters::{cluster_list, cluster_stats, Cluster};
use engine::random::Stream;
use std::collections::VecDeque;

fn boxes<const D: usize>(side: f64, p: &[[f64; D]]) -> (Vec<[i64; D]>, i64) {
    let nb = side.floor() as i64;
    let w = side / nb as f64;
    let k = p
        .iter()
        .map(|x| x.map(|c| ((c.rem_euclid(side) / w) as i64).min(nb - 1)))
        .collect();
    (k, nb)
}

/// Minimal periodic displacement from box a to box b if they are equal or
/// face neighbours (needs nb >= 3 for uniqueness).
fn step<const D: usize>(a: &[i64; D], b: &[i64; D], nb: i64) -> Option<[i64; D]> {
    let mut d = [0i64; D];
    let mut nonzero = 0;
    for k in 0..D {
        let mut x = (b[k] - a[k]).rem_euclid(nb);
        if x > nb / 2 {
            x -= nb;
        }
        if x.abs() > 1 {
            return None;
        }
        if x != 0 {
            nonzero += 1;
        }
        d[k] = x;
    }
    (nonzero <= 1).then_some(d)
}

fn brute_force<const D: usize>(side: f64, p: &[[f64; D]]) -> Vec<Cluster> {
    let (k, nb) = boxes(side, p);
    assert!(nb >= 3);
    let n = p.len();
    let mut unwrapped: Vec<Option<[i64; D]>> = vec![None; n];
    let mut out = Vec::new();
    for s in 0..n {
        if unwrapped[s].is_some() {
            continue;
        }
        unwrapped[s] = Some(k[s]);
        let mut queue = VecDeque::from([s]);
        let mut members = vec![s];
        let mut wraps = false;
        while let Some(i) = queue.pop_front() {
            let ui = unwrapped[i].unwrap();
            for j in 0..n {
                if let Some(d) = step(&k[i], &k[j], nb) {
                    let uj: [i64; D] = std::array::from_fn(|a| ui[a] + d[a]);
                    match unwrapped[j] {
                        None => {
                            unwrapped[j] = Some(uj);
                            members.push(j);
                            queue.push_back(j);
                        }
                        Some(old) => wraps |= old != uj,
                    }
                }
            }
        }
        let mut ids: Vec<[i64; D]> = members.iter().map(|&i| k[i]).collect();
        ids.sort();
        ids.dedup();
        out.push(Cluster {
            mass: members.len(),
            boxes: ids.len(),
            wraps,
        });
    }
    out
}

fn canonical(mut c: Vec<Cluster>) -> Vec<(usize, usize, bool)> {
    let mut v: Vec<_> = c.drain(..).map(|c| (c.mass, c.boxes, c.wraps)).collect();
    v.sort();
    v
}

fn random_positions<const D: usize>(s: &mut Stream, n: usize, side: f64) -> Vec<[f64; D]> {
    (0..n)
        .map(|_| std::array::from_fn(|_| s.uniform() * side))
        .collect()
}

/// N uniform points in nb^D boxes occupy a fraction 1 - exp(-N / nb^D).
fn n_for_occupation(occ: f64, boxes: f64) -> usize {
    (-(1.0 - occ).ln() * boxes).round() as usize
}

#[test]
fn random_2d_matches_flood_fill() {
    let mut rng = Stream::new(2024);
    let (mut spanning, mut not_spanning) = (0, 0);
    for (trial, &side) in [12.0f64, 12.7, 15.0, 20.0]
        .iter()
        .cycle()
        .take(24)
        .enumerate()
    {
        let occ = [0.45, 0.55, 0.6, 0.65, 0.75, 0.3][trial % 6];
        let nb = side.floor();
        let n = n_for_occupation(occ, nb * nb);
        let p = random_positions::<2>(&mut rng, n, side);
        let got = cluster_list(side, &p);
        assert_eq!(got.iter().map(|c| c.mass).sum::<usize>(), n);
        let s = cluster_stats(side, &p);
        if s.spans_box {
            spanning += 1;
        } else {
            not_spanning += 1;
        }
        assert_eq!(
            canonical(got),
            canonical(brute_force(side, &p)),
            "trial {trial}"
        );
    }
    assert!(
        spanning >= 3 && not_spanning >= 3,
        "{spanning} / {not_spanning}"
    );
}

#[test]
fn random_3d_matches_flood_fill() {
    let mut rng = Stream::new(77);
    let (mut spanning, mut not_spanning) = (0, 0);
    for (trial, &side) in [6.0f64, 7.5, 8.0].iter().cycle().take(18).enumerate() {
        let occ = [0.2, 0.28, 0.32, 0.36, 0.45, 0.1][trial % 6];
        let nb = side.floor();
        let n = n_for_occupation(occ, nb.powi(3));
        let p = random_positions::<3>(&mut rng, n, side);
        let got = cluster_list(side, &p);
        if cluster_stats(side, &p).spans_box {
            spanning += 1;
        } else {
            not_spanning += 1;
        }
        assert_eq!(
            canonical(got),
            canonical(brute_force(side, &p)),
            "trial {trial}"
        );
    }
    assert!(
        spanning >= 2 && not_spanning >= 2,
        "{spanning} / {not_spanning}"
    );
}

#[test]
fn independent_of_particle_order() {
    let mut rng = Stream::new(5);
    let side = 30.0;
    let mut p = random_positions::<2>(&mut rng, 600, side);
    let a = cluster_list(side, &p);
    // Fisher-Yates shuffle.
    for i in (1..p.len()).rev() {
        p.swap(i, rng.below(i + 1));
    }
    assert_eq!(a, cluster_list(side, &p));
    // Output sorted by decreasing mass.
    assert!(a.windows(2).all(|w| w[0].mass >= w[1].mass));
}

/// Three blobs of 4, 9 and 1 boxes with 2 particles per box, one of them
/// crossing the periodic corner: masses 18, 8, 2.
#[test]
fn hand_built_lattice_with_corner_blob() {
    let side = 11.0;
    let mut p = Vec::new();
    let mut put = |i: usize, j: usize| {
        p.push([i as f64 + 0.25, j as f64 + 0.25]);
        p.push([i as f64 + 0.75, j as f64 + 0.6]);
    };
    for (i, j) in [(10, 10), (0, 10), (10, 0), (0, 0)] {
        put(i, j);
    }
    for i in 4..7 {
        for j in 4..7 {
            put(i, j);
        }
    }
    put(8, 1);
    let s = cluster_stats(side, &p);
    assert_eq!(s.n_clusters, 3);
    assert_eq!((s.largest, s.largest_boxes), (18, 9));
    assert_eq!(s.occupied_boxes, 14);
    assert!((s.mean_size - 28.0 / 3.0).abs() < 1e-12);
    assert!((s.weight_average_size - (18.0f64.powi(2) + 64.0 + 4.0) / 28.0).abs() < 1e-12);
    assert!(!s.spans_box);
    assert_eq!(
        canonical(cluster_list(side, &p)),
        canonical(brute_force(side, &p))
    );
}

/// Cost check (run with `--ignored`): 10^6 particles in 3D, dense grid
/// (phi = 0.2, L = 138) and sparse set (L = 1000, 10^9 boxes).
#[test]
#[ignore]
fn cost_at_one_million_particles() {
    let mut rng = Stream::new(1);
    for side in [138.0, 1000.0] {
        let p = random_positions::<3>(&mut rng, 1_000_000, side);
        let t = std::time::Instant::now();
        let s = cluster_stats(side, &p);
        eprintln!(
            "L = {side}: {:?}, {} clusters, M_max = {}",
            t.elapsed(),
            s.n_clusters,
            s.largest
        );
    }
}
