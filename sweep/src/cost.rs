//! Cost estimates for `sweep check` and for scheduling big jobs first.
//!
//! SHIM: the engine is to provide `SceneSpec::expected_collisions(&self) -> f64`;
//! until it does, [`expected_collisions`] computes the same kinetic-theory
//! estimate here: Haff's law with the Enskog collision frequency
//! (physics.md section 8), the per-particle collision count being
//! `C(t) = integral omega_E sqrt(T) dt = (2 omega_E / c) ln(1 + c t / 2)`, with
//! cooling switched off once the thermal speed falls to the cut-off `delta`
//! (below it collisions are elastic). Clustering lowers the true count, so this
//! is an upper estimate at late times; `max_collisions` caps it.

use crate::manifest::{enskog_collision_frequency, enskog_g2};
use engine::spec::{LawSpec, SceneSpec};

/// Homogeneous cooling rate c of dT/dt = -c T^{3/2} (physics.md section 8).
pub fn haff_rate(dim: usize, n: f64, phi: f64, r: f64) -> f64 {
    let d = dim as f64;
    let a2 = 16.0 * (1.0 - r) * (1.0 - 2.0 * r * r)
        / (9.0 + 24.0 * d + 8.0 * r * d - 41.0 * r + 30.0 * (1.0 - r) * r * r);
    let pre = if dim == 2 { std::f64::consts::PI.sqrt() } else { 4.0 * std::f64::consts::PI.sqrt() / 3.0 };
    pre * n * enskog_g2(dim, phi) * (1.0 - r * r) * (1.0 + 3.0 * a2 / 16.0)
}

/// Expected total number of binary collisions of one realization.
pub fn expected_collisions(spec: &SceneSpec) -> f64 {
    match spec {
        SceneSpec::FreeCooling(fc) => {
            let n_part = fc.gas.n_particles() as f64;
            let omega = enskog_collision_frequency(&fc.gas);
            let res = match fc.law {
                LawSpec::Smooth(r) => r,
                LawSpec::Rough { restitution, .. } => restitution,
            };
            let t = fc.grid.t_max;
            let c = haff_rate(fc.gas.dim, fc.gas.number_density(), fc.gas.realised_phi(), res.r0);
            let per_particle = if c <= 0.0 {
                omega * t
            } else {
                // Time at which sqrt(T) reaches delta (cooling stops there).
                let t_star = if res.delta > 0.0 && res.delta < 1.0 { 2.0 * (1.0 / res.delta - 1.0) / c } else { f64::INFINITY };
                let t1 = t.min(t_star);
                2.0 * omega / c * (1.0 + c * t1 / 2.0).ln() + omega * res.delta * (t - t1).max(0.0)
            };
            let total = n_part * per_particle / 2.0;
            match fc.max_collisions {
                Some(m) => total.min(m as f64),
                None => total,
            }
        }
        _ => f64::NAN,
    }
}

/// Human-readable duration: `45 s`, `12 min`, `3.2 h`, `5.1 days`.
pub fn human_seconds(s: f64) -> String {
    if !s.is_finite() {
        "unknown".into()
    } else if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 2.0 * 86400.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86400.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::spec::*;

    fn spec(r0: f64, delta: f64, t_max: f64) -> SceneSpec {
        SceneSpec::FreeCooling(FreeCoolingSpec {
            gas: GasSpec { dim: 2, side: 100.0, phi: 0.1 },
            law: LawSpec::Smooth(Restitution { r0, delta, sigma: f64::INFINITY }),
            k0: None,
            grid: SampleGrid { t_max, t_first: 0.01, samples: 10 },
            max_collisions: None,
            extras: Extras::default(),
        })
    }

    #[test]
    fn elastic_is_linear_in_time_and_inelastic_slower() {
        let e1 = expected_collisions(&spec(1.0, 0.0, 10.0));
        let e2 = expected_collisions(&spec(1.0, 0.0, 20.0));
        assert!((e2 / e1 - 2.0).abs() < 1e-12);
        let i = expected_collisions(&spec(0.5, 0.0, 20.0));
        assert!(i < e2 && i > 0.0);
        // A cut-off keeps collisions going at late times.
        assert!(expected_collisions(&spec(0.5, 0.1, 1e4)) > expected_collisions(&spec(0.5, 0.0, 1e4)));
    }
}
