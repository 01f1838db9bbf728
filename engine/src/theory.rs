//! Kinetic-theory predictions used for defaults, cost estimates and tests
//! (physics.md section 8). Unit mass and diameter.

use std::f64::consts::PI;

/// Enskog pair correlation at contact: Henderson (2D) and Carnahan-Starling (3D).
pub fn g2(dim: usize, phi: f64) -> f64 {
    if dim == 2 {
        (1.0 - 7.0 * phi / 16.0) / (1.0 - phi).powi(2)
    } else {
        (2.0 - phi) / (2.0 * (1.0 - phi).powi(3))
    }
}

/// Enskog collision frequency per particle at temperature T (number density n):
/// 2D `2 n g2 sqrt(pi T)`, 3D `4 n g2 sqrt(pi T)`.
pub fn collision_frequency(dim: usize, n: f64, phi: f64, temperature: f64) -> f64 {
    let pref = if dim == 2 { 2.0 } else { 4.0 };
    pref * n * g2(dim, phi) * (PI * temperature).sqrt()
}

/// Enskog mean free path of unit spheres (independent of T): the mean speed
/// over [`collision_frequency`], 2D `1 / (2 sqrt(2) n g2)`, 3D
/// `1 / (sqrt(2) pi n g2)`.
pub fn mean_free_path(dim: usize, n: f64, phi: f64) -> f64 {
    let g = g2(dim, phi);
    if dim == 2 {
        1.0 / (2.0 * std::f64::consts::SQRT_2 * n * g)
    } else {
        1.0 / (std::f64::consts::SQRT_2 * PI * n * g)
    }
}

/// Collision cross-section of equal particles of diameter `d` (a collision
/// when centres come closer than d): the width `2 d` of the swept strip in
/// 2D, the area `pi d^2` of the swept disk in 3D.
pub fn cross_section(dim: usize, d: f64) -> f64 {
    if dim == 2 {
        2.0 * d
    } else {
        PI * d * d
    }
}

/// Mean free time of one particle moving at speed `v0` through a gas of
/// equal particles of diameter `d` at rest, number density `n`:
/// `1 / (n v0 s)` with `s` the [`cross_section`] (kinetic theory, e.g.
/// Chapman & Cowling ch. 5; no Enskog factor: the gas is at rest and
/// dilute around a path). The initial mean collision time of both
/// explosion scenes (hard: unit diameter; viscoelastic: unit radius, so
/// d = 2), where the blast starts as such particles, the impulse, moving at
/// v0 through the resting gas.
pub fn impulse_mean_free_time(dim: usize, n: f64, v0: f64, d: f64) -> f64 {
    1.0 / (n * v0 * cross_section(dim, d))
}

/// Sonine coefficient a2 of the homogeneous cooling state (van Noije & Ernst 1998).
pub fn sonine_a2(dim: usize, r: f64) -> f64 {
    let d = dim as f64;
    16.0 * (1.0 - r) * (1.0 - 2.0 * r * r)
        / (9.0 + 24.0 * d + 8.0 * r * d - 41.0 * r + 30.0 * (1.0 - r) * r * r)
}

/// Haff's cooling constant c in dT/dt = -c T^{3/2}, with the Sonine correction.
pub fn haff_rate(dim: usize, n: f64, phi: f64, r: f64) -> f64 {
    let pref = if dim == 2 {
        PI.sqrt()
    } else {
        4.0 * PI.sqrt() / 3.0
    };
    pref * n * g2(dim, phi) * (1.0 - r * r) * (1.0 + 3.0 * sonine_a2(dim, r) / 16.0)
}

/// Haff's law T(t) = T0 / (1 + c sqrt(T0) t / 2)^2.
pub fn haff_temperature(t0: f64, c: f64, t: f64) -> f64 {
    t0 / (1.0 + 0.5 * c * t0.sqrt() * t).powi(2)
}

/// Huthmann-Zippelius cooling of rough particles (physics.md section 8;
/// the 3D form is derived in `tests/huthmann_zippelius.rs`): the
/// coefficients of dT/dtau = -A T^{3/2} + B T^{1/2} K and
/// dK/dtau = k (B T^{3/2} - C T^{1/2} K), with tau = G sqrt(T0) t, as
/// (A, B, C, k, G / (n g2)).
pub fn hz_coefficients(dim: usize, r: f64, beta: f64, q: f64) -> (f64, f64, f64, f64, f64) {
    let eta = q * (1.0 + beta) / (2.0 * q + 2.0);
    // Share of the tangential exchange in the energy balance, and the ratio
    // of translational to rotational degrees of freedom.
    let (w, k, g) = if dim == 2 {
        (0.5, 2.0, 4.0 * PI.sqrt())
    } else {
        (1.0, 1.0, 16.0 / 3.0 * PI.sqrt())
    };
    let a = (1.0 - r * r) / 4.0 + w * eta * (1.0 - eta);
    let b = w * eta * eta / q;
    let c = w * eta / q * (1.0 - eta / q);
    (a, b, c, k, g)
}

