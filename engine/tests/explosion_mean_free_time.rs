//! The initial mean collision time an explosion records, against the
//! activation rate it describes. An impulse particle moving at v0 through a
//! resting gas of number density n hits a particle whose centre comes
//! within one diameter of its path: its collision rate is n v0 s with s the
//! collision cross-section, 2d in 2D and pi d^2 in 3D (kinetic theory, e.g.
//! Chapman & Cowling ch. 5; unit diameter here). Each such collision wakes
//! one resting particle, so before the first secondary collisions the
//! number of active particles grows as N_a(t) = 2D (1 + t / tau), tau =
//! 1 / (n v0 s). A cross-section off by the factor 2 (2D) or 4 (3D) of a
//! particle's silhouette (d, pi d^2 / 4: the value stored until session 10)
//! fails by far.

mod common;

use engine::spec::{GasSpec, SceneSpec};

fn activation_against_tau(dim: usize, side: f64, phi: f64) {
    let grid = common::grid(0.1, 1.5, 6);
    let spec = SceneSpec::Explosion(engine::spec::ExplosionSpec {
        gas: GasSpec { dim, side, phi },
        ..common::explosion_2d(side, phi, 1.0, grid)
    });
    let seeds = 0..300;
    let tau = engine::run(&spec, 0, &engine::output::Silent)
        .unwrap()
        .initial_collision_time;
    let (time, na) = common::ensemble(&spec, seeds, "Na");
    let k = (2 * dim) as f64;
    // The last sample (t = 1.5, about tau / 5): few secondary collisions yet
    // (they add about (t / tau)^2 / 2 relative, under 3%), and the dilute
    // gas's Enskog factor is 1.03-1.08. A sampling error of about 4%.
    let (t, woken) = (*time.last().unwrap(), na.last().unwrap() - k);
    let predicted = k * t / tau;
    let ratio = woken / predicted;
    assert!(
        (0.9..1.2).contains(&ratio),
        "{dim}D: {woken:.3} particles woken by t = {t}, kinetic theory {predicted:.3} (tau = {tau:.3}); ratio {ratio:.3}"
    );
}

#[test]
fn explosion_tau_is_the_impulse_particles_mean_free_time_2d() {
    // n = 0.0637, tau = 1 / (2 n) = 7.85.
    activation_against_tau(2, 200.0, 0.05);
}

#[test]
fn explosion_tau_is_the_impulse_particles_mean_free_time_3d() {
    // n = 0.0382, tau = 1 / (pi n) = 8.33.
    activation_against_tau(3, 40.0, 0.02);
}
