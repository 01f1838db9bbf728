//! Stiffness: refusing steps that cannot resolve a contact, and stability
//! at a safe step (issue 7, and the viscoelastic cases of issue 10).
//!
//! Reference for the contact time: the elastic Hertz impact,
//! t_c = 3.21807 (m_eff^2 / (rho^2 u))^{1/5} (Landau & Lifshitz, Theory of
//! Elasticity, section 9, for the force F = rho xi^{3/2}; derivation in
//! `engine::soft::headon::CONTACT_TIME_CONSTANT`): 1.5388e-3 at rho = 1e8, u = 1.

use engine::error::EngineError;
use engine::output::Silent;
use engine::soft::{head_on, run, Integrator, ViscoelasticSpec};
use engine::spec::SampleGrid;

fn spec(rho: f64, h: f64) -> ViscoelasticSpec {
    ViscoelasticSpec {
        rho,
        h,
        ..ViscoelasticSpec::new(
            2,
            24.0,
            SampleGrid {
                t_max: 4.0,
                t_first: 0.01,
                samples: 8,
            },
        )
    }
}

fn refusal(s: &ViscoelasticSpec) -> String {
    match run(s, 1, &Silent) {
        Err(e @ EngineError::InvalidParameters(_)) => e.to_string(),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn stiff_step_is_refused_naming_h_contact_time_and_a_safe_step() {
    // Literature A = 0.028: the contact is overdamped and the damping rate binds.
    let msg = refusal(&spec(1e8, 0.05));
    assert!(msg.contains("h = 0.05 is out of range"), "{msg}");
    assert!(msg.contains("contact time t_c = 1.5388e-3"), "{msg}");
    assert!(msg.contains("use h = 1.0e-5 or smaller"), "{msg}");
    // Elastic: the contact time binds, safe h = t_c / 10.
    let msg = refusal(&ViscoelasticSpec {
        a_visc: 0.0,
        ..spec(1e8, 0.05)
    });
    assert!(
        msg.contains("with 0.031 steps (at least 10 needed)"),
        "{msg}"
    );
    assert!(msg.contains("use h = 1.5e-4 or smaller"), "{msg}");
}

#[test]
fn stiff_particles_at_a_safe_step_are_stable() {
    for (a_visc, integrator) in [
        (0.028, Integrator::Rk4),
        (0.028, Integrator::VelocityVerlet),
        (0.0, Integrator::VelocityVerlet),
    ] {
        let probe = ViscoelasticSpec {
            a_visc,
            integrator,
            ..spec(1e8, 1.0)
        };
        let safe: f64 = format!("{:.1e}", probe.max_step()).parse().unwrap();
        let s = ViscoelasticSpec { h: safe, ..probe };
        assert!(s.validate().is_empty(), "{:?}", s.validate());
        let r = run(&s, 7, &Silent)
            .unwrap_or_else(|e| panic!("A = {a_visc}, {integrator}, h = {safe}: {e}"));
        let e = r.series("E").unwrap();
        assert!(e.iter().all(|v| v.is_finite()));
        assert!(r.collisions > 0, "the impulse must hit something");
        if a_visc > 0.0 {
            assert!(e.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9)), "{e:?}");
        } else {
            // Verlet at exactly 10 steps per contact: ~2e-3 energy error per
            // collision (head-on measurement), a few collisions here.
            assert!((e.last().unwrap() / 2.0 - 1.0).abs() < 1e-2, "{e:?}");
        }
    }
}

#[test]
fn a_head_on_collision_at_an_unresolvable_step_is_reported_unstable() {
    // rho = 1e8: t_c = 1.5e-3; h = 0.05 jumps through the contact.
    for integrator in [Integrator::Rk4, Integrator::VelocityVerlet] {
        match head_on(1e8, 0.0, 1.0, 0.05, integrator) {
            Err(EngineError::Unstable { what, remedy, .. }) => {
                assert!(
                    what.contains("h = 5e-2") && what.contains("(duration 1.539e-3)"),
                    "{what}"
                );
                assert!(remedy.contains("reduce h below 7.694e-5"), "{remedy}");
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn bad_parameters_name_their_fields() {
    let mut s = spec(1e4, 0.005);
    s.phi = 0.7;
    s.v0 = f64::NAN;
    s.a_visc = -1.0;
    let msg = refusal(&s);
    for field in ["phi = 0.7", "v0 = NaN", "A = -1"] {
        assert!(msg.contains(field), "{field} in {msg}");
    }
    let msg = refusal(&ViscoelasticSpec {
        rho: 10.0,
        h: 1e-3,
        ..spec(1e4, 0.005)
    });
    assert!(
        msg.contains("rho = 10 is out of range: rho >= 1.9764e2"),
        "{msg}"
    );
    let msg = refusal(&ViscoelasticSpec {
        dim: 4,
        ..spec(1e4, 0.005)
    });
    assert!(msg.contains("dim = 4"), "{msg}");
}
