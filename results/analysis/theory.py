"""Kinetic theory for the analysis scripts: the same formulas as
engine/src/theory.rs (physics.md section 8), for 2D rough disks in the
Huthmann-Zippelius part. Used by campaign1.py and dsmc_rough_disks.py."""

import math

import numpy as np


def g2(d, phi):
    """Enskog contact value: Henderson (2D), Carnahan-Starling (3D)."""
    return (1 - 7 * phi / 16) / (1 - phi) ** 2 if d == 2 else (2 - phi) / (2 * (1 - phi) ** 3)


def sonine_a2(d, r):
    """van Noije & Ernst, Granular Matter 1, 57 (1998)."""
    return 16 * (1 - r) * (1 - 2 * r * r) / (9 + 24 * d + 8 * r * d - 41 * r + 30 * (1 - r) * r * r)


def haff_rate(d, n, phi, r):
    pref = math.sqrt(math.pi) if d == 2 else 4 * math.sqrt(math.pi) / 3
    return pref * n * g2(d, phi) * (1 - r * r) * (1 + 3 * sonine_a2(d, r) / 16)


def hz_coefficients(r, beta, q):
    """Huthmann & Zippelius, PRE 56, R6275 (1997), in tau = G sqrt(T0) t,
    for 2D rough DISKS only (physics.md section 8). Spheres have other
    coefficients and time scale: engine::theory::hz_coefficients(3, ...)
    (derived in engine/tests/huthmann_zippelius.rs); hz_curves and hz_ratio
    here would silently give disk theory for sphere data."""
    eta = q * (1 + beta) / (2 * q + 2)
    a = (1 - r * r) / 4 + eta * (1 - eta) / 2
    b = eta * eta / (2 * q)
    c = eta / (2 * q) * (1 - eta / q)
    return a, b, c


def hz_curves(r, beta, q, k0, taus):
    a, b, c = hz_coefficients(r, beta, q)

    def f(t, k):
        s = math.sqrt(max(t, 0.0))
        return -a * t * s + b * s * k, 2 * b * t * s - 2 * c * s * k

    t, k, tau, out = 1.0, k0, 0.0, []
    for target in taus:
        while tau < target:
            h = min(target - tau, 1e-3)
            a1, b1 = f(t, k)
            a2, b2 = f(t + 0.5 * h * a1, k + 0.5 * h * b1)
            a3, b3 = f(t + 0.5 * h * a2, k + 0.5 * h * b2)
            a4, b4 = f(t + h * a3, k + h * b3)
            t += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            k += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
            tau += h
        out.append((t, k))
    return np.array(out)


def hz_ratio(r, beta, q):
    """Fixed point of K/T: B rho^2 + (2C - A) rho - 2B = 0."""
    a, b, c = hz_coefficients(r, beta, q)
    if b == 0:
        return 0.0
    return (-(2 * c - a) + math.sqrt((2 * c - a) ** 2 + 8 * b * b)) / (2 * b)
