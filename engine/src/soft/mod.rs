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
//!
//! ```
//! use engine::soft::{head_on, run, Integrator, ViscoelasticSpec};
//! use engine::spec::SampleGrid;
//! // A small 2D explosion with the literature parameters (rho = 1e4, A = 0.028, h = 0.005).
//! let spec = ViscoelasticSpec::new(2, 60.0, SampleGrid { t_max: 20.0, t_first: 0.5, samples: 5 });
//! let out = run(&spec, 1, &engine::output::Silent).unwrap();
//! assert_eq!(out.series("Na").unwrap()[0], 4.0);
//! assert!(out.series("E").unwrap()[5] < 2.0); // dissipation
//! // The front stayed two diameters inside L/2 (else the run stops there).
//! assert_eq!(out.stop, engine::output::StopReason::Completed);
//! // A smaller box: the series end at the last sample before the front got there.
//! let small = ViscoelasticSpec { side: 30.0, ..spec };
//! let out = run(&small, 1, &engine::output::Silent).unwrap();
//! assert_eq!(out.stop, engine::output::StopReason::FrontReachedBoundary);
//! assert!(out.time.len() < 6 && out.series("R").unwrap().len() == out.time.len());
//! // A step that cannot resolve a contact is refused before running.
//! let stiff = ViscoelasticSpec { rho: 1e8, h: 0.05, ..spec };
//! assert!(run(&stiff, 1, &engine::output::Silent).unwrap_err().to_string().contains("contact time"));
//! // The head-on collision behind `sweep accuracy`.
//! let r = head_on(1e4, 0.028, 1.0, 0.005, Integrator::Rk4).unwrap().restitution;
//! assert!((r - 0.1905).abs() < 2e-3);
//! ```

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