/// Collisions per particle of a dilute rough gas cooling from T(0) = 1,
/// K(0) = `k0` to time `t`, along the Huthmann-Zippelius equations: the
/// Enskog rate omega_E(T) integrated over time (RK4 in tau, steps growing
/// with tau, about 2000 in all).
pub fn hz_collisions_per_particle(
    dim: usize,
    n: f64,
    phi: f64,
    law: (f64, f64, f64),
    k0: f64,
    t: f64,
) -> f64 {
    let (r, beta, q) = law;
    let (a, b, c, kf, g) = hz_coefficients(dim, r, beta, q);
    let g = g * n * g2(dim, phi);
    let tau_end = g * t;
    // d(temperature, rotation, collisions per particle)/dtau; the last is
    // omega_E(T) dt/dtau = (omega_E(1) / G) sqrt(T).
    let per_tau = collision_frequency(dim, n, phi, 1.0) / g;
    let f = |y: [f64; 3]| {
        let s = y[0].max(0.0).sqrt();
        [
            -a * y[0] * s + b * s * y[1],
            kf * (b * y[0] * s - c * s * y[1]),
            per_tau * s,
        ]
    };
    let (mut y, mut tau) = ([1.0, k0, 0.0], 0.0);
    while tau < tau_end {
        let h = (0.01 * tau.max(1.0)).min(tau_end - tau);
        let step = |y: [f64; 3], d: [f64; 3], s: f64| std::array::from_fn(|i| y[i] + s * d[i]);
        let k1 = f(y);
        let k2 = f(step(y, k1, 0.5 * h));
        let k3 = f(step(y, k2, 0.5 * h));
        let k4 = f(step(y, k3, h));
        y = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        tau += h;
    }
    y[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_path_is_mean_speed_over_collision_frequency() {
        // Mean speed at T = 1, unit mass: sqrt(pi / 2) in 2D, sqrt(8 / pi) in 3D.
        for (d, speed) in [(2, (PI / 2.0).sqrt()), (3, (8.0 / PI).sqrt())] {
            let (n, phi) = (0.3, 0.15);
            let l = mean_free_path(d, n, phi);
            let expected = speed / collision_frequency(d, n, phi, 1.0);
            assert!(
                (l - expected).abs() < 1e-12 * expected,
                "{d}D: {l} vs {expected}"
            );
        }
    }

    #[test]
    fn impulse_mean_free_time_is_one_over_n_v0_cross_section() {
        // 2D: a strip of width 2d; 3D: a disk of radius d.
        assert_eq!(cross_section(2, 1.0), 2.0);
        assert_eq!(cross_section(3, 2.0), 4.0 * PI);
        let (n, v0) = (0.05, 2.0);
        assert_eq!(impulse_mean_free_time(2, n, v0, 1.0), 1.0 / (n * v0 * 2.0));
        assert_eq!(impulse_mean_free_time(3, n, v0, 1.0), 1.0 / (n * v0 * PI));
        let t = impulse_mean_free_time(2, n, v0, 2.0);
        assert!((t - 1.0 / (4.0 * n * v0)).abs() < 1e-15 * t, "{t}");
        let t = impulse_mean_free_time(3, n, v0, 2.0);
        assert!((t - 1.0 / (4.0 * PI * n * v0)).abs() < 1e-15 * t, "{t}");
    }

    #[test]
    fn limits() {
        assert_eq!(g2(3, 0.0), 1.0);
        assert_eq!(g2(2, 0.0), 1.0);
        assert_eq!(sonine_a2(2, 1.0), 0.0);
        // van Noije & Ernst: a2 is small and negative near r = 0.9 in 3D? it is
        // positive for r < 1/sqrt(2) and negative above.
        assert!(sonine_a2(3, 0.9) < 0.0 && sonine_a2(3, 0.5) > 0.0);
    }

    #[test]
    fn hz_collisions_reduce_to_haff_for_smooth_particles_and_fall_with_roughness() {
        let (n, phi) = (0.0255, 0.02);
        // beta = -1: eta = 0, so HZ is Haff's law without the Sonine term.
        for dim in [2, 3] {
            let c = haff_rate(dim, n, phi, 0.9) / (1.0 + 3.0 * sonine_a2(dim, 0.9) / 16.0);
            let t = 2000.0;
            let haff = collision_frequency(dim, n, phi, 1.0) * (2.0 / c) * (1.0 + 0.5 * c * t).ln();
            let hz = hz_collisions_per_particle(dim, n, phi, (0.9, -1.0, 0.4), 1.0, t);
            assert!((hz / haff - 1.0).abs() < 1e-4, "{dim}D: {hz} vs {haff}");
        }
        // r = beta = 1 conserves T + K, and from K(0) = T(0) nothing is
        // exchanged: the count is omega_E(1) t in 2D and 3D for any q (the
        // integration and its normalisation; the coefficients themselves
        // are checked against simulations in tests/huthmann_zippelius.rs).
        for dim in [2, 3] {
            for q in [0.1, 0.4, 0.5, 2.0 / 3.0] {
                let t = 500.0;
                let hz = hz_collisions_per_particle(dim, n, phi, (1.0, 1.0, q), 1.0, t);
                let exact = collision_frequency(dim, n, phi, 1.0) * t;
                assert!(
                    (hz / exact - 1.0).abs() < 1e-9,
                    "{dim}D q {q}: {hz} vs {exact}"
                );
            }
        }
        // Rough disks at r = 0.99 cool through the tangential channel: far
        // fewer collisions than Haff's law at r = 0.99 gives (measured:
        // 46-61 per particle at N = 2000, phi = 0.02, t = 2912; results/README.md
        // study 2b).
        let n = 2000.0 / 280.25f64.powi(2);
        let phi = n * PI / 4.0;
        for (beta, measured) in [(-0.5, 60.7), (0.0, 46.2), (0.5, 49.5)] {
            let hz = hz_collisions_per_particle(2, n, phi, (0.99, beta, 0.5), 1.0, 2912.0);
            assert!(
                (hz / measured - 1.0).abs() < 0.02,
                "beta {beta}: {hz} vs measured {measured}"
            );
        }
    }
}
