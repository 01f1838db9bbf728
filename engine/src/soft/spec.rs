//! Parameters of the `viscoelastic_explosion` scene and their validation,
//! including the stiffness check that refuses, before running, a step too
//! large to resolve the fastest expected contact.

use super::force::{CONTACT, M_EFF, RADIUS};
use super::headon::{contact_time, max_overlap};
pub use super::integrate::Integrator;
use crate::error::ParamError;
use crate::spec::SampleGrid;
use serde::{Deserialize, Serialize};

/// Fewest integration steps per contact the run accepts (`h <= t_c / 10`).
///
/// Measured with the head-on collision at rho = 1e4, u = 1
/// (`sweep accuracy`, README fragment): at 10 steps per contact the error of
/// the restitution coefficient is about 1e-3 for both schemes (1.3e-3 RK4,
/// 4e-3 Verlet with A = 0.028; 2e-4 and 9e-4 for A = 0), while below about 8
/// steps Verlet collapses (at 5 steps r = 0.47 instead of 0.19). The
/// literature default h = 0.005 at rho = 1e4, v0 = 1 gives 12.3 steps and is
/// accepted; a run is told its steps per contact in `Realization::notes`.
/// 20-50 steps would be the choice for percent-level trajectory accuracy of
/// single contacts; 10 is the line between "inaccurate" and "meaningless".
pub const MIN_STEPS_PER_CONTACT: f64 = 10.0;

/// Largest `h * gamma_max` accepted, with `gamma_max = 3 A rho sqrt(xi_max)`
/// the largest damping rate of the overlap equation
/// `xi'' = -(rho / m_eff)(xi^{3/2} + (3/2) A sqrt(xi) xi')` at the elastic
/// maximum overlap. Binding when the dissipation parameter `a u^{1/5}` is
/// large (overdamped contacts, e.g. rho = 1e8 with A = 0.028). Measured
/// with head-on collisions (rho = 1e8, A = 0.028 and rho = 1e4, A = 1, u = 1):
/// velocity Verlet becomes unstable between h gamma_max = 4.6 and 5.9, RK4
/// between 5.9 and 9.2 (the real overlap, and so the real rate, stays below
/// the elastic estimate); 2 keeps a margin of more than 2.
pub const MAX_STEP_TIMES_DAMPING_RATE: f64 = 2.0;

/// Largest elastic overlap (in radii) at impact speed v0 accepted before
/// running. The Hertz law is a small-deformation law; and with this bound a
/// legitimate contact (even head-on at 2 v0, overlap 2^{4/5} = 1.74 times
/// larger) stays below the runtime blow-up threshold [`OVERLAP_LIMIT`].
pub const MAX_EXPECTED_OVERLAP: f64 = 0.1 * RADIUS;

/// Runtime threshold: an overlap beyond 0.2 radii means the integration has
/// failed (particles are passing through each other). Twice the largest
/// overlap validation lets a v0 impact reach, above the 1.74x of a 2 v0 impact.
pub const OVERLAP_LIMIT: f64 = 0.2 * RADIUS;

/// Largest random sequential insertion density accepted (jamming of random
/// sequential adsorption is 0.547 in 2D, 0.38 in 3D).
pub fn insertion_limit(dim: usize) -> f64 {
    if dim == 2 {
        0.5
    } else {
        0.3
    }
}

/// Volume of a unit-radius sphere (disk) in D dimensions.
pub fn particle_volume(dim: usize) -> f64 {
    if dim == 2 {
        std::f64::consts::PI * RADIUS * RADIUS
    } else {
        4.0 / 3.0 * std::f64::consts::PI * RADIUS.powi(3)
    }
}

/// The viscoelastic explosion: unit-radius, unit-mass particles at rest at
/// volume fraction `phi`, an isotropic impulse at the box centre
/// (physics.md sections 5, 6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViscoelasticSpec {
    /// Dimension: 2 (disks, the thesis case) or 3 (spheres).
    pub dim: usize,
    /// Box side L in particle radii (periodic box), L >= 8.
    pub side: f64,
    /// Volume fraction `N pi R^2 / L^2` (2D) or `N (4/3) pi R^3 / L^3` (3D),
    /// 0 < phi <= 0.5 (2D) / 0.3 (3D). Default 0.2.
    pub phi: f64,
    /// Speed of the impulse particles, > 0. Default 1.
    pub v0: f64,
    /// Elastic constant rho > 0 of `F = rho xi^{3/2} + ...`. Default 1e4.
    pub rho: f64,
    /// Dissipative constant A >= 0 (manifest key `A`; a time). Default 0.028.
    pub a_visc: f64,
    /// Integration step h > 0, at most the contact time of a v0 impact / 10.
    /// Default 0.005.
    pub h: f64,
    /// Integrator (manifest key `integrator`: `rk4` or `verlet`). Default rk4.
    pub integrator: Integrator,
    /// Sample times of R, Na, E, Pr.
    pub grid: SampleGrid,
    /// Configuration snapshots (positions, activity) kept at log-spaced
    /// sample times, 0..=64 (as the hard-sphere explosion). Default 0.
    pub snapshots: usize,
}

