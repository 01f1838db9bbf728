//! Initial configurations shared by the hard-sphere scenes: positions by
//! random insertion, or at high density a lattice given elastic collisions,
//! which melt it below the elastic fluid's limit (the realization's notes
//! say which, and whether it then collides at the fluid's rate).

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
use crate::spec::{unit_sphere_volume, Restitution};
use crate::theory;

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
    // In two halves (the same events as one run: `run_until` stops between
    // events), so that the second half's collision rate can be compared
    // with the fluid's.
    let target = lattice_melting_collisions(n);
    let half = target / 2;
    let mut t = 1.0;
    let mut t_half = 0.0;
    for goal in [half, target] {
        while sim.collisions < goal {
            sim.run_until(t, goal, &Silent)?;
            t *= 2.0;
        }
        if goal == half {
            t_half = sim.time();
        }
    }
    let rate = 2.0 * (target - half) as f64 / n as f64 / (sim.time() - t_half);
    let density = n as f64 / bx.side.powi(D as i32);
    let enskog = theory::collision_frequency(D, density, density * unit_sphere_volume(D), 1.0);
    let ratio = rate / enskog;
    sim.synchronise(&Silent);
    let why = if phi > insertion_limit(D) {
        format!(
            "phi = {phi} is above the random-insertion limit {} in {D}D",
            insertion_limit(D)
        )
    } else {
        format!("random insertion failed at phi = {phi} in this small box")
    };
    // A start that has not become the fluid collides at another rate than
    // Enskog's (found by a review: 1.15-1.27x at phi = 0.48 in 3D over the
    // first mean free time, just below the freezing point), while the
    // recorded initial collision time is the fluid's. Said without the
    // ratio, which differs from seed to seed (a point's notes are its
    // realizations', once each, counted where only some gave them).
    let off = (ratio - 1.0).abs() > 0.05;
    let caveat = if off {
        "; over the second half of those collisions its rate was more than 5 % off the fluid's \
         Enskog rate, so initial_collision_time (Enskog's) is not this start's mean free time"
    } else {
        ""
    };
    let given = format!(
        "then given {EQUILIBRATION_COLLISIONS_PER_PARTICLE} elastic collisions per particle"
    );
    let how = if phi > fluid_limit(D) {
        let (phase, particle) = beyond_fluid_limit(D);
        format!(
            "{given}, which do not melt it: phi is above the {D}D hard-{particle} fluid's limit {} \
             (the elastic equilibrium there is {phase}), so the gas starts partly ordered{caveat}",
            fluid_limit(D),
        )
    } else if off {
        format!("{given}, after which it is not yet an equilibrium fluid{caveat}")
    } else {
        format!("melted by {EQUILIBRATION_COLLISIONS_PER_PARTICLE} elastic collisions per particle")
    };
    notes.push(format!(
        "{why}: started from a lattice (FCC in 3D, staggered rows in 2D) with random vacancies, {how}"
    ));
    Ok(sim.positions_now())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::unit_sphere_volume;

    /// The note of a lattice start of unit spheres at `phi` in a box of
    /// side `side`.
    fn note<const D: usize>(side: f64, phi: f64) -> String {
        let bx = PeriodicBox::<D>::new(side);
        let n = (phi * side.powi(D as i32) / unit_sphere_volume(D)).round() as usize;
        let mut notes = vec![];
        positions::<D>(&mut Stream::new(1), &bx, n, phi, &mut notes).unwrap();
        notes.join("; ")
    }

    /// A lattice start says whether it melted: above the elastic fluid's
    /// limit (0.494 spheres, 0.700 disks) it does not, and its rate is far
    /// from the fluid's (found by a user audit: phi = 0.6 in 3D was said to
    /// have melted); below, at phi = 0.5 in 2D, it melts and collides at
    /// the fluid's Enskog rate.
    #[test]
    fn a_lattice_start_says_whether_it_melted() {
        let dense = note::<2>(30.0, 0.75);
        assert!(
            dense.contains("which do not melt it") && dense.contains("more than 5 % off"),
            "{dense}"
        );
        let spheres = note::<3>(12.0, 0.55);
        assert!(spheres.contains("limit 0.494"), "{spheres}");
        let fluid = note::<2>(30.0, 0.5);
        assert!(
            fluid.contains("melted by 20 elastic collisions") && !fluid.contains("5 % off"),
            "{fluid}"
        );
    }
}
