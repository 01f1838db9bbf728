//! Checkpoints: a run stopped at any safe point and continued from its
//! checkpoint gives output bitwise identical to the uninterrupted run, for
//! every scene and variant (smooth and rough free cooling with extras and a
//! lattice start, aggregation with and without rotation, explosions with
//! hopping, ambient gas, snapshots and an early stop, viscoelastic
//! explosions with both integrators). Offering checkpoints does not perturb
//! a run either, and a checkpoint of another run is refused.

mod common;
use common::*;
use engine::output::Silent;
use engine::soft::{Integrator, ViscoelasticSpec};
use engine::spec::*;
use engine::{Checkpoint, CheckpointSink, EngineError, NoCheckpoints};

/// Takes every checkpoint offered.
#[derive(Default)]
struct Every(Vec<Checkpoint>);

impl CheckpointSink for Every {
    fn due(&mut self) -> bool {
        true
    }
    fn save(&mut self, c: Checkpoint) {
        self.0.push(c);
    }
}

/// Everything the run returns, as text that round-trips every f64.
fn text(r: &engine::Realization) -> String {
    format!("{r:?}")
}

/// Checks that resuming from a spread of the checkpoints (as bytes read back
/// from storage) reproduces the uninterrupted run, including a second
/// interruption of a resumed run.
fn resumes_identically(spec: &SceneSpec, seed: u64) {
    let whole = engine::run(spec, seed, &Silent).unwrap();
    let mut every = Every::default();
    let offered = engine::run_resumable(spec, seed, &Silent, None, &mut every).unwrap();
    assert_eq!(
        text(&offered),
        text(&whole),
        "offering checkpoints changed the run"
    );
    let all = every.0;
    assert!(all.len() >= 3, "only {} checkpoints offered", all.len());
    let n = all.len();
    let mid_interval = all
        .windows(2)
        .position(|w| w[0].next_sample() == w[1].next_sample());
    eprintln!(
        "{n} checkpoints, first mid-interval one: {mid_interval:?}, {} bytes each, {} events per particle",
        all[0].as_bytes().len(), whole.events as f64 / whole.n_particles as f64
    );
    let mut picks = vec![0, n / 3, n / 2, n - 1];
    picks.extend(mid_interval);
    picks.sort_unstable();
    picks.dedup();
    for k in picks {
        let c = Checkpoint::from_bytes(all[k].as_bytes().to_vec()).unwrap();
        assert!(c.belongs_to(spec, seed));
        let mut later = Every::default();
        let resumed =
            engine::run_resumable(spec, seed, &Silent, Some(c.clone()), &mut later).unwrap();
        assert_eq!(
            text(&resumed),
            text(&whole),
            "resumed from checkpoint {k} of {n} ({c:?})"
        );
        // The resumed run offers the same later checkpoints, byte for byte.
        assert_eq!(later.0[..], all[k + 1..], "checkpoints after {k} differ");
        if let Some(c2) = later.0.get(later.0.len() / 2) {
            let again =
                engine::run_resumable(spec, seed, &Silent, Some(c2.clone()), &mut NoCheckpoints)
                    .unwrap();
            assert_eq!(text(&again), text(&whole), "resumed twice from {k}");
        }
    }
}

fn with_extras(spec: SceneSpec) -> SceneSpec {
    let SceneSpec::FreeCooling(mut fc) = spec else {
        unreachable!()
    };
    fc.extras = Extras {
        clusters: true,
        velocity_distribution: true,
    };
    SceneSpec::FreeCooling(fc)
}

#[test]
fn free_cooling_smooth_2d_with_extras() {
    resumes_identically(&with_extras(smooth(2, 40.0, 0.3, 0.95, 1e-4, 100.0, 3)), 3);
}

#[test]
fn free_cooling_rough_3d() {
    resumes_identically(&rough(3, 12.0, 0.25, 0.99, 0.2, 0.5, 100.0, 2), 5);
}

#[test]
fn free_cooling_dense_lattice_start() {
    // phi above the random-insertion limit: a melted lattice (notes kept).
    resumes_identically(&smooth(2, 16.0, 0.6, 0.9, 1e-4, 5.0, 6), 1);
}

#[test]
fn free_cooling_collision_limit() {
    let SceneSpec::FreeCooling(mut fc) = smooth(2, 30.0, 0.3, 0.8, 1e-4, 50.0, 10) else {
        unreachable!()
    };
    fc.max_collisions = Some(4000);
    resumes_identically(&SceneSpec::FreeCooling(fc), 2);
}

