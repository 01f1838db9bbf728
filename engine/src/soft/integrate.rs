//! Fixed-step integrators for Newton's equations with position- and
//! velocity-dependent forces: classical RK4 (the reference scheme) and
//! velocity Verlet.
//!
//! Both integrate only the particles a [`Dynamics`] lists as active; every
//! other particle is guaranteed by the dynamics to feel no force and to be at
//! rest, so leaving it untouched is exact. The active list may grow during a
//! force evaluation (a resting particle is hit); a newcomer had zero velocity
//! and zero force in the earlier stages, so it joins with zero increments,
//! which is exact too.
//!
//! ## Velocity Verlet with a velocity-dependent force
//!
//! The damping term `(3/2) A rho sqrt(xi) dxi/dt` needs the velocity at the
//! end of the step, which velocity Verlet only knows after the force is
//! evaluated. Using the half-step velocity `v_{n+1/2}` (as many MD codes do)
//! makes an O(h) error in the force and the scheme only first order. We
//! evaluate the force with the first-order predictor
//! `v* = v_{n+1/2} + (h/2) a_n = v_n + h a_n`, whose O(h^2) error enters the
//! velocity multiplied by h/2, i.e. an O(h^3) local error: the scheme stays
//! second order (measured: `tests/viscoelastic_convergence.rs`), costs one
//! force evaluation per step, and reduces exactly to the symplectic,
//! time-reversible velocity Verlet when A = 0.

use crate::checkpoint::{exactly, Reader, Writer};
use crate::error::EngineError;
use crate::geometry::vector::Vector;
use serde::{Deserialize, Serialize};

/// Which fixed-step scheme integrates the equations of motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Integrator {
    /// Classical fourth-order Runge-Kutta, four force evaluations per step
    /// (manifest value `rk4`, the reference scheme).
    #[serde(rename = "rk4")]
    Rk4,
    /// Velocity Verlet with a predicted velocity in the damping force, one
    /// force evaluation per step, second order (manifest value `verlet`).
    #[serde(rename = "verlet", alias = "velocity_verlet")]
    VelocityVerlet,
}

impl Integrator {
    /// Force evaluations per step.
    pub fn evaluations_per_step(&self) -> usize {
        match self {
            Integrator::Rk4 => 4,
            Integrator::VelocityVerlet => 1,
        }
    }

    /// Global order of accuracy for smooth forces.
    pub fn order(&self) -> u32 {
        match self {
            Integrator::Rk4 => 4,
            Integrator::VelocityVerlet => 2,
        }
    }

    /// The manifest / command-line name.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::VelocityVerlet => "verlet",
        }
    }
}

impl std::fmt::Display for Integrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Integrator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rk4" => Ok(Integrator::Rk4),
            "verlet" | "velocity_verlet" | "velocity-verlet" | "vv" => {
                Ok(Integrator::VelocityVerlet)
            }
            other => Err(format!(
                "unknown integrator {other:?}: expected \"rk4\" or \"verlet\""
            )),
        }
    }
}

/// What the integrators need from a system of particles.
pub trait Dynamics<const D: usize> {
    /// Indices of the particles whose state may change. May grow (by
    /// appending) during [`Dynamics::accelerations`], never shrink within a step.
    fn active(&self) -> &[u32];

    /// Writes the acceleration of every active particle at state `(x, v)` into
    /// `acc`; entries of inactive particles must be left at zero. May append
    /// newly reached particles to the active list (their `acc` entry zero).
    fn accelerations(&mut self, x: &[Vector<D>], v: &[Vector<D>], acc: &mut [Vector<D>]);
}

/// Positions, velocities and scratch space of a fixed-step integration.
#[derive(Clone, Debug)]
pub struct Stepper<const D: usize> {
    pub scheme: Integrator,
    /// Positions (not wrapped into the box; the dynamics applies minimum images).
    pub x: Vec<Vector<D>>,
    pub v: Vec<Vector<D>>,
    /// Acceleration at the current state (velocity Verlet keeps it between steps).
    pub acc: Vec<Vector<D>>,
    x0: Vec<Vector<D>>,
    v0: Vec<Vector<D>>,
    sx: Vec<Vector<D>>,
    sv: Vec<Vector<D>>,
    primed: bool,
}

