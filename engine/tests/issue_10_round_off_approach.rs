//! Regression test (issue 10, extreme cases): perfectly inelastic disks
//! (r = 0, cut-off delta = 1e-4) in a dense 2D gas form touching clusters in
//! which a pair can be found "approaching" at contact by pure round-off
//! (v_n = -3e-18 with velocities ~1e-3). Such a collision cannot change the
//! velocities (its impulse is below their last bit), so it was predicted
//! again at the same instant, 200 000 times, and the run was stopped as an
//! "inelastic collapse" although delta > 0 rules collapse out (seeds 0, 1,
//! 17, 18, 19 of 20 failed). Now the round-off of an approach is judged
//! against the particles' speeds: every seed completes, without overlap.

use engine::edmd::Edmd;
use engine::geometry::PeriodicBox;
use engine::laws::Smooth;
use engine::output::Silent;
use engine::random::Stream;
use engine::scenes::start::thermal_gas;
use engine::spec::Restitution;

#[test]
fn perfectly_inelastic_dense_disks_never_loop_at_one_instant() {
    for seed in [0u64, 1, 17] {
        let bx = PeriodicBox::<2>::new(20.0);
        let n = (0.5 * 400.0 / (std::f64::consts::PI / 4.0)).round() as usize;
        let mut notes = vec![];
        let p = thermal_gas::<2>(&mut Stream::new(seed), &bx, n, 0.5, None, &mut notes).unwrap();
        let law = Smooth::new(Restitution {
            r0: 0.0,
            delta: 1e-4,
            sigma: f64::INFINITY,
        });
        let mut sim = Edmd::new(bx, p, law, 0.05);
        let mut t = 1.0;
        let mut min_d = f64::INFINITY;
        while t <= 2000.0 {
            sim.run_until(t, u64::MAX, &Silent)
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            min_d = min_d.min(sim.min_distance());
            sim.synchronise(&Silent);
            t *= 2.0;
        }
        assert!(
            sim.collisions > 100_000,
            "seed {seed}: {} collisions",
            sim.collisions
        );
        assert!(
            min_d > 1.0 - 1e-9,
            "seed {seed}: overlap, min distance {min_d}"
        );
    }
}
