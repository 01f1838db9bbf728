//! Homogeneous cooling of a dilute smooth inelastic gas follows Haff's law
//! T(t) = T0 / (1 + c sqrt(T0) t / 2)^2 with the Enskog collision rate and
//! the Sonine correction (1 + 3 a2 / 16) of van Noije & Ernst, Granular
//! Matter 1, 57 (1998); see physics.md section 8. A factor 2 in the collision
//! rate or a wrong (1 + r) factor in the collision rule moves T by far more
//! than the 2.5% tolerance.

mod common;
use common::*;
use engine::theory;

fn check(dim: usize, phi: f64, r: f64, n: usize, seeds: u64) {
    let side = side_for(dim, n, phi);
    let spec = smooth(dim, side, phi, r, 0.0, 1.0, 2);
    let engine::SceneSpec::FreeCooling(fc) = spec else {
        unreachable!()
    };
    let (nd, ph) = (fc.gas.number_density(), fc.gas.realised_phi());
    let c = theory::haff_rate(dim, nd, ph, r);
    // Run until Haff predicts T = 0.25 (about 15 collisions per particle).
    let t_end = 2.0 / c;
    let spec = smooth(dim, side, phi, r, 0.0, t_end, 12);
    let (t, temp) = ensemble(&spec, 0..seeds, "T");
    let worst = t
        .iter()
        .zip(&temp)
        .map(|(ti, ts)| (ts / theory::haff_temperature(1.0, c, *ti) - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "D={dim} r={r}: worst deviation from Haff {:.2}%",
        100.0 * worst
    );
    for (ti, ts) in t.iter().zip(&temp) {
        let th = theory::haff_temperature(1.0, c, *ti);
        let rel = (ts - th) / th;
        assert!(
            rel.abs() < 0.025,
            "D={dim} t={ti:.2}: T_sim={ts:.5} T_haff={th:.5} ({:+.2}%)",
            100.0 * rel
        );
    }
    assert!(*temp.last().unwrap() < 0.3);
}

#[test]
fn disks_cool_by_haffs_law() {
    check(2, 0.05, 0.9, 4000, 8);
}

#[test]
fn spheres_cool_by_haffs_law() {
    check(3, 0.05, 0.9, 4000, 8);
}

#[test]
fn more_inelastic_small_system_of_disks_cools_by_haffs_law() {
    // r = 0.8 in a box small enough (L = 125) to stay homogeneous to T = 0.25.
    check(2, 0.05, 0.8, 1000, 24);
}
