//! The velocity-dependent restitution of Shinde, Das & Rajesh (used by
//! Pathak et al. 2014), physics.md section 2:
//! r(u) = (1 - r0) exp(-(u/delta)^sigma) + r0, checked away from u = delta
//! (where every power of u/delta is 1 and a wrong exponent goes unseen) and
//! against the limits that define the model.

use engine::spec::Restitution;

fn model(r0: f64, delta: f64, sigma: f64) -> Restitution {
    Restitution { r0, delta, sigma }
}

#[test]
fn soft_model_values_off_the_cross_over() {
    let close = |got: f64, want: f64| {
        assert!((got - want).abs() < 1e-15, "{got} vs {want}");
    };
    // r0 = 1/2, delta = 2, sigma = 3: at u = 1, (u/delta)^3 = 1/8; at u = 3, 27/8.
    let m = model(0.5, 2.0, 3.0);
    close(m.at(1.0), 0.5 * (-0.125f64).exp() + 0.5);
    close(m.at(3.0), 0.5 * (-3.375f64).exp() + 0.5);
    // sigma = 1/2, r0 = 0.3, delta = 2, u = 1: exp(-sqrt(1/2)).
    let m = model(0.3, 2.0, 0.5);
    close(m.at(1.0), 0.7 * (-(0.5f64.sqrt())).exp() + 0.3);
    // Slow collisions are nearly elastic, fast ones reach r0, and r falls
    // monotonically in between.
    let m = model(0.4, 1e-2, 2.0);
    assert!(m.at(1e-5) > 1.0 - 1e-5);
    assert!((m.at(1.0) - 0.4).abs() < 1e-15);
    let mut last = 1.0;
    for i in 0..60 {
        let r = m.at(1e-4 * 1.2f64.powi(i));
        assert!(r <= last && (0.4..=1.0).contains(&r), "u index {i}: {r}");
        last = r;
    }
}

#[test]
fn large_sigma_approaches_the_cut_off() {
    // sigma -> infinity: r = r0 above delta, 1 below.
    let m = model(0.6, 0.1, 200.0);
    assert!((m.at(0.09) - 1.0).abs() < 1e-8);
    assert!((m.at(0.11) - 0.6).abs() < 1e-8);
}
