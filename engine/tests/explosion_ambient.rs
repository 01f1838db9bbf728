//! The ambient-temperature explosion (physics.md section 5): type E
//! background particles with <|v|^2> = (lambda v0)^2 collide elastically with
//! each other; collisions involving a type I particle are inelastic and turn
//! E into I. Checks: the background's energy is exactly that; with r = 1 all
//! energy is conserved; I particles only grow in number; and only
//! collisions involving I particles dissipate (an E-only gas with r = 0.1
//! would lose energy at once).

mod common;

use engine::spec::*;

fn spec(r: f64, lambda: f64, t_max: f64, snapshots: usize) -> SceneSpec {
    SceneSpec::Explosion(ExplosionSpec {
        lambda,
        snapshots,
        ..common::explosion_2d(80.0, 0.2, r, common::grid(0.5, t_max, 20))
    })
}

#[test]
fn ambient_gas_has_its_temperature_and_elastic_runs_conserve_energy() {
    let lambda = 0.3;
    // E(0), before any collision, is the same start whatever r.
    let inelastic = engine::run(&spec(0.5, lambda, 1.0, 0), 5, &engine::output::Silent).unwrap();
    let e = inelastic.series("E").unwrap();
    let n_ambient = (inelastic.n_particles - 4) as f64;
    let expected = 2.0 + 0.5 * n_ambient * lambda * lambda;
    assert!(
        (e[0] - expected).abs() < 1e-9 * expected,
        "E(0) = {} vs {expected}",
        e[0]
    );
    // r = 1: E is constant, not stored, and watched.
    let out = engine::run(&spec(1.0, lambda, 50.0, 0), 5, &engine::output::Silent).unwrap();
    common::assert_energy_watched(&out);
    let na = out.series("Na").unwrap();
    assert!(na.windows(2).all(|w| w[1] >= w[0]));
    assert!(
        *na.last().unwrap() > 20.0,
        "activity did not spread: {na:?}"
    );
}

#[test]
fn only_collisions_with_impulse_born_particles_dissipate() {
    let lambda = 0.3;
    let out = engine::run(&spec(0.1, lambda, 50.0, 3), 5, &engine::output::Silent).unwrap();
    let e = out.series("E").unwrap();
    let na = out.series("Na").unwrap();
    // The loss is bounded by the energy ever carried by I particles: the E
    // gas alone keeps (lambda v0)^2 / 2 per particle.
    let n_ambient = (out.n_particles - 4) as f64;
    let floor = 0.5 * (n_ambient - na.last().unwrap()) * lambda * lambda;
    assert!(e.windows(2).all(|w| w[1] <= w[0] + 1e-12));
    assert!(
        *e.last().unwrap() > 0.5 * floor,
        "the ambient gas lost energy: {e:?}"
    );
    // Snapshots carry positions and the I flags.
    assert_eq!(out.snapshots.len(), 3);
    let s = out.snapshots.last().unwrap();
    assert_eq!(s.positions.len(), 2 * out.n_particles);
    assert_eq!(
        s.active.iter().filter(|a| **a).count() as f64,
        *na.last().unwrap()
    );
}

/// `collisions_per_active` counts the collisions of active (type I)
/// particles, not the ambient gas's own (physics.md section 5: per active
/// particle). Until session 13 the E-E collisions were counted too: 47.6
/// "collisions per active particle" at t = 0.5 here (an audit's finding),
/// where a particle at v0 has a mean free time of about 2.
#[test]
fn collisions_per_active_leave_out_the_ambient_gas() {
    let lambda = 0.3;
    let out = engine::run(&spec(0.5, lambda, 4.0, 0), 5, &engine::output::Silent).unwrap();
    let (na, cpa) = (
        out.series("Na").unwrap(),
        out.series("collisions_per_active").unwrap(),
    );
    let n = out.n_particles as f64 / (80.0 * 80.0);
    let g2 = engine::theory::g2(2, 0.2);
    // An active particle moves at about v0 or less, among ambient particles
    // of rms speed lambda v0: it collides at most at 2 n g2 (v0 + 3 lambda v0)
    // (Enskog, 2D: collision cross-section 2d), so the collisions with an
    // active particle up to t_k are at most the sum of Na(t_k) dt times that
    // (Na never decreases), and at least the activations, Na - 4.
    let rate = 2.0 * n * g2 * (1.0 + 3.0 * lambda);
    let mut bound = 0.0;
    for k in 1..out.time.len() {
        bound += na[k] * (out.time[k] - out.time[k - 1]) * rate;
        let active_collisions = 0.5 * cpa[k] * na[k];
        assert!(
            active_collisions >= na[k] - 4.0 - 1e-9 && active_collisions <= bound,
            "t = {}: {active_collisions} collisions with an active particle, Na = {}, at most {bound}",
            out.time[k],
            na[k]
        );
    }
    // The ambient gas itself collided far more often.
    assert!(out.collisions as f64 > 10.0 * 0.5 * cpa.last().unwrap() * na.last().unwrap());
}
