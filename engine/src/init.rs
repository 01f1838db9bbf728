//! Initial states (physics.md section 1): non-overlapping positions, by
//! random sequential insertion at moderate density or a lattice (FCC in 3D,
//! a triangular-like lattice in 2D) with vacancies at high density, and
//! Gaussian velocities with zero total momentum rescaled to T(0) = 1 exactly.

use crate::error::EngineError;
use crate::geometry::vector::{norm2, Vector};
use crate::geometry::{CellGrid, PeriodicBox};
use crate::random::Stream;

/// Above this phi an elastic hard-sphere gas in equilibrium is not a
/// fluid: spheres freeze at 0.494 (fluid-crystal coexistence up to 0.545;
/// Hoover & Ree, J. Chem. Phys. 49, 3609 (1968)); disks meet liquid-
/// hexatic coexistence at 0.700, hexatic at 0.716 and solid at 0.720
/// (Bernard & Krauth, PRL 107, 155704 (2011)). A lattice start there
/// keeps much of its order instead of melting.
pub fn fluid_limit(dim: usize) -> f64 {
    if dim == 2 {
        0.700
    } else {
        0.494
    }
}

/// What an elastic gas above [`fluid_limit`] is in equilibrium, and the
/// particles' name: ("hexatic or solid", "disk") in 2D.
pub fn beyond_fluid_limit(dim: usize) -> (&'static str, &'static str) {
    if dim == 2 {
        ("liquid-hexatic coexistence, hexatic or solid", "disk")
    } else {
        ("fluid-crystal coexistence or a crystal", "sphere")
    }
}

/// Above this phi, random insertion is replaced by a lattice start.
pub fn insertion_limit(dim: usize) -> f64 {
    if dim == 2 {
        0.45
    } else {
        0.25
    }
}

/// Random sequential insertion of `n` unit-diameter spheres; fails (never
/// loops forever) after `50 n + 10^5` rejected attempts.
pub fn random_positions<const D: usize>(
    rng: &mut Stream,
    bx: &PeriodicBox<D>,
    n: usize,
) -> Result<Vec<Vector<D>>, EngineError> {
    random_positions_around(rng, bx, vec![], n)
}

/// Random sequential insertion around already placed, non-overlapping
/// particles `fixed` (which come first in the result), up to `n` in all.
pub fn random_positions_around<const D: usize>(
    rng: &mut Stream,
    bx: &PeriodicBox<D>,
    fixed: Vec<Vector<D>>,
    n: usize,
) -> Result<Vec<Vector<D>>, EngineError> {
    // Cells at least one diameter wide and at most a few per particle (a
    // dilute box would otherwise allocate mostly empty cells), each holding
    // a linked list of the centres placed in it.
    let grid = CellGrid::<D>::for_particles(bx.side, 1.0, n);
    const NONE: u32 = u32::MAX;
    let single = grid.per_axis == 1;
    let mut head = vec![NONE; if single { 0 } else { grid.count }];
    let mut next: Vec<u32> = Vec::with_capacity(n);
    let mut pos: Vec<Vector<D>> = Vec::with_capacity(n);
    let place = |x: Vector<D>, pos: &mut Vec<Vector<D>>, head: &mut [u32], next: &mut Vec<u32>| {
        if !single {
            let c = grid.cell_of(&x);
            next.push(head[c]);
            head[c] = pos.len() as u32;
        }
        pos.push(x);
    };
    for x in fixed {
        place(bx.wrap(&x), &mut pos, &mut head, &mut next);
    }
    let max_rejects = 50 * n as u64 + 100_000;
    let mut rejects = 0u64;
    while pos.len() < n {
        let mut x = [0.0; D];
        for v in x.iter_mut() {
            *v = rng.uniform() * bx.side;
        }
        let ok = if single {
            pos.iter().all(|p| norm2(&bx.min_image(&x, p)) >= 1.0)
        } else {
            let mut ok = true;
            grid.for_each_neighbour_image(&grid.coords_of(&x), bx.side, |nc, sh| {
                let mut j = head[nc];
                while ok && j != NONE {
                    let p = &pos[j as usize];
                    let mut d2 = 0.0;
                    for k in 0..D {
                        let d = x[k] - p[k] - sh[k];
                        d2 += d * d;
                    }
                    ok = d2 >= 1.0;
                    j = next[j as usize];
                }
            });
            ok
        };
        if ok {
            place(x, &mut pos, &mut head, &mut next);
        } else {
            rejects += 1;
            if rejects > max_rejects {
                let phi = n as f64 * crate::spec::unit_sphere_volume(D) / bx.volume();
                return Err(EngineError::PackingFailed {
                    n,
                    phi,
                    attempts: rejects,
                    remedy: format!("random insertion gave up after {rejects} rejected attempts; lower phi or enlarge the box (L)"),
                });
            }
        }
    }
    Ok(pos)
}

