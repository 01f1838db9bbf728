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

/// The farthest moving particle of each snapshot, from the box centre.
fn farthest(out: &engine::Realization, side: f64) -> Vec<(f64, f64)> {
    out.snapshots
        .iter()
        .map(|s| {
            let far = s
                .positions
                .chunks(s.dim)
                .zip(&s.active)
                .filter(|(_, &a)| a)
                .map(|(x, _)| {
                    x.iter()
                        .map(|&c| {
                            let d = c - side / 2.0;
                            let d = d - side * (d / side).round();
                            d * d
                        })
                        .sum::<f64>()
                        .sqrt()
                })
                .fold(0.0, f64::max);
            (s.time, far)
        })
        .collect()
}

/// An inelastic blast in a gas at rest sweeps the gas into a shell that
/// keeps its radial momentum (R ~ t^(1/(D+1)), physics.md section 8), so
/// `sweep check` bounds its front by `engine::spec::inelastic_front_reach`
/// instead of v0 t (which warned for every shipped inelastic campaign,
/// whose fronts stayed at half the distance to the boundary). The front
/// stays within it at every snapshot, in 2D and 3D, and is not far inside
/// it at the end, so a bound twice too large fails too (measured here: at
/// most 0.54 of it and 0.52 at the end in 2D, 0.67 and 0.60 in 3D).
#[test]
fn an_inelastic_front_stays_within_its_snowplough_reach() {
    use engine::spec::{inelastic_front_reach, ExplosionSpec, GasSpec, SceneSpec};
    for (dim, side, t_max) in [(2, 160.0, 1500.0), (3, 60.0, 600.0)] {
        let base = common::explosion_2d(side, 0.2, 0.5, common::grid(0.5, t_max, 16));
        let spec = ExplosionSpec {
            gas: GasSpec {
                dim,
                side,
                phi: 0.2,
            },
            snapshots: 16,
            ..base
        };
        let mut worst: f64 = 0.0;
        let mut last: f64 = 1.0;
        for seed in 0..2 {
            let out =
                engine::run(&SceneSpec::Explosion(spec), seed, &engine::output::Silent).unwrap();
            assert_eq!(
                out.stop,
                engine::output::StopReason::Completed,
                "{dim}D stopped early"
            );
            let fronts = farthest(&out, side);
            for &(t, far) in &fronts {
                let reach = inelastic_front_reach(&spec.gas, &spec.restitution, 1.0, t).unwrap();
                worst = worst.max(far / reach);
            }
            let (t, far) = *fronts.last().unwrap();
            last = last
                .min(far / inelastic_front_reach(&spec.gas, &spec.restitution, 1.0, t).unwrap());
        }
        assert!(
            worst < 0.9,
            "{dim}D: the front got to {worst:.3} of its reach"
        );
        assert!(
            last > 0.4,
            "{dim}D: the front ended at {last:.3} of its reach"
        );
        // And the scene's reach is the smaller one here.
        assert!(spec.front_reach() < spec.v0 * t_max);
    }
}
