//! The initial collision time a free-cooling run records is the unit users
//! rescale time by, so it must not depend on how inelastic the gas is: it
//! is the Enskog mean free time at T(0) = 1 and the realised density,
//! 1 / omega with omega = 2 n g2 sqrt(pi T) in 2D (physics.md section 8),
//! the same for every r and seed. An elastic gas started like these
//! collides at that rate: its measured time per collision per particle
//! agrees within 2 % (Chapman & Cowling; the Enskog-rate test checks the
//! rate itself). Builds before session 15 stored the time by which every
//! particle had collided once, 12 % longer at r = 0.3 than at r = 1 here
//! (4.622 against 4.120: the gas cools while it is measured).

mod common;
use common::*;
use engine::theory;

#[test]
fn initial_collision_time_is_enskog_s_at_any_restitution() {
    let (dim, phi, n) = (2, 0.05, 4000);
    let side = side_for(dim, n, phi);
    let engine::SceneSpec::FreeCooling(fc) = smooth(dim, side, phi, 1.0, 1e-4, 1.0, 4) else {
        unreachable!()
    };
    let enskog =
        1.0 / theory::collision_frequency(dim, fc.gas.number_density(), fc.gas.realised_phi(), 1.0);
    let t_max = 3.0 * enskog;
    let mut measured = 0.0;
    for seed in 0..4 {
        for r in [1.0, 0.3] {
            let out = engine::run(
                &smooth(dim, side, phi, r, 1e-4, t_max, 4),
                seed,
                &engine::output::Silent,
            )
            .expect("run");
            assert_eq!(out.initial_collision_time, enskog, "r = {r}, seed {seed}");
            if r == 1.0 {
                // Time over collisions per particle, from the start.
                let cpp = out.series("collisions_per_particle").unwrap();
                measured += out.time.last().unwrap() / cpp.last().unwrap() / 4.0;
            }
        }
    }
    let rel = measured / enskog - 1.0;
    assert!(
        rel.abs() < 0.02,
        "elastic: {measured:.4} per collision per particle, Enskog {enskog:.4} ({:+.1} %)",
        100.0 * rel
    );
}