impl ViscoelasticSpec {
    /// The literature defaults (physics.md section 6) in a box of side `side`.
    pub fn new(dim: usize, side: f64, grid: SampleGrid) -> Self {
        Self {
            dim,
            side,
            phi: 0.2,
            v0: 1.0,
            rho: 1e4,
            a_visc: 0.028,
            h: 0.005,
            integrator: Integrator::Rk4,
            grid,
            snapshots: 0,
        }
    }

    /// Work of one realization in particle steps, for cost estimates: the
    /// steps times the particles that can be set moving (those within the
    /// front's reach by t_max, [`Self::front_reach`]: early on the front
    /// outruns v0; particles at rest cost nothing per step), plus the set-up (random insertion, first
    /// neighbour list), measured at about 30 particle steps per particle.
    /// Measured against it (this project's machine): 2D N = 229 to t = 20,
    /// 0.012 s (estimate 0.016 s at 2e7 steps/s); 2D N = 572 958 to t = 20,
    /// 0.71 s (0.87 s); 3D N = 3056 to t = 500, all but 500 moving, 9.8 s
    /// (15 s). Without the bound (N particle steps per step) `sweep check` said
    /// 38 min of CPU for the 0.71 s run.
    pub fn expected_particle_steps(&self) -> f64 {
        const SETUP_STEPS_PER_PARTICLE: f64 = 30.0;
        let n = self.n_particles() as f64;
        let density = self.number_density();
        let reach = self.front_reach();
        let ball = particle_volume(self.dim) * reach.powi(self.dim as i32);
        let moving = n.min(self.n_impulse() as f64 + density * ball);
        (self.grid.t_max / self.h) * moving + SETUP_STEPS_PER_PARTICLE * n
    }

    /// How far from the impulse point (box centre) an active particle may
    /// be before the disturbance counts as having reached the periodic
    /// boundary: two diameters inside L/2. The run stops at the first step
    /// state with an active particle beyond it
    /// ([`crate::output::StopReason::FrontReachedBoundary`]), as the hard
    /// explosion stops at [`crate::spec::ExplosionSpec::boundary_distance`].
    pub fn boundary_distance(&self) -> f64 {
        0.5 * self.side - 2.0 * CONTACT
    }

    /// [`crate::spec::explosion_front_reach`] at t_max (diameter `CONTACT`
    /// = 2 radii).
    pub fn front_reach(&self) -> f64 {
        crate::spec::explosion_front_reach(self.v0, self.grid.t_max, CONTACT)
    }

    /// Number density N / L^D (per radius^D), impulse particles included.
    pub fn number_density(&self) -> f64 {
        self.n_particles() as f64 / self.side.powi(self.dim as i32)
    }

    /// The initial mean collision time the run records: the mean free time
    /// of an impulse particle moving at v0 through the resting gas,
    /// `1 / (n v0 s)` with the cross-section s of particles of diameter
    /// d = 2 radii (contact at centre distance d): s = 2d = 4 in 2D,
    /// pi d^2 = 4 pi in 3D. The start is the hard explosion's (gas at rest,
    /// the impulse particles at 1.5 radii = 0.75 diameters from the centre
    /// moving at v0 along the axes), so this is the same kinetic-theory
    /// quantity ([`crate::theory::impulse_mean_free_time`]) in radii / v0.
    pub fn initial_collision_time(&self) -> f64 {
        crate::theory::impulse_mean_free_time(self.dim, self.number_density(), self.v0, CONTACT)
    }

    /// Number of impulse particles (2D: 4, 3D: 6).
    pub fn n_impulse(&self) -> usize {
        2 * self.dim
    }

    /// N = round(phi L^D / v_D), impulse particles included.
    pub fn n_particles(&self) -> usize {
        (self.phi * self.side.powi(self.dim as i32) / particle_volume(self.dim)).round() as usize
    }

    /// Duration of the fastest expected contact: an elastic head-on impact at
    /// normal speed v0 (a moving particle hitting one at rest; collisions
    /// only slow particles down, and even a 2 v0 impact is only
    /// 2^{1/5} = 1.15 times shorter, covered by the margin of
    /// [`MIN_STEPS_PER_CONTACT`]).
    pub fn contact_time(&self) -> f64 {
        contact_time(self.rho, self.v0)
    }