fn aggregation(dim: usize, side: f64, rotation: bool) -> SceneSpec {
    SceneSpec::Aggregation(AggregationSpec {
        gas: GasSpec {
            dim,
            side,
            phi: 0.2,
        },
        rotation,
        q: if dim == 2 { 0.5 } else { 0.4 },
        k0: Some(1.0),
        grid: SampleGrid {
            t_max: 200.0,
            t_first: 0.5,
            samples: 4,
        },
        max_collisions: None,
        extras: Extras {
            clusters: false,
            velocity_distribution: true,
        },
    })
}

#[test]
fn aggregation_with_and_without_rotation() {
    resumes_identically(&aggregation(2, 40.0, false), 4);
    resumes_identically(&aggregation(3, 14.0, true), 6);
}

fn explosion(kappa: Option<f64>, lambda: f64, side: f64, t_max: f64) -> SceneSpec {
    SceneSpec::Explosion(ExplosionSpec {
        lambda,
        kappa,
        snapshots: 3,
        ..common::explosion_2d(side, 0.3, 0.5, common::grid(1.0, t_max, 4))
    })
}

#[test]
fn explosion_with_hopping_and_snapshots() {
    let spec = explosion(Some(0.0), 0.0, 100.0, 150.0);
    let out = engine::run(&spec, 2, &Silent).unwrap();
    assert!(
        *out.series("hopped").unwrap().last().unwrap() > 0.0,
        "nobody hopped"
    );
    resumes_identically(&spec, 2);
}

#[test]
fn explosion_with_hopping_in_an_ambient_gas() {
    let spec = explosion(Some(0.0), 1.0, 80.0, 60.0);
    let out = engine::run(&spec, 2, &Silent).unwrap();
    assert!(
        *out.series("hopped").unwrap().last().unwrap() > 0.0,
        "nobody hopped"
    );
    resumes_identically(&spec, 2);
}

#[test]
fn explosion_in_an_ambient_gas() {
    resumes_identically(&explosion(None, 1.0, 50.0, 20.0), 3);
}

#[test]
fn explosion_reaching_the_boundary() {
    let spec = explosion(None, 0.0, 30.0, 60.0);
    let out = engine::run(&spec, 1, &Silent).unwrap();
    assert_eq!(out.stop, engine::output::StopReason::FrontReachedBoundary);
    resumes_identically(&spec, 1);
}

fn viscoelastic(integrator: Integrator) -> SceneSpec {
    SceneSpec::ViscoelasticExplosion(ViscoelasticSpec {
        integrator,
        ..ViscoelasticSpec::new(
            2,
            60.0,
            SampleGrid {
                t_max: 30.0,
                t_first: 0.5,
                samples: 8,
            },
        )
    })
}

#[test]
fn viscoelastic_rk4_and_verlet() {
    resumes_identically(&viscoelastic(Integrator::Rk4), 1);
    resumes_identically(&viscoelastic(Integrator::VelocityVerlet), 2);
}

#[test]
fn viscoelastic_reaching_the_boundary() {
    // The front gets within two diameters of L/2 = 20 near t = 10-20; the
    // last checkpoint is at most 1000 steps before the stop.
    let spec = SceneSpec::ViscoelasticExplosion(ViscoelasticSpec::new(
        2,
        40.0,
        SampleGrid {
            t_max: 200.0,
            t_first: 0.5,
            samples: 12,
        },
    ));
    let out = engine::run(&spec, 1, &Silent).unwrap();
    assert_eq!(out.stop, engine::output::StopReason::FrontReachedBoundary);
    assert!(out.time.len() < 13);
    resumes_identically(&spec, 1);
}

#[test]
fn a_checkpoint_of_another_run_is_refused() {
    let spec = smooth(2, 30.0, 0.2, 0.8, 1e-4, 10.0, 5);
    let mut every = Every::default();
    engine::run_resumable(&spec, 1, &Silent, None, &mut every).unwrap();
    let c = &every.0[1];
    assert!(!c.belongs_to(&spec, 2));
    let other_seed = engine::run_resumable(&spec, 2, &Silent, Some(c.clone()), &mut NoCheckpoints);
    assert!(
        matches!(other_seed, Err(EngineError::Checkpoint(_))),
        "{other_seed:?}"
    );
    let other_spec = smooth(2, 30.0, 0.2, 0.7, 1e-4, 10.0, 5);
    let e = engine::run_resumable(&other_spec, 1, &Silent, Some(c.clone()), &mut NoCheckpoints)
        .unwrap_err()
        .to_string();
    assert!(e.contains("other parameters or another seed"), "{e}");
    let mut bytes = c.as_bytes().to_vec();
    let k = bytes.len() / 2;
    bytes[k] ^= 4;
    let e = Checkpoint::from_bytes(bytes).unwrap_err().to_string();
    assert!(e.contains("checksum"), "{e}");
}

