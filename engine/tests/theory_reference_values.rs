//! The kinetic-theory formulas in `engine::theory` are the reference the
//! physics tests (haff_law, enskog_collision_frequency, huthmann_zippelius)
//! compare simulations against, so a mistake there would move the
//! simulation's target with it. Here they are checked against numbers
//! worked out by hand from the published formulas (physics.md section 8;
//! the Enskog collision frequency, which that section does not give, as
//! omega = 2 n g2 sqrt(pi T) in 2D and 4 n g2 sqrt(pi T) in 3D for unit
//! diameter, e.g. Brilliantov & Poeschel, Kinetic Theory of Granular Gases,
//! 2004), away from the limits (phi = 0, r = 1) where a wrong coefficient vanishes.

use engine::theory;
use std::f64::consts::PI;

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-12 * want.abs(),
        "{what}: {got} vs {want}"
    );
}

#[test]
fn enskog_contact_values_at_phi_0_3() {
    // Henderson (1975), 2D: (1 - 7 phi/16) / (1 - phi)^2 = 0.86875 / 0.49.
    close("g2 2D", theory::g2(2, 0.3), 0.86875 / 0.49);
    // Carnahan & Starling (1969), 3D: (2 - phi) / (2 (1 - phi)^3) = 1.7 / 0.686.
    close("g2 3D", theory::g2(3, 0.3), 1.7 / 0.686);
}

#[test]
fn sonine_coefficient_of_van_noije_and_ernst() {
    // van Noije & Ernst, Granular Matter 1, 57 (1998):
    // a2 = 16 (1-r)(1-2r^2) / (9 + 24D + 8rD - 41r + 30(1-r) r^2).
    // r = 0: 16 / (9 + 24 D).
    close("a2 2D r=0", theory::sonine_a2(2, 0.0), 16.0 / 57.0);
    close("a2 3D r=0", theory::sonine_a2(3, 0.0), 16.0 / 81.0);
    // r = 1/2: 16 * 0.5 * 0.5 / (9 + 24 D + 4 D - 20.5 + 3.75).
    close("a2 2D r=0.5", theory::sonine_a2(2, 0.5), 4.0 / 48.25);
    close("a2 3D r=0.5", theory::sonine_a2(3, 0.5), 4.0 / 76.25);
    // r = 0.8: 16 * 0.2 * (-0.28) / (9 + 24 D + 6.4 D - 32.8 + 3.84).
    close("a2 2D r=0.8", theory::sonine_a2(2, 0.8), -0.896 / 40.84);
    close("a2 3D r=0.8", theory::sonine_a2(3, 0.8), -0.896 / 71.24);
}

#[test]
fn haff_rate_and_enskog_frequency_values() {
    let (n, phi, r) = (0.1, 0.1, 0.8);
    let g2d = (1.0 - 0.7 / 16.0) / 0.81;
    let g3d = 1.9 / (2.0 * 0.729);
    let a2d = -0.896 / 40.84;
    let a3d = -0.896 / 71.24;
    // c = sqrt(pi) n g2 (1 - r^2)(1 + 3 a2/16) (2D), (4/3) sqrt(pi) ... (3D).
    close(
        "Haff 2D",
        theory::haff_rate(2, n, phi, r),
        PI.sqrt() * n * g2d * 0.36 * (1.0 + 3.0 * a2d / 16.0),
    );
    close(
        "Haff 3D",
        theory::haff_rate(3, n, phi, r),
        4.0 / 3.0 * PI.sqrt() * n * g3d * 0.36 * (1.0 + 3.0 * a3d / 16.0),
    );
    // The Sonine factor itself, at r = 0 where it is largest (2D: 1 + 3/57).
    let no_sonine = PI.sqrt() * n * g2d;
    close(
        "Haff 2D r=0",
        theory::haff_rate(2, n, phi, 0.0),
        no_sonine * (1.0 + 3.0 / 57.0),
    );
    // Enskog collision frequency at T = 2: 2 n g2 sqrt(2 pi) (2D),
    // 4 n g2 sqrt(2 pi) (3D) (Chapman & Cowling).
    close(
        "omega 2D",
        theory::collision_frequency(2, n, phi, 2.0),
        2.0 * n * g2d * (2.0 * PI).sqrt(),
    );
    close(
        "omega 3D",
        theory::collision_frequency(3, n, phi, 2.0),
        4.0 * n * g3d * (2.0 * PI).sqrt(),
    );
    // Haff's law: T0 / (1 + c sqrt(T0) t / 2)^2 at T0 = 4, c = 0.5, t = 3:
    // 4 / (1 + 1.5)^2.
    close("Haff T(t)", theory::haff_temperature(4.0, 0.5, 3.0), 0.64);
}
