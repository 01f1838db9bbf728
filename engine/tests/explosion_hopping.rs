//! The hopping variant of the 2D explosion (physics.md section 5): every
//! n_check collisions, moving particles with >= 8 neighbours that move
//! outward relative to their neighbourhood faster than kappa |v_cm| leave
//! the plane. Checks: a threshold no particle can meet leaves the dynamics
//! bit for bit unchanged (the check itself does not perturb the run); a low
//! threshold removes particles, and removed particles carry no energy and
//! are no longer active.

mod common;

use engine::spec::*;

fn spec(kappa: Option<f64>) -> SceneSpec {
    SceneSpec::Explosion(ExplosionSpec {
        kappa,
        ..common::explosion_2d(120.0, 0.3, 0.5, common::grid(1.0, 300.0, 20))
    })
}

fn bits(out: &engine::Realization, name: &str) -> Vec<u64> {
    out.series(name)
        .unwrap()
        .iter()
        .map(|x| x.to_bits())
        .collect()
}

#[test]
fn an_unreachable_threshold_changes_nothing() {
    let plain = engine::run(&spec(None), 2, &engine::output::Silent).unwrap();
    let checked = engine::run(&spec(Some(1e12)), 2, &engine::output::Silent).unwrap();
    for name in ["R", "Na", "E", "Pr"] {
        assert_eq!(bits(&plain, name), bits(&checked, name), "{name} differs");
    }
    assert!(checked.series("hopped").unwrap().iter().all(|h| *h == 0.0));
}

#[test]
fn a_low_threshold_removes_particles_from_the_front() {
    let out = engine::run(&spec(Some(0.0)), 2, &engine::output::Silent).unwrap();
    let hopped = out.series("hopped").unwrap();
    assert!(hopped.windows(2).all(|w| w[1] >= w[0]));
    assert!(*hopped.last().unwrap() > 0.0, "nobody hopped: {hopped:?}");
    let plain = engine::run(&spec(None), 2, &engine::output::Silent).unwrap();
    // Hopping takes energy out with the particles.
    assert!(out.series("E").unwrap().last() < plain.series("E").unwrap().last());
}

/// The hopping rule's neighbours are the particles in the 8 squares of side
/// d around a particle's own (physics.md section 5), whatever cells the
/// event loop uses: `Edmd::surrounding` against a brute-force count over
/// all particles, in a dense gas (cells of one diameter, read off the cell
/// lists) and in dilute ones, whose event cells are 1.2-3.6 diameters wide.
/// Until session 13 the event cells were taken for the squares: at
/// phi = 0.05 particles 2.3 d away counted as neighbours (found by an
/// audit).
#[test]
fn neighbours_are_the_particles_in_the_eight_unit_squares_around() {
    use engine::edmd::Edmd;
    use engine::geometry::{CellGrid, PeriodicBox};
    use engine::laws::Smooth;
    use engine::particles::Particles;
    for (phi, side) in [(0.3, 60.0), (0.1, 100.0), (0.05, 150.0), (0.02, 200.0)] {
        let spec = common::explosion_2d(side, phi, 0.5, common::grid(1.0, 2.0, 2));
        let bx = PeriodicBox::<2>::new(side);
        let mut rng = engine::random::Stream::new(11);
        let n = spec.gas.n_particles();
        let pos = engine::init::random_positions_around(&mut rng, &bx, vec![], n).unwrap();
        let sim = Edmd::new(
            bx,
            Particles::new(pos, vec![[0.0, 0.0]; n], vec![]),
            Smooth::new(spec.restitution),
            1.0,
        );
        let squares = CellGrid::<2>::new(side, 1.0);
        let sq = |x: &[f64; 2]| squares.coords_of(x);
        let m = squares.per_axis;
        let near = |a: usize, b: usize| {
            let d = (a + m - b) % m;
            d <= 1 || d == m - 1
        };
        let (mut out, mut counted) = (vec![], 0);
        for i in 0..n {
            sim.surrounding(i, &squares, &mut out);
            out.sort_unstable();
            let own = sq(&sim.p.kin[i].pos);
            let brute: Vec<usize> = (0..n)
                .filter(|&j| {
                    let q = sq(&sim.p.kin[j].pos);
                    q != own && near(q[0], own[0]) && near(q[1], own[1])
                })
                .collect();
            assert_eq!(
                out, brute,
                "phi = {phi}, particle {i} at {:?}",
                sim.p.kin[i].pos
            );
            counted += out.len();
        }
        // The 8 squares hold 8 n particles on average, less those a disk
        // keeps out (the part of its exclusion disk, area pi, outside its
        // own square: about 2.2): between 5 n and 8 n.
        let density = phi / std::f64::consts::FRAC_PI_4;
        let mean = counted as f64 / n as f64;
        assert!(
            (5.0 * density..8.0 * density).contains(&mean),
            "phi = {phi}: {mean} neighbours on average, expected 5-8 x {density}"
        );
        if phi < 0.1 {
            assert!(
                sim.grid.width > 1.1,
                "phi = {phi}: cells {} wide",
                sim.grid.width
            );
        }
    }
}

/// kappa is the excess over the neighbourhood's flow a particle needs to
/// hop: 0 and above only (a negative threshold would remove particles that
/// lag behind the flow), finite, refused by name with the range before any
/// work (found by a user audit: negative values were accepted silently).
#[test]
fn kappa_must_be_finite_and_non_negative() {
    let errors = |kappa: f64| {
        let SceneSpec::Explosion(ex) = spec(Some(kappa)) else {
            unreachable!()
        };
        ex.validate()
            .iter()
            .map(|e| e.to_string())
            .collect::<Vec<_>>()
    };
    for ok in [0.0, 0.25, 1.0, 1e12] {
        assert!(errors(ok).is_empty(), "kappa = {ok}: {:?}", errors(ok));
    }
    for bad in [
        -0.1,
        -1.0,
        -0.0 - 1e-300,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        let e = errors(bad);
        assert!(
            e.len() == 1 && e[0].starts_with("kappa = ") && e[0].contains("kappa >= 0 (finite"),
            "kappa = {bad}: {e:?}"
        );
    }
}