/// The 2D viscoelastic explosion at L = 30 (t_first = 0.5) whose seed-1
/// checkpoint of format version 1 is `bytes`, and that checkpoint (read,
/// checked to be version 1 and to belong to it).
fn version_1_checkpoint(bytes: &[u8], t_max: f64, samples: usize) -> (SceneSpec, Checkpoint) {
    let spec = SceneSpec::ViscoelasticExplosion(ViscoelasticSpec::new(
        2,
        30.0,
        SampleGrid {
            t_max,
            t_first: 0.5,
            samples,
        },
    ));
    let c = Checkpoint::from_bytes(bytes.to_vec()).unwrap();
    assert_eq!(c.version(), 1);
    assert!(c.belongs_to(&spec, 1));
    (spec, c)
}

/// A checkpoint of format version 1 (written by the build before the
/// viscoelastic explosion's state lost its measured collision time and its
/// boundary note: `data/viscoelastic_v1.ckpt`, the fifth of nine
/// checkpoints of this run, t = 1.34) is still read, and the run it resumes
/// is the uninterrupted one of this build: jobs checkpointed by the older
/// build go on after an upgrade instead of starting again.
#[test]
fn a_version_1_checkpoint_resumes() {
    let (spec, c) = version_1_checkpoint(include_bytes!("data/viscoelastic_v1.ckpt"), 5.0, 8);
    let mut whole = engine::run(&spec, 1, &Silent).unwrap();
    let mut resumed =
        engine::run_resumable(&spec, 1, &Silent, Some(c), &mut NoCheckpoints).unwrap();
    // The notes of the start travel in the checkpoint, so those of the
    // older build come back: since session 12 this build adds one the old
    // did not write (how far the front can get by t_max). Every note of the
    // resumed run is one of this build's; all else is bit for bit the same.
    for n in &resumed.notes {
        assert!(whole.notes.contains(n), "{n:?} not in {:?}", whole.notes);
    }
    whole.notes.clear();
    resumed.notes.clear();
    assert_eq!(text(&resumed), text(&whole));
}

/// A version-1 checkpoint taken after the front reached the boundary
/// (`data/viscoelastic_v1_past_boundary.ckpt`: the last of 30 of this run
/// by the previous build, t = 99.98, which went on to t_max past the
/// boundary at t = 9.5) holds samples that felt periodic images: it is
/// refused as a checkpoint (the runner then starts the job again), not
/// resumed into a longer, contaminated series (found by a review).
#[test]
fn a_version_1_checkpoint_past_the_boundary_is_refused() {
    let (spec, c) = version_1_checkpoint(
        include_bytes!("data/viscoelastic_v1_past_boundary.ckpt"),
        100.0,
        10,
    );
    match engine::run_resumable(&spec, 1, &Silent, Some(c), &mut NoCheckpoints) {
        Err(EngineError::Checkpoint(why)) => assert!(why.contains("periodic boundary"), "{why}"),
        other => panic!("resumed: {other:?}"),
    }
}

/// The 2D explosion (L = 30, r = 0.5, t = 0.5..5, 8 samples) whose seed-1
/// checkpoints of format version 2 are `data/explosion_v2_lambda0.ckpt`
/// and `data/explosion_v2_lambda03.ckpt` (the fifth of eight, t = 1.34,
/// written by the build before the scene counted collisions with an active
/// particle apart, 4e7b896).
fn version_2_explosion(lambda: f64, bytes: &[u8]) -> (SceneSpec, Checkpoint) {
    let spec = SceneSpec::Explosion(ExplosionSpec {
        lambda,
        ..common::explosion_2d(30.0, 0.2, 0.5, common::grid(0.5, 5.0, 8))
    });
    let c = version_2_checkpoint(&spec, bytes);
    (spec, c)
}

