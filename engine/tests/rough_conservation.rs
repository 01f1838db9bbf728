//! Rough spheres and disks in a full simulation: with r = 1 and beta = +1
//! or -1 the total (translational + rotational) energy is conserved to
//! round-off (physics.md section 3); energy per particle is
//! (D/2) T + ((2D-3)/2) K. With beta = -1 the spins never change. With
//! 0 < r < 1 energy decreases monotonically.

mod common;
use common::*;

fn energy(dim: usize, t: f64, k: f64) -> f64 {
    0.5 * dim as f64 * t + 0.5 * (2 * dim - 3) as f64 * k
}

fn run(dim: usize, r: f64, beta: f64) -> engine::Realization {
    let side = side_for(dim, 1500, 0.25);
    let spec = rough(dim, side, 0.25, r, beta, 1.0, 150.0, 12);
    engine::run(&spec, 3, &engine::output::Silent).unwrap()
}

#[test]
fn elastic_rough_and_smooth_limits_conserve_total_energy() {
    for dim in [2, 3] {
        for beta in [-1.0, 1.0] {
            let out = run(dim, 1.0, beta);
            assert!(
                out.collisions > 100_000,
                "only {} collisions",
                out.collisions
            );
            let (t, k) = (out.series("T").unwrap(), out.series("K").unwrap());
            let e0 = energy(dim, t[0], k[0]);
            for (ti, ki) in t.iter().zip(k) {
                let e = energy(dim, *ti, *ki);
                assert!(
                    ((e - e0) / e0).abs() < 1e-10,
                    "D={dim} beta={beta}: energy {e} vs {e0}"
                );
            }
            if beta == -1.0 {
                assert!(
                    k.iter().all(|x| (x - k[0]).abs() < 1e-12 * k[0]),
                    "spins changed for beta = -1"
                );
            } else {
                // Perfectly rough: energy flows between T and K but the total holds.
                assert!(t.iter().any(|x| (x - t[0]).abs() > 1e-3));
            }
        }
    }
}

#[test]
fn inelastic_rough_gas_loses_energy_monotonically() {
    for dim in [2, 3] {
        let out = run(dim, 0.8, 0.4);
        let (t, k) = (out.series("T").unwrap(), out.series("K").unwrap());
        let e: Vec<f64> = t.iter().zip(k).map(|(a, b)| energy(dim, *a, *b)).collect();
        assert!(e.windows(2).all(|w| w[1] <= w[0]), "D={dim}: {e:?}");
        assert!(e.last().unwrap() < &(0.5 * e[0]));
    }
}
