//! Helpers shared by the physics tests: build specs, average realizations.
#![allow(dead_code)]

use engine::spec::*;

pub fn smooth(
    dim: usize,
    side: f64,
    phi: f64,
    r: f64,
    delta: f64,
    t_max: f64,
    samples: usize,
) -> SceneSpec {
    SceneSpec::FreeCooling(FreeCoolingSpec {
        gas: GasSpec { dim, side, phi },
        law: LawSpec::Smooth(Restitution {
            r0: r,
            delta,
            sigma: f64::INFINITY,
        }),
        k0: None,
        grid: SampleGrid {
            t_max,
            t_first: t_max / 100.0,
            samples,
        },
        max_collisions: None,
        extras: Extras::default(),
    })
}

pub fn rough(
    dim: usize,
    side: f64,
    phi: f64,
    r: f64,
    beta: f64,
    k0: f64,
    t_max: f64,
    samples: usize,
) -> SceneSpec {
    let q = if dim == 2 { 0.5 } else { 0.4 };
    let mut spec = FreeCoolingSpec {
        gas: GasSpec { dim, side, phi },
        law: LawSpec::Rough {
            restitution: Restitution::constant(r),
            beta,
            q,
        },
        k0: Some(k0),
        grid: SampleGrid {
            t_max,
            t_first: t_max / 100.0,
            samples,
        },
        max_collisions: None,
        extras: Extras::default(),
    };
    // A broken collision law can make a collision storm instead of a wrong
    // number: cap the run at 20 times the Huthmann-Zippelius count, so that
    // such a run stops short (`CollisionLimit`, shorter series) and its
    // test fails. (Not every hang is one: with the spin update of j flipped
    // the energy grows without bound and the run drowns in cell crossings,
    // 2.1e3 collisions/s, which no collision cap counts.)
    let expected = SceneSpec::FreeCooling(spec).expected_work();
    spec.max_collisions = Some((20.0 * expected) as u64 + 100_000);
    SceneSpec::FreeCooling(spec)
}

/// Box side giving about `n` particles at `phi`.
pub fn side_for(dim: usize, n: usize, phi: f64) -> f64 {
    (n as f64 * unit_sphere_volume(dim) / phi).powf(1.0 / dim as f64)
}

/// Mean over seeds of a named series, with the time grid.
pub fn ensemble(spec: &SceneSpec, seeds: std::ops::Range<u64>, name: &str) -> (Vec<f64>, Vec<f64>) {
    let runs: Vec<_> = seeds
        .map(|s| engine::run(spec, s, &engine::output::Silent).expect("run"))
        .collect();
    let nt = runs[0].time.len();
    let mut mean = vec![0.0; nt];
    for r in &runs {
        for (m, v) in mean.iter_mut().zip(r.series(name).unwrap()) {
            *m += v / runs.len() as f64;
        }
    }
    (runs[0].time.clone(), mean)
}

/// A 2D explosion: an impulse of speed v0 = 1 into a gas at rest with
/// constant restitution `r` above the cut-off delta = 1e-4, no ambient
/// temperature, no hopping, no snapshots; tests change the rest with
/// struct update syntax.
pub fn explosion_2d(side: f64, phi: f64, r: f64, grid: SampleGrid) -> ExplosionSpec {
    ExplosionSpec {
        gas: GasSpec { dim: 2, side, phi },
        v0: 1.0,
        restitution: Restitution {
            r0: r,
            delta: 1e-4,
            sigma: f64::INFINITY,
        },
        lambda: 0.0,
        kappa: None,
        n_check: 100,
        grid,
        snapshots: 0,
        max_collisions: None,
    }
}

/// The sample grid from `t_first` to `t_max` with `samples` log-spaced times.
pub fn grid(t_first: f64, t_max: f64, samples: usize) -> SampleGrid {
    SampleGrid {
        t_max,
        t_first,
        samples,
    }
}

/// An explosion whose energy is conserved (r = 1, no hopping) stores no E:
/// the scene watches it instead and notes a drift beyond 1e-10 (relative).
pub fn assert_energy_watched(out: &engine::Realization) {
    assert!(out.series("E").is_none());
    assert!(out.notes.iter().any(|n| n.contains("E(t) is constant")));
    assert!(
        !out.notes.iter().any(|n| n.contains("drifted")),
        "{:?}",
        out.notes
    );
}

/// Two viscoelastic particles on a line, the force kernel alone: the
/// head-on collision of the integrator tests (particles 0 and 1 active).
pub struct Pair(pub engine::soft::force::Viscoelastic, pub [u32; 2]);

impl engine::soft::integrate::Dynamics<1> for Pair {
    fn active(&self) -> &[u32] {
        &self.1
    }
    fn accelerations(&mut self, x: &[[f64; 1]], v: &[[f64; 1]], acc: &mut [[f64; 1]]) {
        let f = self
            .0
            .pair(&[x[0][0] - x[1][0]], &[v[0][0] - v[1][0]])
            .map_or(0.0, |p| p.force[0]);
        acc[0] = [f];
        acc[1] = [-f];
    }
}
