//! Ballistic aggregation (physics.md section 4). Every merge conserves mass,
//! momentum, centre of mass, volume and angular momentum (spin plus the
//! orbital term of the pair, taken about any fixed point); a whole run keeps
//! total mass and momentum exactly through chains of merges, never leaves
//! two particles overlapping, and stops cleanly at one particle or when an
//! aggregate reaches half the box.

use engine::laws::rough::cross_to_spin;
use engine::laws::sticky::{merge, Body};
use engine::spec::*;
use proptest::prelude::*;

fn angular_momentum<const D: usize>(b: &Body<D>, q: f64) -> Vec<f64> {
    let mut l = [0.0; 3];
    cross_to_spin::<D>(&b.pos, &b.vel, &mut l);
    let inertia = q * b.mass * b.radius * b.radius;
    (0..b.spin.len())
        .map(|k| b.mass * l[k] + inertia * b.spin[k])
        .collect()
}

proptest! {
    #[test]
    fn a_merge_conserves_everything_it_must(
        p in proptest::array::uniform6(-3.0f64..3.0), v in proptest::array::uniform6(-2.0f64..2.0),
        w in proptest::array::uniform6(-2.0f64..2.0), ma in 1.0f64..50.0, mb in 1.0f64..50.0) {
        let q = 0.4;
        let a = Body::<3> { pos: [p[0], p[1], p[2]], vel: [v[0], v[1], v[2]], mass: ma, radius: 0.5 * ma.cbrt(), spin: w[..3].to_vec() };
        let b = Body::<3> { pos: [p[3], p[4], p[5]], vel: [v[3], v[4], v[5]], mass: mb, radius: 0.5 * mb.cbrt(), spin: w[3..].to_vec() };
        let c = merge(&a, &b, q);
        prop_assert_eq!(c.mass, ma + mb);
        prop_assert!((c.radius.powi(3) - a.radius.powi(3) - b.radius.powi(3)).abs() < 1e-12 * c.radius.powi(3));
        let (la, lb, lc) = (angular_momentum(&a, q), angular_momentum(&b, q), angular_momentum(&c, q));
        for k in 0..3 {
            prop_assert!((c.mass * c.vel[k] - ma * a.vel[k] - mb * b.vel[k]).abs() < 1e-11 * (ma + mb));
            prop_assert!((c.mass * c.pos[k] - ma * a.pos[k] - mb * b.pos[k]).abs() < 1e-11 * (ma + mb));
            prop_assert!((lc[k] - la[k] - lb[k]).abs() < 1e-10 * (ma + mb), "L {lc:?} vs {la:?} + {lb:?}");
        }
    }

    #[test]
    fn a_disk_merge_conserves_angular_momentum(
        p in proptest::array::uniform4(-3.0f64..3.0), v in proptest::array::uniform4(-2.0f64..2.0),
        w in proptest::array::uniform2(-2.0f64..2.0), ma in 1.0f64..50.0, mb in 1.0f64..50.0) {
        let q = 0.5;
        let a = Body::<2> { pos: [p[0], p[1]], vel: [v[0], v[1]], mass: ma, radius: 0.5 * ma.sqrt(), spin: vec![w[0]] };
        let b = Body::<2> { pos: [p[2], p[3]], vel: [v[2], v[3]], mass: mb, radius: 0.5 * mb.sqrt(), spin: vec![w[1]] };
        let c = merge(&a, &b, q);
        let (la, lb, lc) = (angular_momentum(&a, q), angular_momentum(&b, q), angular_momentum(&c, q));
        prop_assert!((lc[0] - la[0] - lb[0]).abs() < 1e-10 * (ma + mb));
    }
}

fn spec(dim: usize, side: f64, phi: f64, t_max: f64, rotation: bool) -> SceneSpec {
    SceneSpec::Aggregation(AggregationSpec {
        gas: GasSpec { dim, side, phi },
        rotation,
        q: if dim == 2 { 0.5 } else { 0.4 },
        k0: Some(1.0),
        grid: SampleGrid {
            t_max,
            t_first: t_max / 1000.0,
            samples: 30,
        },
        max_collisions: None,
        extras: Extras::default(),
    })
}

