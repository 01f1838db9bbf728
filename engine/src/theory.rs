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
    fn limits() {
        assert_eq!(g2(3, 0.0), 1.0);
        assert_eq!(g2(2, 0.0), 1.0);
        assert_eq!(sonine_a2(2, 1.0), 0.0);
        // van Noije & Ernst: a2 is small and negative near r = 0.9 in 3D? it is
        // positive for r < 1/sqrt(2) and negative above.
        assert!(sonine_a2(3, 0.9) < 0.0 && sonine_a2(3, 0.5) > 0.0);
    }
}