    /// Largest step accepted: `min(t_c / 10, 1 / gamma_max)`.
    pub fn max_step(&self) -> f64 {
        let by_contact = self.contact_time() / MIN_STEPS_PER_CONTACT;
        let gamma = self.damping_rate();
        if gamma > 0.0 {
            by_contact.min(MAX_STEP_TIMES_DAMPING_RATE / gamma)
        } else {
            by_contact
        }
    }

    /// Largest damping rate of a v0 contact, `3 A rho sqrt(xi_max) = (3/2) A rho sqrt(xi_max) / m_eff`.
    pub fn damping_rate(&self) -> f64 {
        1.5 * self.a_visc * self.rho * max_overlap(self.rho, self.v0).sqrt() / M_EFF
    }

    /// Every problem with the parameters, each naming its manifest key.
    pub fn validate(&self) -> Vec<ParamError> {
        let mut errs = vec![];
        // A bad dim hides only phi (whose bound depends on it), not L or
        // the material parameters.
        let dim_ok = self.dim == 2 || self.dim == 3;
        if !dim_ok {
            errs.push(ParamError::new(
                "dim",
                self.dim,
                "dim = 2 (disks) or 3 (spheres)",
            ));
        }
        if !(self.side.is_finite() && self.side >= 8.0) {
            errs.push(ParamError::new(
                "L",
                self.side,
                "L >= 8 particle radii (finite): room for the impulse particles and three neighbour cells",
            ));
        }
        // Without a dimension, phi is held to the loosest bound (disks').
        let phi_dim = if dim_ok { self.dim } else { 2 };
        let lim = insertion_limit(phi_dim);
        if !(self.phi.is_finite() && self.phi > 0.0 && self.phi <= lim) {
            errs.push(ParamError::new(
                "phi",
                self.phi,
                format!(
                    "0 < phi <= {lim} (random insertion of the particles at rest in {phi_dim}D{})",
                    if dim_ok {
                        String::new()
                    } else {
                        format!("; {} in 3D", insertion_limit(3))
                    }
                ),
            ));
        } else if dim_ok && self.side.is_finite() && self.side >= 8.0 {
            let n = self.n_particles();
            if n < self.n_impulse() + 1 {
                errs.push(ParamError::new(
                    "phi",
                    self.phi,
                    format!(
                        "phi L^D / v_D >= {} so the box holds the {} impulse particles and one at rest (L = {})",
                        self.n_impulse() + 1,
                        self.n_impulse(),
                        self.side
                    ),
                ));
            } else if n > 50_000_000 {
                errs.push(ParamError::new(
                    "L",
                    self.side,
                    format!("at most 5e7 particles (phi = {} gives {n})", self.phi),
                ));
            }
        }
        let mut physical = true;
        if !(self.v0.is_finite() && self.v0 > 0.0) {
            errs.push(ParamError::new("v0", self.v0, "v0 > 0 (finite)"));
            physical = false;
        }
        if !(self.rho.is_finite() && self.rho > 0.0) {
            errs.push(ParamError::new("rho", self.rho, "rho > 0 (finite)"));
            physical = false;
        }
        if !(self.a_visc.is_finite() && self.a_visc >= 0.0) {
            errs.push(ParamError::new(
                "A",
                self.a_visc,
                "A >= 0 (finite; 0 is elastic)",
            ));
            physical = false;
        }
        if !(self.h.is_finite() && self.h > 0.0) {
            errs.push(ParamError::new("h", self.h, "h > 0 (finite)"));
            physical = false;
        }
        if physical {
            let xi = max_overlap(self.rho, self.v0);
            if xi > MAX_EXPECTED_OVERLAP {
                let rho_min = 1.25 * M_EFF * self.v0 * self.v0 / MAX_EXPECTED_OVERLAP.powf(2.5);
                errs.push(ParamError::new(
                    "rho",
                    self.rho,
                    format!(
                        "rho >= {rho_min:.4e}: an impact at v0 = {} would overlap by {xi:.3} radii, beyond the \
                         {MAX_EXPECTED_OVERLAP} the small-deformation (Hertz) law allows",
                        self.v0
                    ),
                ));
            }
            let tc = self.contact_time();
            let safe = self.max_step();
            if self.h > safe {
                let gamma = self.damping_rate();
                let steps = tc / self.h;
                // Only the conditions h breaks are said as broken (an audit read
                // a damping clause that held, 0.751 <= 2, as a second violation).
                let too_few = steps < MIN_STEPS_PER_CONTACT;
                let too_damped = gamma > 0.0 && self.h * gamma > MAX_STEP_TIMES_DAMPING_RATE;
                let mut why = format!(
                    "h resolves the fastest expected contact (impact speed v0 = {}, rho = {:e}, \
                     contact time t_c = {tc:.4e}) with {steps:.3} steps",
                    self.v0, self.rho
                );
                if too_few || !too_damped {
                    why += &format!(" (at least {MIN_STEPS_PER_CONTACT} needed)");
                }
                if too_damped || !too_few {
                    why += &format!(
                        "{} h times the largest damping rate {gamma:.4e} is {:.3} (at most \
                         {MAX_STEP_TIMES_DAMPING_RATE} for an explicit scheme)",
                        if too_few { " and" } else { ", but" },
                        self.h * gamma
                    );
                }
                errs.push(ParamError::new(
                    "h",
                    self.h,
                    format!(
                        "h <= {safe:.3e} (a safe step): {why}; use h = {:.1e} or smaller",
                        round_down(safe)
                    ),
                ));
            }
        }
        crate::spec::check_snapshots(self.snapshots, &mut errs);
        self.grid.validate(&mut errs);
        errs
    }
}

