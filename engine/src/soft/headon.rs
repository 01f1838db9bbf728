//! The head-on collision of two particles: the accuracy study of the
//! integrators (`sweep accuracy`), the Schwager-Poeschel restitution series
//! and a converged reference computed by the engine itself.
//!
//! The collision runs through the same force kernel ([`super::force`]) and the
//! same integrators ([`super::integrate`]) as the explosion scene, in one
//! dimension: particles at `x = -1` and `x = +1` (just touching) with
//! velocities `+u/2` and `-u/2`, so the contact starts at `t = 0`, and the run
//! ends once they have separated (distance >= 2, receding).

use super::force::{Viscoelastic, CONTACT, M_EFF};
use super::integrate::{Dynamics, Integrator, Stepper};
use crate::error::EngineError;
use serde::{Deserialize, Serialize};

/// Constant of the elastic (A = 0) contact duration for the force
/// `F = rho xi^{3/2}` between particles of reduced mass `m_eff`:
///
/// ```text
/// t_c = 2 (2/5) B(2/5, 1/2) (5/4)^{2/5} (m_eff^2 / (rho^2 u))^{1/5} = 3.21807 (m_eff^2 / (rho^2 u))^{1/5}
/// ```
///
/// Derivation: energy conservation `m_eff u^2 / 2 = (2/5) rho xi_max^{5/2}`
/// gives `xi_max = (5 m_eff u^2 / (4 rho))^{2/5}`, and
/// `t_c = 2 (xi_max / u) int_0^1 dx / sqrt(1 - x^{5/2})` with the integral
/// `(2/5) B(2/5, 1/2) = 1.471638`. (The often quoted 2.87 belongs to the
/// Hertz law written with the effective modulus, `F = (4/3) E* sqrt(R) xi^{3/2}`,
/// `t_c = 2.87 (m_eff^2 / (R E*^2 u))^{1/5}`; with `rho = (4/3) E* sqrt(R)` that
/// is `2.87 (16/9)^{1/5} = 3.22` times `(m_eff^2 / (rho^2 u))^{1/5}`, as here.)
/// For m_eff = 1/2: `t_c = 2.43884 rho^{-2/5} u^{-1/5}`, e.g. 0.0613 at
/// rho = 1e4, u = 1.
pub const CONTACT_TIME_CONSTANT: f64 = 3.218_065_459_719_043_5;

/// Elastic contact duration of a head-on impact at normal speed `u` (m_eff = 1/2).
/// Dissipation (A > 0) shortens the contact slightly (the force vanishes
/// before the overlap does), so this is an upper bound used for step control.
pub fn contact_time(rho: f64, u: f64) -> f64 {
    CONTACT_TIME_CONSTANT * (M_EFF * M_EFF / (rho * rho * u)).powf(0.2)
}

/// Largest overlap of an elastic head-on impact at speed `u`:
/// `xi_max = (5 m_eff u^2 / (4 rho))^{2/5}`; dissipation only lowers it.
pub fn max_overlap(rho: f64, u: f64) -> f64 {
    (1.25 * M_EFF * u * u / rho).powf(0.4)
}

/// Schwager-Poeschel coefficients (Schwager & Poeschel, PRE 57, 650 (1998)).
pub const SP_C1: f64 = 1.15344;
pub const SP_C2: f64 = 0.79826;

/// The small-dissipation parameter of the series, `a u^{1/5}` with
/// `a = (3/2) A (rho / m_eff)^{2/5}`.
pub fn dissipation_parameter(rho: f64, a_visc: f64, u: f64) -> f64 {
    1.5 * a_visc * (rho / M_EFF).powf(0.4) * u.powf(0.2)
}

/// Restitution from the Schwager-Poeschel series truncated after the second
/// order, `r = 1 - C1 a u^{1/5} + C2 (a u^{1/5})^2`. Only meaningful while
/// `x = a u^{1/5} << 1`. Against the converged reference the truncation error
/// is measured as `r - r_SP = (0.16 .. 0.20) x^{5/2}` for `2e-3 < x < 3e-2`
/// (a next term in `x^{5/2}`), plus `~5e-6 x` from the six-digit C1 at
/// smaller x (see `tests/viscoelastic_schwager_poschel.rs`). At the literature
/// defaults (rho = 1e4, A = 0.028, u = 1) x = 2.2 and the series is useless.
pub fn schwager_poschel_restitution(rho: f64, a_visc: f64, u: f64) -> f64 {
    let x = dissipation_parameter(rho, a_visc, u);
    1.0 - SP_C1 * x + SP_C2 * x * x
}

