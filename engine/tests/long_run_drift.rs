//! Long-run drift (issue 10): an elastic 3D gas at phi = 0.4 (a lattice
//! start melted by elastic collisions, as every dense start) keeps its
//! kinetic energy to 1e-9 relative over 10^8 collisions, and no pair ever
//! overlaps (checked every 10^6 collisions). Energy conservation of elastic
//! hard spheres is exact in exact arithmetic (Alder & Wainwright 1959); in
//! floating point each collision changes the energy by round-off only, so
//! the drift is a random walk of ~1e-16 per collision: ~1e-12 after 10^8.
//!
//! Takes minutes (the engine does a few 10^5 collisions/s at this density),
//! so it is ignored by default:
//! `cargo test --release -p granular-engine --test long_run_drift -- --ignored --nocapture`.
//! The measured result is in docs/extremes.md.

use engine::edmd::Edmd;
use engine::geometry::PeriodicBox;
use engine::laws::Smooth;
use engine::observe::energy::{momentum, translational_temperature};
use engine::output::Silent;
use engine::random::Stream;
use engine::scenes::start::thermal_gas;
use engine::spec::{unit_sphere_volume, Restitution};

#[test]
#[ignore = "10^8 collisions: minutes; run with --ignored"]
fn elastic_spheres_at_phi_0_4_keep_energy_over_1e8_collisions() {
    let (phi, n) = (0.4, 10_000usize);
    let side = (n as f64 * unit_sphere_volume(3) / phi).cbrt();
    let bx = PeriodicBox::<3>::new(side);
    let mut notes = vec![];
    let p = thermal_gas::<3>(&mut Stream::new(7), &bx, n, phi, None, &mut notes).unwrap();
    let mut sim = Edmd::new(bx, p, Smooth::new(Restitution::constant(1.0)), 0.01);
    let e0 = translational_temperature(sim.p.velocities(), n);
    let target = 100_000_000u64;
    let start = std::time::Instant::now();
    let (mut t, mut worst_e, mut min_d) = (0.0, 0.0f64, f64::INFINITY);
    let mut next_check = 0u64;
    while sim.collisions < target {
        t += 0.5;
        sim.run_until(t, target, &Silent).unwrap();
        if sim.collisions >= next_check {
            min_d = min_d.min(sim.min_distance());
            next_check += 1_000_000;
        }
        sim.synchronise(&Silent);
        let e = translational_temperature(sim.p.velocities(), n);
        worst_e = worst_e.max(((e - e0) / e0).abs());
    }
    let secs = start.elapsed().as_secs_f64();
    let p1 = momentum(sim.p.velocities());
    eprintln!(
        "N = {n}, phi = {phi}, L = {side:.3}: {} collisions to t = {t} in {secs:.1} s ({:.3e}/s); \
         worst relative energy error {worst_e:.3e}; smallest distance / contact {min_d:.15}; \
         momentum {p1:?}",
        sim.collisions,
        sim.collisions as f64 / secs
    );
    assert!(worst_e < 1e-9, "relative energy drift {worst_e}");
    assert!(min_d > 1.0 - 1e-9, "overlap: min distance {min_d}");
    for k in 0..3 {
        assert!(p1[k].abs() < 1e-8 * (n as f64).sqrt(), "momentum {p1:?}");
    }
}
