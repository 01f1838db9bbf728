//! Convergence orders of the integrators, measured and asserted.
//!
//! References: classical RK4 is fourth order and velocity Verlet second order
//! for smooth forces (Hairer, Lubich, Wanner, *Geometric Numerical
//! Integration*, 2006). The viscoelastic force is not smooth at the onset of
//! a contact: the damping term (3/2) A rho sqrt(xi) dxi/dt grows like
//! sqrt(t), so the velocity increment of the first step in contact,
//! proportional to h^{3/2}, is integrated by any polynomial quadrature with an
//! O(1) relative error. Both schemes are therefore of order 3/2 in the
//! restitution coefficient when A > 0. For A = 0 (Hertz, F ~ xi^{3/2}) the
//! measured orders of r are 4.9 (RK4) and 3.5 (Verlet). We assert:
//! * smooth damped anharmonic oscillator: RK4 4 +- 0.3, Verlet 2 +- 0.3
//!   (this also checks that Verlet's velocity predictor keeps order 2 with a
//!   velocity-dependent force);
//! * head-on collision, A = 0: Verlet trajectory order 2 +- 0.3, energy error
//!   orders RK4 >= 4 - 0.3 and Verlet 3.5 +- 0.3;
//! * head-on collision, A = 0.028: both orders 1.5 +- 0.3.

mod common;

use common::Pair;
use engine::soft::force::Viscoelastic;
use engine::soft::headon::{contact_time, converged_restitution, head_on};
use engine::soft::integrate::{Dynamics, Integrator, Stepper};

fn slope(h: &[f64], e: &[f64]) -> f64 {
    let n = h.len() as f64;
    let lx: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = e.iter().map(|v| v.ln()).collect();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// x'' = -x - x^3 - 0.3 x' for one particle.
struct Oscillator([u32; 1]);
impl Dynamics<1> for Oscillator {
    fn active(&self) -> &[u32] {
        &self.0
    }
    fn accelerations(&mut self, x: &[[f64; 1]], v: &[[f64; 1]], acc: &mut [[f64; 1]]) {
        let (q, p) = (x[0][0], v[0][0]);
        acc[0] = [-q - q * q * q - 0.3 * p];
    }
}

fn oscillate(scheme: Integrator, n: usize) -> (f64, f64) {
    let mut s = Stepper::new(scheme, vec![[1.0]], vec![[0.0]]);
    let h = 5.0 / n as f64;
    for _ in 0..n {
        s.step(&mut Oscillator([0]), h);
    }
    (s.x[0][0], s.v[0][0])
}

#[test]
fn nominal_orders_on_a_smooth_damped_oscillator() {
    let reference = oscillate(Integrator::Rk4, 1 << 16);
    for (scheme, order) in [(Integrator::Rk4, 4.0), (Integrator::VelocityVerlet, 2.0)] {
        let ns = [20usize, 40, 80, 160, 320];
        let h: Vec<f64> = ns.iter().map(|&n| 5.0 / n as f64).collect();
        let e: Vec<f64> = ns
            .iter()
            .map(|&n| {
                let (x, v) = oscillate(scheme, n);
                (x - reference.0).abs() + (v - reference.1).abs()
            })
            .collect();
        let p = slope(&h, &e);
        eprintln!("{scheme}: smooth order {p:.3}");
        assert!((p - order).abs() < 0.3, "{scheme}: order {p}");
    }
}

/// Separation of a head-on pair at a fixed time 2 t_c (after the contact).
fn separation_at(law: Viscoelastic, scheme: Integrator, t: f64, n: usize) -> f64 {
    let mut s = Stepper::new(scheme, vec![[-1.0], [1.0]], vec![[0.5], [-0.5]]);
    let mut pair = Pair(law, [0, 1]);
    for _ in 0..n {
        s.step(&mut pair, t / n as f64);
    }
    s.x[1][0] - s.x[0][0]
}

#[test]
fn elastic_contact_orders() {
    let (rho, u) = (1e4, 1.0);
    let tc = contact_time(rho, u);
    let law = Viscoelastic { rho, a_visc: 0.0 };
    // Verlet trajectory: second order.
    let t = 2.0 * tc;
    let reference = separation_at(law, Integrator::Rk4, t, 1 << 18);
    let ns = [64usize, 128, 256, 512, 1024];
    let h: Vec<f64> = ns.iter().map(|&n| t / n as f64).collect();
    let e: Vec<f64> = ns
        .iter()
        .map(|&n| (separation_at(law, Integrator::VelocityVerlet, t, n) - reference).abs())
        .collect();
    let p = slope(&h, &e);
    eprintln!("verlet: trajectory order through an elastic contact {p:.3}");
    assert!((p - 2.0).abs() < 0.3, "{p}");
    // Energy after separation (A = 0 conserves it; error = integrator's).
    let steps = [16.0, 32.0, 64.0, 128.0, 256.0];
    for (scheme, lo, hi) in [
        (Integrator::Rk4, 3.7, 5.3),
        (Integrator::VelocityVerlet, 3.2, 3.8),
    ] {
        let h: Vec<f64> = steps.iter().map(|s| tc / s).collect();
        let e: Vec<f64> = h
            .iter()
            .map(|&h| {
                head_on(rho, 0.0, u, h, scheme)
                    .unwrap()
                    .energy_error
                    .unwrap()
            })
            .collect();
        let p = slope(&h, &e);
        eprintln!("{scheme}: energy-error order, A = 0: {p:.3}");
        assert!(p > lo && p < hi, "{scheme}: {p}");
    }
}

#[test]
fn dissipative_contact_order_is_three_halves() {
    let (rho, a, u) = (1e4, 0.028, 1.0);
    let tc = contact_time(rho, u);
    let reference = converged_restitution(rho, a, u).unwrap();
    assert!(reference.error_estimate < 1e-7, "{reference:?}");
    let steps = [64.0, 128.0, 256.0, 512.0, 1024.0];
    for scheme in [Integrator::Rk4, Integrator::VelocityVerlet] {
        let h: Vec<f64> = steps.iter().map(|s| tc / s).collect();
        let e: Vec<f64> = h
            .iter()
            .map(|&h| {
                (head_on(rho, a, u, h, scheme).unwrap().restitution - reference.restitution).abs()
            })
            .collect();
        let p = slope(&h, &e);
        eprintln!("{scheme}: restitution order, A = 0.028: {p:.3}");
        assert!((p - 1.5).abs() < 0.3, "{scheme}: {p}");
    }
}
