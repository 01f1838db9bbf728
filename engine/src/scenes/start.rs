//! Initial configurations shared by the hard-sphere scenes: positions by
//! random insertion, or at high density a lattice melted by elastic
//! collisions (said in the realization's notes).

use crate::edmd::Edmd;
use crate::error::EngineError;
use crate::geometry::vector::Vector;
use crate::geometry::PeriodicBox;
use crate::init::{
    beyond_fluid_limit, fluid_limit, insertion_limit, lattice_positions, random_positions,
    thermal_spins, thermal_velocities,
};
use crate::laws::Smooth;
use crate::output::Silent;
use crate::particles::{spin_components, Particles};
use crate::random::Stream;
use crate::spec::Restitution;

/// Elastic collisions per particle used to melt a lattice start.
pub const EQUILIBRATION_COLLISIONS_PER_PARTICLE: u64 = 20;

/// Elastic collisions a lattice start of `n` particles is melted by (what
/// `sweep check` prices for points above the insertion limit).
pub fn lattice_melting_collisions(n: usize) -> u64 {
    EQUILIBRATION_COLLISIONS_PER_PARTICLE * n as u64 / 2
}

/// A thermal gas of `n` unit spheres at volume fraction `phi`: positions as
/// [`positions`], Gaussian velocities at T = 1 and, with `spin = Some((q, K0))`,
/// Gaussian angular velocities at rotational temperature K0.
pub fn thermal_gas<const D: usize>(
    rng: &mut Stream,
    bx: &PeriodicBox<D>,
    n: usize,
    phi: f64,
    spin: Option<(f64, f64)>,
    notes: &mut Vec<String>,
) -> Result<Particles<D>, EngineError> {
    let pos = positions::<D>(rng, bx, n, phi, notes)?;
    let vel = thermal_velocities::<D>(rng, n, 1.0);
    let spin = match spin {
        Some((q, k0)) => thermal_spins(rng, n, spin_components(D), q, k0),
        None => vec![],
    };
    Ok(Particles::new(pos, vel, spin))
}

/// Non-overlapping positions for `n` unit spheres at volume fraction `phi`.
pub fn positions<const D: usize>(
    rng: &mut Stream,
    bx: &PeriodicBox<D>,
    n: usize,
    phi: f64,
    notes: &mut Vec<String>,
) -> Result<Vec<Vector<D>>, EngineError> {
    if phi <= insertion_limit(D) {
        // A small box can defeat random insertion below the limit: the
        // lattice start is then tried too.
        if let Ok(pos) = random_positions(rng, bx, n) {
            return Ok(pos);
        }
    }
    let pos = lattice_positions(rng, bx, n)?;
    let vel = thermal_velocities::<D>(rng, n, 1.0);
    let p = Particles::new(pos, vel, vec![]);
    let mut sim = Edmd::new(*bx, p, Smooth::new(Restitution::constant(1.0)), 1.0);
    let target = lattice_melting_collisions(n);
    let mut t = 1.0;
    while sim.collisions < target {
        sim.run_until(t, target, &Silent)?;
        t *= 2.0;
    }
    sim.synchronise(&Silent);
    let why = if phi > insertion_limit(D) {
        format!(
            "phi = {phi} is above the random-insertion limit {} in {D}D",
            insertion_limit(D)
        )
    } else {
        format!("random insertion failed at phi = {phi} in this small box")
    };
    let how = if phi > fluid_limit(D) {
        let (phase, particle) = beyond_fluid_limit(D);
        format!(
            "then given {EQUILIBRATION_COLLISIONS_PER_PARTICLE} elastic collisions per particle, \
             which do not melt it: phi is above the {D}D hard-{particle} fluid's limit {} (the \
             elastic equilibrium there is {phase}), so the gas starts partly ordered",
            fluid_limit(D),
        )
    } else {
        format!("melted by {EQUILIBRATION_COLLISIONS_PER_PARTICLE} elastic collisions per particle")
    };
    notes.push(format!(
        "{why}: started from a lattice (FCC in 3D, staggered rows in 2D) with random vacancies, {how}"
    ));
    Ok(sim.positions_now())
}