/// The lattice of a dense start for `n` spheres in a box of side `side`:
/// in 3D `(mx, my, mz)` face-centred orthorhombic cells of 4 sites, in 2D
/// `(nx, ny, 1)` sites in ny (even) staggered rows, chosen to maximise the
/// nearest-neighbour distance, which is returned last. A pure function of
/// its arguments, so validation can tell before running whether a start fits.
pub fn lattice_shape(dim: usize, side: f64, n: usize) -> (usize, usize, usize, f64) {
    let l = side;
    if dim == 3 {
        let top = (n as f64 / 4.0).cbrt().ceil() as usize + 2;
        let mut best = (1usize, 1usize, 1usize, 0.0f64);
        for mx in 1..=top {
            for my in 1..=top {
                // A larger mz only narrows the cells: the fewest that hold n is best.
                let mz = n.div_ceil(4 * mx * my).max(1);
                if mz > top {
                    continue;
                }
                let (ax, ay, az) = (l / mx as f64, l / my as f64, l / mz as f64);
                let d = ax
                    .min(ay)
                    .min(az)
                    .min(0.5 * (ax * ax + ay * ay).sqrt())
                    .min(0.5 * (ax * ax + az * az).sqrt())
                    .min(0.5 * (ay * ay + az * az).sqrt());
                if d > best.3 {
                    best = (mx, my, mz, d);
                }
            }
        }
        best
    } else {
        let mut best: Option<(usize, usize, f64)> = None;
        let mut ny = 2;
        while ny <= 2 * n + 2 {
            let nx = n.div_ceil(ny).max(1);
            let ax = l / nx as f64;
            let ay = l / ny as f64;
            let d = ax.min((0.25 * ax * ax + ay * ay).sqrt()).min(2.0 * ay);
            if best.is_none_or(|b| d > b.2) {
                best = Some((nx, ny, d));
            }
            ny += 2;
        }
        let (nx, ny, d) = best.unwrap_or((1, 2, 0.0));
        (nx, ny, 1, d)
    }
}

/// Whether the lattice of [`lattice_shape`] holds `n` non-overlapping unit
/// spheres; `Err(nearest-neighbour distance)` if not.
pub fn lattice_fits(dim: usize, side: f64, n: usize) -> Result<(), f64> {
    let (a, b, c, nn) = lattice_shape(dim, side, n);
    let sites = if dim == 3 { 4 * a * b * c } else { a * b };
    if nn < 1.0 + 1e-9 || sites < n {
        Err(nn)
    } else {
        Ok(())
    }
}

/// `n` sites chosen at random from a lattice filling the box: FCC in 3D,
/// staggered rows in 2D, with nearest-neighbour distance >= 1.
pub fn lattice_positions<const D: usize>(
    rng: &mut Stream,
    bx: &PeriodicBox<D>,
    n: usize,
) -> Result<Vec<Vector<D>>, EngineError> {
    let l = bx.side;
    let mut sites: Vec<Vector<D>> = Vec::new();
    let (mx, my, mz, nn) = lattice_shape(D, l, n);
    if D == 3 {
        let (ax, ay, az) = (l / mx as f64, l / my as f64, l / mz as f64);
        let basis = [
            [0.0, 0.0, 0.0],
            [0.5, 0.5, 0.0],
            [0.5, 0.0, 0.5],
            [0.0, 0.5, 0.5],
        ];
        for ix in 0..mx {
            for iy in 0..my {
                for iz in 0..mz {
                    for b in &basis {
                        let mut x = [0.0; D];
                        x[0] = (ix as f64 + b[0] + 0.25) * ax;
                        x[1] = (iy as f64 + b[1] + 0.25) * ay;
                        x[2] = (iz as f64 + b[2] + 0.25) * az;
                        sites.push(x);
                    }
                }
            }
        }
    } else {
        let (nx, ny) = (mx, my);
        let ax = l / nx as f64;
        let ay = l / ny as f64;
        for iy in 0..ny {
            for ix in 0..nx {
                let mut x = [0.0; D];
                x[0] = (ix as f64 + 0.25 + if iy % 2 == 1 { 0.5 } else { 0.0 }) * ax;
                x[1] = (iy as f64 + 0.5) * ay;
                sites.push(x);
            }
        }
    }
    if lattice_fits(D, l, n).is_err() {
        let phi = n as f64 * crate::spec::unit_sphere_volume(D) / bx.volume();
        return Err(EngineError::PackingFailed {
            n,
            phi,
            attempts: 0,
            remedy: format!(
                "no lattice start fits this box either (nearest-neighbour distance {nn:.4} < 1); \
                 lower phi or change L"
            ),
        });
    }
    // Choose n of the sites uniformly at random (partial Fisher-Yates).
    for k in 0..n {
        let r = k + rng.below(sites.len() - k);
        sites.swap(k, r);
    }
    sites.truncate(n);
    Ok(sites.into_iter().map(|x| bx.wrap(&x)).collect())
}