/// `bytes` read as a checkpoint, checked to be of format version 2 and of
/// `spec`'s seed-1 run.
fn version_2_checkpoint(spec: &SceneSpec, bytes: &[u8]) -> Checkpoint {
    let c = Checkpoint::from_bytes(bytes.to_vec()).unwrap();
    assert_eq!(c.version(), 2);
    assert!(c.belongs_to(spec, 1));
    c
}

/// In a gas at rest every collision has an active particle, so a version-2
/// checkpoint resumes into this build's uninterrupted run bit for bit.
#[test]
fn a_version_2_explosion_checkpoint_at_rest_resumes() {
    let (spec, c) = version_2_explosion(0.0, include_bytes!("data/explosion_v2_lambda0.ckpt"));
    let whole = engine::run(&spec, 1, &Silent).unwrap();
    let resumed = engine::run_resumable(&spec, 1, &Silent, Some(c), &mut NoCheckpoints).unwrap();
    assert_eq!(text(&resumed), text(&whole));
}

/// With a moving ambient gas (lambda > 0) the older build's count mixed in
/// the ambient gas's own collisions and cannot be split: the checkpoint is
/// refused (the runner then starts the job again), not resumed into a
/// series that changes meaning halfway.
#[test]
fn a_version_2_explosion_checkpoint_in_an_ambient_gas_is_refused() {
    let (spec, c) = version_2_explosion(0.3, include_bytes!("data/explosion_v2_lambda03.ckpt"));
    match engine::run_resumable(&spec, 1, &Silent, Some(c), &mut NoCheckpoints) {
        Err(EngineError::Checkpoint(why)) => assert!(why.contains("older build"), "{why}"),
        other => panic!("resumed: {other:?}"),
    }
}

/// A version-2 checkpoint of a hopping explosion in a dilute gas, whose
/// event cells (2.6 d wide at phi = 0.05) the older build took for the
/// hopping rule's squares, is refused rather than resumed into a run of
/// two rules (found by a review; `data/explosion_v2_dilute_hopping.ckpt`:
/// L = 60, phi = 0.05, r = 0.1, kappa = 0, t = 0.5..50, 8 samples, seed 1,
/// the fifth of eight, by 4e7b896).
#[test]
fn a_version_2_checkpoint_of_dilute_hopping_is_refused() {
    let spec = SceneSpec::Explosion(ExplosionSpec {
        kappa: Some(0.0),
        ..common::explosion_2d(60.0, 0.05, 0.1, common::grid(0.5, 50.0, 8))
    });
    let c = version_2_checkpoint(
        &spec,
        include_bytes!("data/explosion_v2_dilute_hopping.ckpt"),
    );
    match engine::run_resumable(&spec, 1, &Silent, Some(c), &mut NoCheckpoints) {
        Err(EngineError::Checkpoint(why)) => assert!(why.contains("hopping rule"), "{why}"),
        other => panic!("resumed: {other:?}"),
    }
}

/// A free-cooling checkpoint of format version 3, whose event loop still
/// kept the time by which every particle had collided once
/// (`data/free_cooling_v3.ckpt`: 2D, L = 30, phi = 0.2, r = 0.5,
/// delta = 1e-4, t = 0.5..5, 8 samples, seed 1, the fifth safe point, by
/// 96ad748), resumes into this build's uninterrupted run bit for bit, its
/// initial collision time now kinetic theory's.
#[test]
fn a_version_3_free_cooling_checkpoint_resumes() {
    let spec = SceneSpec::FreeCooling(FreeCoolingSpec {
        gas: GasSpec {
            dim: 2,
            side: 30.0,
            phi: 0.2,
        },
        law: LawSpec::Smooth(Restitution {
            r0: 0.5,
            delta: 1e-4,
            sigma: f64::INFINITY,
        }),
        k0: None,
        grid: common::grid(0.5, 5.0, 8),
        max_collisions: None,
        extras: Extras::default(),
    });
    let c = Checkpoint::from_bytes(include_bytes!("data/free_cooling_v3.ckpt").to_vec()).unwrap();
    assert_eq!(c.version(), 3);
    assert!(c.belongs_to(&spec, 1));
    let whole = engine::run(&spec, 1, &Silent).unwrap();
    let resumed = engine::run_resumable(&spec, 1, &Silent, Some(c), &mut NoCheckpoints).unwrap();
    assert_eq!(text(&resumed), text(&whole));
}
