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