#[test]
fn a_run_conserves_mass_and_momentum_and_never_overlaps() {
    use engine::edmd::Edmd;
    use engine::geometry::PeriodicBox;
    use engine::init::{random_positions, thermal_velocities};
    use engine::laws::Sticky;
    use engine::particles::Particles;
    use engine::random::Stream;
    let n = 3000;
    let bx = PeriodicBox::<3>::new(20.0);
    let mut rng = Stream::new(4);
    let pos = random_positions(&mut rng, &bx, n).unwrap();
    let vel = thermal_velocities::<3>(&mut rng, n, 1.0);
    let mut p = Particles::new(pos, vel, vec![0.0; 3 * n]);
    p.radius = vec![0.5; n];
    p.mass = vec![1.0; n];
    let mut sim = Edmd::new(
        bx,
        p,
        Sticky {
            rotation: true,
            q: 0.4,
        },
        0.1,
    );
    let mut t = 0.05;
    let mut grew = false;
    while sim.alive > 30 && !sim.aggregate_spans {
        sim.run_until(t, u64::MAX, &engine::output::Silent).unwrap();
        let live: Vec<usize> = (0..sim.p.len()).filter(|&k| !sim.p.is_removed(k)).collect();
        let mass: f64 = live.iter().map(|&k| sim.p.mass[k]).sum();
        assert_eq!(mass, n as f64, "mass");
        let vol: f64 = live.iter().map(|&k| sim.p.radius[k].powi(3)).sum();
        assert!(
            (vol - 0.125 * n as f64).abs() < 1e-9 * n as f64,
            "volume {vol}"
        );
        for a in 0..3 {
            let pm: f64 = live
                .iter()
                .map(|&k| sim.p.mass[k] * sim.p.kin[k].vel[a])
                .sum();
            assert!(pm.abs() < 1e-9 * n as f64, "momentum {pm}");
        }
        assert!(sim.min_distance() > 1.0 - 1e-9, "overlap after merges");
        grew |= live.iter().any(|&k| sim.p.radius[k] > 2.0);
        sim.synchronise(&engine::output::Silent);
        t *= 1.3;
    }
    assert!(
        grew,
        "no aggregate grew past radius 2 (grid growth untested)"
    );
}

#[test]
fn aggregation_stops_cleanly_at_one_particle_or_a_box_spanning_aggregate() {
    // A small dense box aggregates until an aggregate spans half the box or one is left.
    let out = engine::run(&spec(2, 12.0, 0.3, 1e6, true), 1, &engine::output::Silent).unwrap();
    assert!(
        matches!(
            out.stop,
            engine::output::StopReason::AggregateSpansBox
                | engine::output::StopReason::SingleParticle
        ),
        "{:?}",
        out.stop
    );
    let s = out.series("S").unwrap();
    assert!(s.windows(2).all(|w| w[1] <= w[0]));
    assert!(out.series("T").unwrap().iter().all(|x| x.is_finite()));
    assert!(out.series("K").unwrap().iter().all(|x| x.is_finite()));
    // N = 2: the two particles meet, one is left.
    let two = engine::run(
        &spec(3, 4.0, 2.0 * std::f64::consts::PI / 6.0 / 64.0, 1e7, false),
        3,
        &engine::output::Silent,
    )
    .unwrap();
    assert_eq!(two.n_particles, 2);
    assert_eq!(two.stop, engine::output::StopReason::SingleParticle);
}

/// Above the random-insertion limit (0.25 in 3D) aggregation starts, like
/// free cooling, from a lattice melted by elastic collisions, and says so;
/// the aggregates then grow (S falls) as at any density.
#[test]
fn dense_aggregation_starts_from_a_melted_lattice() {
    let out = engine::run(&spec(3, 12.0, 0.35, 0.5, false), 3, &engine::output::Silent).unwrap();
    assert!(
        out.notes.iter().any(|n| n.contains("lattice")),
        "{:?}",
        out.notes
    );
    let s = out.series("S").unwrap();
    assert_eq!(s[0], out.n_particles as f64);
    assert!(*s.last().unwrap() < 0.9 * s[0], "no aggregation: {s:?}");
}
