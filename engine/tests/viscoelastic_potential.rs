//! The elastic energy of a viscoelastic contact is the work of the Hertz
//! force: V(xi) = int_0^xi rho s^{3/2} ds = (2/5) rho xi^{5/2} (Brilliantov,
//! Spahn, Hertzsch & Poeschel, PRE 53, 5382 (1996); physics.md section 6).
//! The viscoelastic scene adds V to the kinetic energy in its blow-up check,
//! and an elastic (A = 0) pair must conserve the sum through a contact.

mod common;

use common::Pair;
use engine::soft::force::Viscoelastic;
use engine::soft::integrate::{Integrator, Stepper};

#[test]
fn potential_is_the_work_of_the_elastic_force() {
    let law = Viscoelastic {
        rho: 1e4,
        a_visc: 0.0,
    };
    for xi in [1e-3, 0.02, 0.1] {
        // Simpson's rule on the force at zero overlap rate.
        let n = 2000;
        let h = xi / n as f64;
        let f = |s: f64| law.magnitude(s, 0.0);
        let mut work = f(0.0) + f(xi);
        for k in 1..n {
            work += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h);
        }
        work *= h / 3.0;
        let v = law.potential(xi);
        assert!(
            (v / work - 1.0).abs() < 1e-6,
            "xi {xi}: V {v} vs work {work}"
        );
    }
}

#[test]
fn elastic_pair_conserves_kinetic_plus_contact_energy() {
    // Unit masses approaching at relative speed 1 from 2.05 apart (contact
    // at 2); E = v0^2/2 + v1^2/2 + V(xi) stays 1/4 through the contact.
    let law = Viscoelastic {
        rho: 1e4,
        a_visc: 0.0,
    };
    let mut s = Stepper::new(
        Integrator::Rk4,
        vec![[-1.025], [1.025]],
        vec![[0.5], [-0.5]],
    );
    let mut pair = Pair(law, [0, 1]);
    let mut max_xi: f64 = 0.0;
    for _ in 0..6000 {
        s.step(&mut pair, 2.5e-5);
        let xi = (2.0 - (s.x[1][0] - s.x[0][0])).max(0.0);
        max_xi = max_xi.max(xi);
        let e = 0.5 * (s.v[0][0].powi(2) + s.v[1][0].powi(2)) + law.potential(xi);
        assert!((e - 0.25).abs() < 1e-6, "E = {e} at overlap {xi}");
    }
    // The run went through the contact: xi_max = (5 m_eff u^2 / (4 rho))^{2/5}.
    let want = (5.0 * 0.5 / (4.0 * 1e4f64)).powf(0.4);
    assert!((max_xi / want - 1.0).abs() < 1e-3, "{max_xi} vs {want}");
    assert!(s.v[1][0] > 0.0, "did not separate");
}
