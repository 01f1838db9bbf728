//! Cost estimates for `sweep check` and for scheduling big jobs first.
//!
//! The work comes from the engine's estimate (`SceneSpec::expected_work`,
//! in `SceneSpec::work_unit`); for free cooling it is the collision count
//! of kinetic theory (the Enskog rate integrated along Haff's law, or along
//! the Huthmann-Zippelius equations for rough particles: within 1% of the
//! measured count for dilute rough disks), capped by `max_collisions`. With
//! a cut-off `delta` the true count is higher at late times (cooling stops
//! once the thermal speed reaches delta) and clustering changes it; outside
//! the homogeneous regime it is an order-of-magnitude estimate.

use engine::spec::SceneSpec;

/// Expected work of one realization in the scene's `work_unit`: binary
/// collisions, or particle steps for force-based MD.
pub fn expected_work(spec: &SceneSpec) -> f64 {
    let e = spec.expected_work();
    match spec {
        SceneSpec::FreeCooling(fc) => match fc.max_collisions {
            Some(m) => e.min(m as f64),
            None => e,
        },
        _ => e,
    }
}

/// For a smooth free-cooling gas with a cut-off `delta`: the time by which
/// Haff's law brings the thermal speed sqrt(T) down to delta, when that is
/// before `t_max`. From then on most collisions are (nearly) elastic and
/// the gas goes on colliding where Haff's law says it has cooled, so the
/// estimate can be far too low (an audit, 3D, phi = 0.02, r = 0.7,
/// t_max = 2e4: 2.4-7.6x more collisions at delta = 0.5, 61x at delta = 5).
pub fn cut_off_reached(spec: &SceneSpec) -> Option<f64> {
    let SceneSpec::FreeCooling(fc) = spec else {
        return None;
    };
    let engine::spec::LawSpec::Smooth(r) = fc.law else {
        return None;
    };
    if r.delta <= 0.0 || r.r0 >= 1.0 {
        return None;
    }
    if r.delta >= 1.0 {
        return Some(0.0);
    }
    let g = &fc.gas;
    let c = engine::theory::haff_rate(g.dim, g.number_density(), g.realised_phi(), r.r0);
    // sqrt(T) = 1 / (1 + c t / 2) = delta.
    let t = 2.0 * (1.0 / r.delta - 1.0) / c;
    (t < fc.grid.t_max).then_some(t)
}

/// Scheduling weight of a job: for free cooling the collision count of the
/// same gas without dissipation (N omega_E t_max / 2), an upper bound that
/// ranks big and long jobs first whatever their restitution; otherwise the
/// expected work.
pub fn scheduling_weight(spec: &SceneSpec) -> f64 {
    match spec {
        SceneSpec::FreeCooling(fc) => {
            let w = fc.gas.n_particles() as f64
                * crate::manifest::enskog_collision_frequency(&fc.gas)
                * fc.grid.t_max
                / 2.0;
            match fc.max_collisions {
                Some(m) => w.min(m as f64),
                None => w,
            }
        }
        other => expected_work(other),
    }
}

/// Human-readable duration: `0.3 s`, `45 s`, `12 min`, `3.2 h`, `5.1 days`
/// (tenths below 10 s, so that a small sweep does not read "0 s").
pub fn human_seconds(s: f64) -> String {
    if !s.is_finite() {
        "unknown".into()
    } else if s <= 0.0 {
        "0 s".into()
    } else if s < 9.95 {
        format!("{s:.1} s")
    } else if s < 90.0 {
        // `+ 0.0` turns -0 (an empty sum of nothing) into 0.
        format!("{:.0} s", s.max(0.0) + 0.0)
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
            gas: GasSpec {
                dim: 2,
                side: 100.0,
                phi: 0.1,
            },
            law: LawSpec::Smooth(Restitution {
                r0,
                delta,
                sigma: f64::INFINITY,
            }),
            k0: None,
            grid: SampleGrid {
                t_max,
                t_first: 0.01,
                samples: 10,
            },
            max_collisions: None,
            extras: Extras::default(),
        })
    }

    #[test]
    fn elastic_is_linear_in_time_and_capped() {
        let e1 = expected_work(&spec(1.0, 0.0, 10.0));
        let e2 = expected_work(&spec(1.0, 0.0, 20.0));
        assert!((e2 / e1 - 2.0).abs() < 1e-9);
        assert!(expected_work(&spec(0.5, 0.0, 20.0)) < e2);
        let SceneSpec::FreeCooling(mut fc) = spec(1.0, 0.0, 20.0) else {
            unreachable!()
        };
        fc.max_collisions = Some(10);
        assert_eq!(expected_work(&SceneSpec::FreeCooling(fc)), 10.0);
        assert_eq!(human_seconds(30.0), "30 s");
        assert_eq!(human_seconds(7200.0), "2.0 h");
    }
}

#[cfg(test)]
mod human_tests {
    #[test]
    fn no_negative_zero_seconds() {
        assert_eq!(super::human_seconds(-0.0), "0 s");
        assert_eq!(super::human_seconds(0.0), "0 s");
        assert_eq!(super::human_seconds(0.4), "0.4 s");
        assert_eq!(super::human_seconds(9.94), "9.9 s");
        assert_eq!(super::human_seconds(9.96), "10 s");
        assert_eq!(super::human_seconds(120.0), "2 min");
    }
}
