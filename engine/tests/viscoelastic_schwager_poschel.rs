//! Restitution of a head-on viscoelastic collision against the
//! Schwager-Poeschel series (T. Schwager, T. Poeschel, PRE 57, 650 (1998);
//! physics.md section 6): r = 1 - C1 x + C2 x^2 - ..., x = a u^{1/5},
//! a = (3/2) A (rho / m_eff)^{2/5}, C1 = 1.15344, C2 = 0.79826.
//!
//! Accuracy the series allows: it is truncated after x^2, and the measured
//! remainder is r - r_SP ~ 0.2 x^{5/2} (next-order term; Ramirez, Poeschel,
//! Brilliantov, Schwager, PRE 60, 4465 (1999) extend the expansion in half
//! powers), plus the rounding of C1 to six digits (5e-6 x). We assert
//! |r - r_SP| <= 0.3 x^{5/2} + 1e-5 x for weak dissipation.

use engine::soft::headon::{converged_restitution, dissipation_parameter, head_on, SP_C1};
use engine::soft::{schwager_poschel_restitution, Integrator};

#[test]
fn weak_dissipation_matches_the_series_to_its_next_order() {
    let rho = 1e4;
    let mut worst: f64 = 0.0;
    for &a in &[1e-5, 1e-4, 3e-4, 1e-3] {
        for &u in &[0.01, 0.1, 1.0, 3.0] {
            let x = dissipation_parameter(rho, a, u);
            let reference = converged_restitution(rho, a, u).unwrap();
            assert!(reference.error_estimate < 1e-8, "{reference:?}");
            let r = reference.restitution;
            let sp = schwager_poschel_restitution(rho, a, u);
            let bound = 0.3 * x.powf(2.5) + 1e-5 * x;
            assert!(
                (r - sp).abs() <= bound,
                "A = {a}, u = {u}, x = {x}: r = {r}, series {sp}, bound {bound}"
            );
            // And the first-order coefficient itself: (1 - r) / x -> C1.
            if x < 1e-3 {
                assert!(((1.0 - r) / x - SP_C1).abs() < 2e-3, "{}", (1.0 - r) / x);
            }
            worst = worst.max((r - sp).abs() / x.powf(2.5));
        }
    }
    eprintln!("max |r - r_SP| / x^2.5 = {worst:.3}");
}

#[test]
fn the_production_step_is_close_to_the_series_for_weak_dissipation() {
    // What a user gets at the literature step h = 0.005 (12 steps per
    // contact at u = 1) with weak damping, A = 1e-4 (x = 0.0079).
    let (rho, a, u) = (1e4, 1e-4, 1.0);
    let sp = schwager_poschel_restitution(rho, a, u);
    for integrator in [Integrator::Rk4, Integrator::VelocityVerlet] {
        let r = head_on(rho, a, u, 0.005, integrator).unwrap().restitution;
        assert!((r - sp).abs() < 2e-3, "{integrator}: r = {r}, series {sp}");
    }
}
