//! Homogeneous cooling of dilute rough disks and spheres follows the
//! Huthmann-Zippelius equations (Huthmann & Zippelius, Phys. Rev. E 56,
//! R6275 (1997); Luding, Huthmann, McNamara & Zippelius, Phys. Rev. E 58,
//! 3416 (1998); physics.md section 8), integrated here with RK4:
//!   dT'/dtau = -A T'^{3/2} + B T'^{1/2} K',  dK'/dtau = k (B T'^{3/2} - C T'^{1/2} K'),
//! with eta = q(1+beta)/(2q+2), T' = T/T(0), K' = K/T(0), tau = G sqrt(T0) t.
//! 2D: A = (1-r^2)/4 + eta(1-eta)/2, B = eta^2/(2q), C = eta/(2q) (1-eta/q),
//!     k = 2, G = 4 sqrt(pi) n g2.
//! 3D: A = (1-r^2)/4 + eta(1-eta),   B = eta^2/q,     C = eta/q (1-eta/q),
//!     k = 1, G = (16/3) sqrt(pi) n g2.
//! (The 3D form follows from the same Maxwellian average as the 2D one: a
//! collision changes the energies by 4[B K - A T] and 4[B T - C K] with
//! two tangential directions instead of one, against 3/2 T and 3/2 K per
//! particle; at r = beta = 1 it conserves T + K, as it must.)
//!
//! Checked for beta > 0 and < 0, from equipartition and from K(0) = 0, at
//! every sample up to tau = 15, each against the ensemble's standard error.
//! The theory assumes Maxwellian, uncorrelated velocities and spins; the
//! simulations leave it steadily by up to 1.1% in T and 2.5% in K by tau =
//! 15 (64 seeds, 2026-12-13: T runs high, as the smooth gas's negative
//! Sonine coefficient at r = 0.9 would make it). Hence the systematic
//! allowance: 1.5% in T, 3% in K. Bugs it catches, from the same equations:
//! the moment of inertia of a disk used for a sphere (or back) moves T by
//! 2.5-7.5% or K by 4-12%; beta 10% off moves K by 6-7%; a sign error in
//! the torque or a factor 2 in the collision rate by tens of percent.

mod common;
use common::*;

/// RK4 solution of the Huthmann-Zippelius equations at the given `taus`,
/// with the coefficients the cost estimate uses too
/// (`engine::theory::hz_coefficients`, checked here against the simulations).
fn hz(dim: usize, r: f64, beta: f64, q: f64, k0: f64, taus: &[f64]) -> Vec<(f64, f64)> {
    let (a, b, c, kf, _) = engine::theory::hz_coefficients(dim, r, beta, q);
    let f = |t: f64, k: f64| {
        let s = t.max(0.0).sqrt();
        (-a * t * s + b * s * k, kf * (b * t * s - c * s * k))
    };
    let (mut t, mut k, mut tau) = (1.0, k0, 0.0);
    let mut out = vec![];
    for &target in taus {
        while tau < target {
            let h = (target - tau).min(1e-3);
            let (a1, b1) = f(t, k);
            let (a2, b2) = f(t + 0.5 * h * a1, k + 0.5 * h * b1);
            let (a3, b3) = f(t + 0.5 * h * a2, k + 0.5 * h * b2);
            let (a4, b4) = f(t + h * a3, k + h * b3);
            t += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
            k += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
            tau += h;
        }
        out.push((t, k));
    }
    out
}

/// Mean and standard error over the realizations of one series, per sample.
fn mean_and_stderr(runs: &[engine::Realization], name: &str) -> Vec<(f64, f64)> {
    let n = runs.len() as f64;
    (0..runs[0].time.len())
        .map(|k| {
            let v: Vec<f64> = runs.iter().map(|r| r.series(name).unwrap()[k]).collect();
            let m = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
            (m, (var / n).sqrt())
        })
        .collect()
}

fn check(dim: usize, beta: f64, k0: f64) {
    // Dilute enough to stay homogeneous to tau = 15 at r = 0.9 (2000
    // particles; the box is 21 Enskog free paths wide in 2D, 13 in 3D).
    let (phi, r, n) = (if dim == 2 { 0.02 } else { 0.05 }, 0.9, 2000);
    let side = side_for(dim, n, phi);
    let probe = rough(dim, side, phi, r, beta, k0, 1.0, 2);
    let engine::SceneSpec::FreeCooling(fc) = probe else {
        unreachable!()
    };
    let engine::spec::LawSpec::Rough { q, .. } = fc.law else {
        unreachable!()
    };
    // G = 4 sqrt(pi) n g2 (2D), (16/3) sqrt(pi) n g2 (3D).
    let prefactor = engine::theory::hz_coefficients(dim, r, beta, q).4;
    let g = prefactor * fc.gas.number_density() * engine::theory::g2(dim, fc.gas.realised_phi());
    let tau_end = 15.0;
    let spec = rough(dim, side, phi, r, beta, k0, tau_end / g, 10);
    let runs: Vec<_> = (0..64)
        .map(|s| engine::run(&spec, s, &engine::output::Silent).expect("run"))
        .collect();
    let (temp, rot) = (mean_and_stderr(&runs, "T"), mean_and_stderr(&runs, "K"));
    let taus: Vec<f64> = runs[0].time.iter().map(|x| x * g).collect();
    let theory = hz(dim, r, beta, q, k0, &taus);
    let mut worst: f64 = 0.0;
    for (k, &(th_t, th_k)) in theory.iter().enumerate() {
        let ((t, t_err), (rk, k_err)) = (temp[k], rot[k]);
        // K is compared relative to the total energy scale where K itself
        // is small (K(0) = 0).
        let k_scale = th_k.max(0.2 * th_t);
        let (dt, dk) = ((t - th_t) / th_t, (rk - th_k) / k_scale);
        worst = worst.max(dt.abs()).max(dk.abs());
        assert!(
            (t - th_t).abs() < 0.015 * th_t + 4.0 * t_err
                && (rk - th_k).abs() < 0.03 * k_scale + 4.0 * k_err,
            "{dim}D beta={beta} K0={k0} tau={:.2}: T {t:.4} ± {t_err:.4} vs HZ {th_t:.4}, \
             K {rk:.4} ± {k_err:.4} vs HZ {th_k:.4}",
            taus[k],
        );
    }
    eprintln!(
        "{dim}D beta={beta} K0={k0}: worst deviation {:.2}%",
        100.0 * worst
    );
}

#[test]
fn rough_disks_beta_positive_from_equipartition() {
    check(2, 0.5, 1.0);
}

#[test]
fn rough_disks_beta_negative_from_equipartition() {
    check(2, -0.5, 1.0);
}

#[test]
fn rough_disks_beta_positive_from_no_rotation() {
    check(2, 0.5, 0.0);
}

#[test]
fn rough_disks_beta_negative_from_no_rotation() {
    check(2, -0.5, 0.0);
}

#[test]
fn rough_spheres_beta_positive_from_equipartition() {
    check(3, 0.5, 1.0);
}

#[test]
fn rough_spheres_beta_negative_from_equipartition() {
    check(3, -0.5, 1.0);
}

#[test]
fn rough_spheres_beta_positive_from_no_rotation() {
    check(3, 0.5, 0.0);
}

#[test]
fn rough_spheres_beta_negative_from_no_rotation() {
    check(3, -0.5, 0.0);
}
