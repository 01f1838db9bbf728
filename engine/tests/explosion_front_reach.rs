//! `sweep check` warns that an explosion may stop at the periodic boundary
//! from `engine::spec::explosion_front_reach`, max(v0 t, 2 d + 7 sqrt(d v0
//! t)). The front outruns v0 early on (each contact passes the motion a
//! diameter ahead at once: about v0 (1 + d / free path) before the energy
//! spreads), so v0 t alone, the estimate used until session 12, let runs
//! stop without a warning. Here the farthest moving particle of the
//! fastest case measured (elastic hard disks at phi = 0.1, where the
//! bound's sqrt term had a margin of 7 / 6.5) stays under it at every
//! snapshot, and does outrun v0 t early, so the sqrt term is needed.

mod common;

use engine::spec::{explosion_front_reach, GasSpec, SceneSpec};

#[test]
fn the_front_stays_within_its_reach_and_outruns_v0_early() {
    let side = 300.0;
    let spec = SceneSpec::Explosion(engine::spec::ExplosionSpec {
        gas: GasSpec {
            dim: 2,
            side,
            phi: 0.1,
        },
        snapshots: 24,
        ..common::explosion_2d(side, 0.1, 1.0, common::grid(0.1, 40.0, 24))
    });
    let mut worst_ratio: f64 = 0.0;
    let mut fastest_early: f64 = 0.0;
    for seed in 0..3 {
        let out = engine::run(&spec, seed, &engine::output::Silent).unwrap();
        assert!(
            out.snapshots.len() >= 20,
            "{} snapshots",
            out.snapshots.len()
        );
        for s in &out.snapshots {
            let far = s
                .positions
                .chunks(2)
                .zip(&s.active)
                .filter(|(_, &a)| a)
                .map(|(x, _)| {
                    let d: Vec<f64> = x
                        .iter()
                        .map(|&c| {
                            let d = c - side / 2.0;
                            d - side * (d / side).round()
                        })
                        .collect();
                    (d[0] * d[0] + d[1] * d[1]).sqrt()
                })
                .fold(0.0, f64::max);
            let reach = explosion_front_reach(1.0, s.time, 1.0);
            worst_ratio = worst_ratio.max(far / reach);
            if (0.5..=3.0).contains(&s.time) {
                fastest_early = fastest_early.max(far / s.time);
            }
        }
    }
    assert!(
        worst_ratio < 1.0,
        "the front got to {worst_ratio:.3} of its estimated reach"
    );
    // Here 0.73 of the reach at worst, and 5.1 v0 between t = 0.5 and 3:
    // v0 t alone is no bound.
    assert!(
        fastest_early > 2.0,
        "the front ran at most {fastest_early:.2} v0 early on"
    );
}
