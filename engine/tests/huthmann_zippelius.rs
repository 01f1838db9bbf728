//! Homogeneous cooling of dilute rough disks follows the Huthmann-Zippelius
//! equations (Huthmann & Zippelius, Phys. Rev. E 56, R6275 (1997);
//! physics.md section 8), integrated here with RK4:
//!   dT'/dtau = -A T'^{3/2} + B T'^{1/2} K',  dK'/dtau = 2B T'^{3/2} - 2C T'^{1/2} K',
//! tau = G sqrt(T0) t, G = 4 n sqrt(pi) g2. Checked for beta > 0 and < 0,
//! from equipartition and from K(0) = 0. A sign error in the torque or a
//! wrong eta changes K by tens of percent.

mod common;
use common::*;

fn hz(r: f64, beta: f64, q: f64, k0: f64, taus: &[f64]) -> Vec<(f64, f64)> {
    let eta = q * (1.0 + beta) / (2.0 * q + 2.0);
    let a = (1.0 - r * r) / 4.0 + eta * (1.0 - eta) / 2.0;
    let b = eta * eta / (2.0 * q);
    let c = eta / (2.0 * q) * (1.0 - eta / q);
    let f = |t: f64, k: f64| {
        let s = t.max(0.0).sqrt();
        (-a * t * s + b * s * k, 2.0 * b * t * s - 2.0 * c * s * k)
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

fn check(beta: f64, k0: f64) {
    let (phi, r, q, n) = (0.02, 0.9, 0.5, 2000);
    let side = side_for(2, n, phi);
    let probe = rough(2, side, phi, r, beta, k0, 1.0, 2);
    let engine::SceneSpec::FreeCooling(fc) = probe else {
        unreachable!()
    };
    let g = 4.0
        * fc.gas.number_density()
        * std::f64::consts::PI.sqrt()
        * engine::theory::g2(2, fc.gas.realised_phi());
    let tau_end = 15.0;
    let spec = rough(2, side, phi, r, beta, k0, tau_end / g, 10);
    let (t, temp) = ensemble(&spec, 0..8, "T");
    let (_, rot) = ensemble(&spec, 0..8, "K");
    let taus: Vec<f64> = t.iter().map(|x| x * g).collect();
    let theory = hz(r, beta, q, k0, &taus);
    let mut worst: f64 = 0.0;
    for (k, &(th_t, th_k)) in theory.iter().enumerate() {
        let dt = (temp[k] - th_t) / th_t;
        // K is compared relative to the total energy scale where K itself is small (K(0) = 0).
        let dk = (rot[k] - th_k) / th_k.max(0.2 * th_t);
        worst = worst.max(dt.abs()).max(dk.abs());
        assert!(
            dt.abs() < 0.03 && dk.abs() < 0.04,
            "beta={beta} K0={k0} tau={:.2}: T {:.4} vs HZ {:.4}, K {:.4} vs HZ {:.4}",
            taus[k],
            temp[k],
            th_t,
            rot[k],
            th_k
        );
    }
    eprintln!("beta={beta} K0={k0}: worst deviation {:.2}%", 100.0 * worst);
}

#[test]
fn rough_disks_beta_positive_from_equipartition() {
    check(0.5, 1.0);
}

#[test]
fn rough_disks_beta_negative_from_equipartition() {
    check(-0.5, 1.0);
}

#[test]
fn rough_disks_beta_positive_from_no_rotation() {
    check(0.5, 0.0);
}

#[test]
fn rough_disks_beta_negative_from_no_rotation() {
    check(-0.5, 0.0);
}