/// `x` rounded down to two significant digits (a step users can type).
fn round_down(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor() - 1.0);
    (x / p).floor() * p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> ViscoelasticSpec {
        ViscoelasticSpec::new(
            2,
            40.0,
            SampleGrid {
                t_max: 10.0,
                t_first: 0.1,
                samples: 10,
            },
        )
    }

    /// The cost estimate counts only the particles the blast can have
    /// reached: in a large box and a short run far fewer than N per step
    /// (found: `sweep check` gave 38 min for a run of 0.7 s); once v0 t_max
    /// spans the box, all N.
    #[test]
    fn expected_work_counts_the_particles_the_blast_can_reach() {
        let mut s = spec();
        s.side = 3000.0;
        s.grid.t_max = 20.0;
        let (n, steps) = (s.n_particles() as f64, 20.0 / s.h);
        let w = s.expected_particle_steps();
        assert!(w < 0.01 * steps * n, "{w} vs {}", steps * n);
        // The impulse particles and the set-up at least.
        assert!(w >= steps * s.n_impulse() as f64 + 30.0 * n);
        let mut s = spec();
        s.grid.t_max = 1000.0;
        let n = s.n_particles() as f64;
        assert_eq!(s.expected_particle_steps(), 1000.0 / s.h * n + 30.0 * n);
    }

    #[test]
    fn literature_defaults_are_accepted() {
        let s = spec();
        assert!(s.validate().is_empty(), "{:?}", s.validate());
        assert_eq!(
            s.n_particles(),
            (0.2 * 1600.0 / std::f64::consts::PI).round() as usize
        );
        assert!(s.contact_time() / s.h > 12.0);
    }

    #[test]
    fn stiff_step_names_h_contact_time_and_safe_step() {
        // Elastic: the contact time binds (t_c / 10 = 1.539e-4).
        let s = ViscoelasticSpec {
            rho: 1e8,
            h: 0.05,
            a_visc: 0.0,
            ..spec()
        };
        let e = s.validate();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].field, "h");
        let msg = e[0].to_string();
        assert!(msg.starts_with("h = 0.05 is out of range"), "{msg}");
        assert!(msg.contains("contact time t_c = 1.5388e-3"), "{msg}");
        assert!(msg.contains("with 0.031 steps"), "{msg}");
        assert!(msg.contains("use h = 1.5e-4"), "{msg}");
        // With the literature A = 0.028 the contact is overdamped and the damping rate binds.
        let msg = ViscoelasticSpec {
            rho: 1e8,
            h: 0.05,
            ..spec()
        }
        .validate()[0]
            .to_string();
        assert!(
            msg.contains("contact time t_c = 1.5388e-3") && msg.contains("use h = 1.0e-5"),
            "{msg}"
        );
        // Only the broken condition is said: the steps at h = 0.0062 (9.88
        // per contact; its damping, 0.751, is within 2), the damping at
        // h = 5e-5 and rho = 1e8 (31 steps).
        let steps = ViscoelasticSpec {
            h: 0.0062,
            ..spec()
        }
        .validate()[0]
            .to_string();
        assert!(
            steps.contains("with 9.881 steps (at least 10 needed); use h")
                && !steps.contains("damping"),
            "{steps}"
        );
        let damped = ViscoelasticSpec {
            rho: 1e8,
            h: 5e-5,
            ..spec()
        }
        .validate()[0]
            .to_string();
        assert!(
            damped.contains("steps, but h times the largest damping rate")
                && !damped.contains("needed"),
            "{damped}"
        );
    }

    #[test]
    fn too_soft_and_overdamped_are_refused() {
        let e = ViscoelasticSpec {
            rho: 10.0,
            h: 0.001,
            ..spec()
        }
        .validate();
        assert!(e.iter().any(|e| e.field == "rho"), "{e:?}");
        let e = ViscoelasticSpec {
            a_visc: 2.0,
            ..spec()
        }
        .validate();
        assert!(
            e.iter()
                .any(|e| e.field == "h" && e.to_string().contains("damping rate")),
            "{e:?}"
        );
    }
}