/// Gaussian velocities, zero total momentum, T = (1/(D N)) sum v^2 = `temperature` exactly.
pub fn thermal_velocities<const D: usize>(
    rng: &mut Stream,
    n: usize,
    temperature: f64,
) -> Vec<Vector<D>> {
    let mut v: Vec<Vector<D>> = (0..n)
        .map(|_| {
            let mut x = [0.0; D];
            for c in x.iter_mut() {
                *c = rng.gaussian();
            }
            x
        })
        .collect();
    let mut mean = [0.0; D];
    for x in &v {
        for k in 0..D {
            mean[k] += x[k] / n as f64;
        }
    }
    for x in v.iter_mut() {
        for k in 0..D {
            x[k] -= mean[k];
        }
    }
    let t: f64 = v.iter().map(norm2).sum::<f64>() / (D * n) as f64;
    if t > 0.0 {
        let s = (temperature / t).sqrt();
        for x in v.iter_mut() {
            for c in x.iter_mut() {
                *c *= s;
            }
        }
    }
    v
}

/// Gaussian angular velocities with rotational temperature K = `k0` exactly
/// (K = (2/(2D-3)) (1/N) sum I w^2 / 2 with I = q/4 for unit mass and diameter).
pub fn thermal_spins(rng: &mut Stream, n: usize, comps: usize, q: f64, k0: f64) -> Vec<f64> {
    let mut w: Vec<f64> = (0..n * comps).map(|_| rng.gaussian()).collect();
    let inertia = q / 4.0;
    let k: f64 = w.iter().map(|x| inertia * x * x).sum::<f64>() / (n * comps) as f64;
    let s = if k > 0.0 { (k0 / k).sqrt() } else { 0.0 };
    for x in w.iter_mut() {
        *x *= s;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_dist<const D: usize>(bx: &PeriodicBox<D>, p: &[Vector<D>]) -> f64 {
        let mut m = f64::INFINITY;
        for i in 0..p.len() {
            for j in 0..i {
                m = m.min(norm2(&bx.min_image(&p[i], &p[j])).sqrt());
            }
        }
        m
    }

    #[test]
    fn insertion_has_no_overlap() {
        let bx = PeriodicBox::<3>::new(8.0);
        let p = random_positions(&mut Stream::new(3), &bx, 150).unwrap();
        assert_eq!(p.len(), 150);
        assert!(min_dist(&bx, &p) >= 1.0);
    }

    #[test]
    fn lattices_fit_dense_packings() {
        let bx = PeriodicBox::<3>::new(8.0);
        let n = (0.55 * 512.0 / (std::f64::consts::PI / 6.0)) as usize;
        let p = lattice_positions(&mut Stream::new(3), &bx, n).unwrap();
        assert!(min_dist(&bx, &p) >= 1.0 - 1e-12);
        let bx2 = PeriodicBox::<2>::new(12.0);
        let n2 = (0.8 * 144.0 / (std::f64::consts::PI / 4.0)) as usize;
        let p2 = lattice_positions(&mut Stream::new(3), &bx2, n2).unwrap();
        assert_eq!(p2.len(), n2);
        assert!(min_dist(&bx2, &p2) >= 1.0 - 1e-12);
    }

    #[test]
    fn velocities_have_zero_momentum_and_unit_temperature() {
        let v = thermal_velocities::<3>(&mut Stream::new(5), 1000, 1.0);
        let t: f64 = v.iter().map(norm2).sum::<f64>() / 3000.0;
        assert!((t - 1.0).abs() < 1e-14);
        for k in 0..3 {
            assert!(v.iter().map(|x| x[k]).sum::<f64>().abs() < 1e-12);
        }
    }
}