impl<const D: usize> Stepper<D> {
    pub fn new(scheme: Integrator, x: Vec<Vector<D>>, v: Vec<Vector<D>>) -> Self {
        let n = x.len();
        assert_eq!(n, v.len());
        let z = vec![[0.0; D]; n];
        let (x0, v0, sx, sv) = match scheme {
            Integrator::Rk4 => (z.clone(), z.clone(), z.clone(), z.clone()),
            // Verlet keeps the predictor in v0 only.
            Integrator::VelocityVerlet => (vec![], z.clone(), vec![], vec![]),
        };
        Self {
            scheme,
            x,
            v,
            acc: z,
            x0,
            v0,
            sx,
            sv,
            primed: false,
        }
    }

    /// Appends the state carried between steps (positions, velocities and,
    /// for velocity Verlet, the accelerations) to a checkpoint. The other
    /// arrays are scratch, written within a step before they are read.
    pub(crate) fn save(&self, w: &mut Writer) {
        w.vectors(&self.x);
        w.vectors(&self.v);
        w.vectors(&self.acc);
        w.bool(self.primed);
    }

    /// The stepper [`Stepper::save`] wrote, for `n` particles.
    pub(crate) fn restore(
        scheme: Integrator,
        r: &mut Reader,
        n: usize,
    ) -> Result<Self, EngineError> {
        let x = exactly(r.vectors()?, n, "positions")?;
        let v = exactly(r.vectors()?, n, "velocities")?;
        let acc = exactly(r.vectors()?, n, "accelerations")?;
        let mut s = Self::new(scheme, x, v);
        s.acc = acc;
        s.primed = r.bool()?;
        Ok(s)
    }

    /// Advances the state by `h`.
    pub fn step(&mut self, dynamics: &mut impl Dynamics<D>, h: f64) {
        match self.scheme {
            Integrator::Rk4 => self.rk4(dynamics, h),
            Integrator::VelocityVerlet => self.verlet(dynamics, h),
        }
    }

    fn rk4(&mut self, dy: &mut impl Dynamics<D>, h: f64) {
        const C: [f64; 3] = [0.5, 0.5, 1.0];
        const W: [f64; 4] = [1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0];
        let mut known = 0;
        for s in 0..4 {
            // Register particles that joined (or, at s = 0, all of them).
            {
                let list = dy.active();
                for &i in &list[known..] {
                    let i = i as usize;
                    self.x0[i] = self.x[i];
                    self.v0[i] = self.v[i];
                    self.sx[i] = [0.0; D];
                    self.sv[i] = [0.0; D];
                }
                known = list.len();
            }
            dy.accelerations(&self.x, &self.v, &mut self.acc);
            let list = dy.active();
            for &i in &list[known..] {
                let i = i as usize;
                self.x0[i] = self.x[i];
                self.v0[i] = self.v[i];
                self.sx[i] = [0.0; D];
                self.sv[i] = [0.0; D];
            }
            known = list.len();
            for &i in list {
                let i = i as usize;
                let (x, v, a) = (&mut self.x[i], &mut self.v[i], &self.acc[i]);
                let (sx, sv) = (&mut self.sx[i], &mut self.sv[i]);
                let (x0, v0) = (&self.x0[i], &self.v0[i]);
                for k in 0..D {
                    sx[k] += W[s] * v[k];
                    sv[k] += W[s] * a[k];
                }
                if s < 3 {
                    let c = C[s] * h;
                    for k in 0..D {
                        x[k] = x0[k] + c * v[k];
                        v[k] = v0[k] + c * a[k];
                    }
                } else {
                    for k in 0..D {
                        x[k] = x0[k] + h * sx[k];
                        v[k] = v0[k] + h * sv[k];
                    }
                }
            }
        }
    }

    fn verlet(&mut self, dy: &mut impl Dynamics<D>, h: f64) {
        if !self.primed {
            // a_0 = a(x_0, v_0).
            dy.accelerations(&self.x, &self.v, &mut self.acc);
            self.primed = true;
        }
        let hh = 0.5 * h;
        for &i in dy.active() {
            let i = i as usize;
            let (x, v, a, vp) = (
                &mut self.x[i],
                &mut self.v[i],
                &self.acc[i],
                &mut self.v0[i],
            );
            for k in 0..D {
                v[k] += hh * a[k]; // v_{n+1/2}
                x[k] += h * v[k]; // x_{n+1}
                vp[k] = v[k] + hh * a[k]; // predictor v* = v_n + h a_n
            }
        }
        // Particles that join during the evaluation have v = v* = 0.
        dy.accelerations(&self.x, &self.v0, &mut self.acc);
        for &i in dy.active() {
            let i = i as usize;
            let (v, a) = (&mut self.v[i], &self.acc[i]);
            for k in 0..D {
                v[k] += hh * a[k];
            }
        }
    }
}
