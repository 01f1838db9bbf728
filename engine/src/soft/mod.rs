//! Force-based (soft-particle) molecular dynamics of viscoelastic spheres
//! (physics.md section 6).
//!
//! Unlike the event-driven engine, particles here overlap during a contact
//! and feel the Brilliantov et al. (1996) force, integrated with a fixed step:
//! * [`force`]: the contact law, never attractive;
//! * [`integrate`]: RK4 (reference) and velocity Verlet on the particles a
//!   [`integrate::Dynamics`] lists as active;
//! * [`neighbours`]: a Verlet neighbour list built on the shared cell grid;
//! * [`spec`]: the parameters of the `viscoelastic_explosion` scene, with the
//!   stiffness check that refuses a step too large to resolve a contact;
//! * [`scene`]: the explosion run itself ([`run`]);
//! * [`headon`]: the two-particle collision behind `sweep accuracy`, the
//!   Schwager-Poeschel series and a converged reference.
//!
//! Units: mass 1, radius 1 (contact at centre distance 2), time as implied by
//! the stiffness rho.

pub mod force;
pub mod headon;
pub mod integrate;
pub mod neighbours;
pub mod scene;
pub mod spec;

pub use headon::{
    contact_time, converged_restitution, head_on, schwager_poschel_restitution, HeadOnResult,
    Reference,
};
pub use integrate::Integrator;
pub use scene::run;
pub use spec::ViscoelasticSpec;