/// Outcome of one head-on collision.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeadOnResult {
    /// Measured restitution: receding speed / impact speed.
    pub restitution: f64,
    /// For A = 0: relative kinetic-energy error after separation,
    /// `|E_after - E_before| / E_before` (`None` when A > 0).
    pub energy_error: Option<f64>,
    /// Integration steps until separation.
    pub steps: u64,
    /// Measured contact duration (overlap > 0), interpolated linearly
    /// between steps at the separation.
    pub contact_time: f64,
    /// Largest overlap seen at a step.
    pub max_overlap: f64,
}

struct Pair {
    law: Viscoelastic,
    active: [u32; 2],
    /// Largest overlap seen in any force evaluation (stage states included).
    max_overlap: f64,
}

impl Dynamics<1> for Pair {
    fn active(&self) -> &[u32] {
        &self.active
    }
    fn accelerations(&mut self, x: &[[f64; 1]], v: &[[f64; 1]], acc: &mut [[f64; 1]]) {
        let d = [x[0][0] - x[1][0]];
        let w = [v[0][0] - v[1][0]];
        match self.law.pair(&d, &w) {
            Some(p) => {
                self.max_overlap = self.max_overlap.max(p.overlap);
                acc[0] = p.force; // unit mass
                acc[1] = [-p.force[0]];
            }
            None => {
                acc[0] = [0.0];
                acc[1] = [0.0];
            }
        }
    }
}

/// Runs a head-on collision at impact speed `u` with step `h`.
///
/// Errors with [`EngineError::Unstable`] if the step is so large that the
/// particles pass through each other (overlap beyond twice the elastic maximum,
/// stage states included), leave with more than twice the impact speed, or
/// the state becomes non-finite.
pub fn head_on(
    rho: f64,
    a_visc: f64,
    u: f64,
    h: f64,
    integrator: Integrator,
) -> Result<HeadOnResult, EngineError> {
    let bad = |what: &str| -> Result<HeadOnResult, EngineError> {
        Err(EngineError::InvalidParameters(vec![
            crate::ParamError::new(what, "", "finite and > 0"),
        ]))
    };
    if !(rho.is_finite() && rho > 0.0) {
        return bad("rho");
    }
    if !(a_visc.is_finite() && a_visc >= 0.0) {
        return bad("A");
    }
    if !(u.is_finite() && u > 0.0) {
        return bad("u");
    }
    if !(h.is_finite() && h > 0.0) {
        return bad("h");
    }
    let law = Viscoelastic { rho, a_visc };
    let mut pair = Pair {
        law,
        active: [0, 1],
        max_overlap: 0.0,
    };
    let mut st = Stepper::<1>::new(integrator, vec![[-1.0], [1.0]], vec![[0.5 * u], [-0.5 * u]]);
    let tc = contact_time(rho, u);
    let xi_limit = 2.0 * max_overlap(rho, u);
    // Heavily damped contacts end slowly; allow far more than the elastic duration.
    let max_steps = ((1e4 * tc / h).ceil() as u64).max(1_000_000);
    let e_before = 0.25 * u * u; // 2 * (1/2) (u/2)^2
    let mut steps = 0u64;
    let mut xi_max: f64 = 0.0;
    let mut prev_d = CONTACT;
    loop {
        st.step(&mut pair, h);
        steps += 1;
        let d = st.x[1][0] - st.x[0][0];
        let w = st.v[1][0] - st.v[0][0];
        if !(d.is_finite() && w.is_finite()) {
            return Err(EngineError::Unstable {
                time: steps as f64 * h,
                what: format!("non-finite state in a head-on collision at h = {h:e}"),
                remedy: format!("reduce h below {:.3e} (contact time / 20)", tc / 20.0),
            });
        }
        xi_max = xi_max.max(CONTACT - d);
        if pair.max_overlap > xi_limit {
            return Err(EngineError::Unstable {
                time: steps as f64 * h,
                what: format!(
                    "overlap {:.3e} exceeds twice the elastic maximum {:.3e}: h = {h:e} does not resolve the \
                     contact (duration {tc:.3e})",
                    pair.max_overlap,
                    xi_limit / 2.0
                ),
                remedy: format!("reduce h below {:.3e} (contact time / 20)", tc / 20.0),
            });
        }
        if d >= CONTACT && w > 0.0 {
            let t = steps as f64 * h;
            // Linear interpolation of the separation time within the last step.
            let frac = if d > prev_d {
                (d - CONTACT) / (d - prev_d)
            } else {
                0.0
            };
            let r = w / u;
            let e_after = 0.5 * (st.v[0][0] * st.v[0][0] + st.v[1][0] * st.v[1][0]);
            if r > 2.0 {
                return Err(EngineError::Unstable {
                    time: t,
                    what: format!(
                        "the pair left with {r:.3e} times the impact speed (energy x {:.3e}): h = {h:e} does not \
                         resolve the contact (duration {tc:.3e})",
                        e_after / e_before
                    ),
                    remedy: format!("reduce h below {:.3e} (contact time / 20)", tc / 20.0),
                });
            }
            return Ok(HeadOnResult {
                restitution: r,
                energy_error: (a_visc == 0.0).then(|| (e_after - e_before).abs() / e_before),
                steps,
                contact_time: t - frac.min(1.0) * h,
                max_overlap: xi_max,
            });
        }
        prev_d = d;
        if steps >= max_steps {
            return Err(EngineError::Unstable {
                time: steps as f64 * h,
                what: format!("head-on collision did not end within {max_steps} steps"),
                remedy: "check A (very large damping makes contacts end very slowly)".into(),
            });
        }
    }
}

/// A converged restitution coefficient and an estimate of its error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    pub restitution: f64,
    /// `|r(h_ref) - r(2 h_ref)|`, a conservative bound on the reference's error.
    pub error_estimate: f64,
    /// The reference step.
    pub h: f64,
}

/// Steps per elastic contact of the reference run.
pub const REFERENCE_STEPS_PER_CONTACT: f64 = 65536.0;

/// The converged restitution coefficient: RK4 with `t_c / 65536` (and
/// `t_c / 32768` for the error estimate). Its error is dominated by the step
/// that straddles the end of the contact, where the force has a
/// `xi^{3/2}` (or clamp) kink and RK4 is locally of order `h^{5/2}`; at this
/// step that is below 1e-11 (checked: the estimate is returned).
pub fn converged_restitution(rho: f64, a_visc: f64, u: f64) -> Result<Reference, EngineError> {
    let h = contact_time(rho, u) / REFERENCE_STEPS_PER_CONTACT;
    let fine = head_on(rho, a_visc, u, h, Integrator::Rk4)?;
    let coarse = head_on(rho, a_visc, u, 2.0 * h, Integrator::Rk4)?;
    Ok(Reference {
        restitution: fine.restitution,
        error_estimate: (fine.restitution - coarse.restitution).abs(),
        h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_time_constant_matches_quadrature() {
        // int_0^1 dx / sqrt(1 - x^{5/2}) by the substitution x = 1 - s^2
        // (removes the endpoint singularity), composite Simpson.
        let n = 20000;
        let g = |s: f64| {
            let x: f64 = 1.0 - s * s;
            if s == 0.0 {
                // limit: 2 s / sqrt(1 - x^{5/2}) -> 2 / sqrt(5/2)
                2.0 / 2.5f64.sqrt()
            } else {
                2.0 * s / (1.0 - x.powf(2.5)).sqrt()
            }
        };
        let mut sum = g(0.0) + g(1.0);
        for k in 1..n {
            let s = k as f64 / n as f64;
            sum += if k % 2 == 1 { 4.0 } else { 2.0 } * g(s);
        }
        let integral = sum / (3.0 * n as f64);
        let c = 2.0 * integral * 1.25f64.powf(0.4);
        assert!((c - CONTACT_TIME_CONSTANT).abs() < 1e-8, "{c}");
    }

    #[test]
    fn elastic_collision_duration_and_restitution() {
        let tc = contact_time(1e4, 1.0);
        let r = head_on(1e4, 0.0, 1.0, tc / 2000.0, Integrator::Rk4).unwrap();
        assert!((r.restitution - 1.0).abs() < 1e-9, "{r:?}");
        assert!((r.contact_time - tc).abs() < 2e-3 * tc, "{r:?} vs {tc}");
        assert!((r.max_overlap - max_overlap(1e4, 1.0)).abs() < 1e-6);
    }
}
