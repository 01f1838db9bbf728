#!/usr/bin/env python3
"""Homogeneous DSMC of the Boltzmann equation for inelastic rough disks.

An independent check of the K/T plateau of campaign_rough_hz(_size): no
space, so molecular chaos holds exactly and nothing can cluster; the
distribution is free to leave the Maxwellian that the Huthmann-Zippelius
equations assume. Pairs are drawn at random, a contact normal uniformly on
the circle, and the pair collides with probability proportional to the
approaching normal speed (Bird's no-time-counter scheme for hard disks).
The collision rule is written from first principles (unit mass and
diameter, I = q / 4, eta = q (1 + beta) / (2q + 2)): the normal relative
velocity at contact becomes -r times itself, the tangential one -beta
times itself. Time is counted in collisions per particle, enough for a
plateau of K/T.

    python3 results/analysis/dsmc_rough_disks.py [beta ...]

writes results/figures/dsmc_rough_disks.json: per beta the plateau (mean
over 80-200 collisions per particle) of three independent runs, their mean
and standard error. Needs numpy. About 110 s of CPU per run (2 x 10^5
particles, 200 collisions per particle), two runs at a time.
"""

import json
import math
import os
import sys
import time

import numpy as np

from theory import hz_ratio

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(r, beta, q=0.5, n=200_000, coll_per_particle=200, seed=1):
    """(collisions per particle, T, K) after every sweep of pair draws."""
    rng = np.random.default_rng(seed)
    inertia = q / 4.0
    v = rng.normal(size=(n, 2))
    v -= v.mean(axis=0)
    v /= math.sqrt((v**2).sum(axis=1).mean() / 2)  # T0 = 1
    w = rng.normal(size=n)
    w /= math.sqrt((inertia * w**2).mean())  # K0 = T0
    eta = q * (1 + beta) / (2 * q + 2)
    coll, hist = 0, []
    while coll < coll_per_particle * n / 2:
        perm = rng.permutation(n)
        i, j = perm[: n // 2], perm[n // 2 :]
        ang = rng.uniform(0, 2 * math.pi, size=n // 2)
        nx, ny = np.cos(ang), np.sin(ang)
        vij = v[i] - v[j]
        gn = vij[:, 0] * nx + vij[:, 1] * ny
        # Bound on the normal speed; a pair above it would be under-counted
        # (6 rms speeds: a 10^-8 tail in 2D).
        gmax = 6.0 * math.sqrt((v**2).sum(axis=1).mean())
        hit = rng.uniform(size=n // 2) * gmax < gn
        i, j, nx, ny, gn, vij = i[hit], j[hit], nx[hit], ny[hit], gn[hit], vij[hit]
        tx, ty = -ny, nx
        # Tangential relative velocity of the contact points (spins along z).
        gt = vij[:, 0] * tx + vij[:, 1] * ty + 0.5 * (w[i] + w[j])
        dvx = -(1 + r) / 2 * gn * nx - eta * gt * tx
        dvy = -(1 + r) / 2 * gn * ny - eta * gt * ty
        v[i, 0] += dvx
        v[i, 1] += dvy
        v[j, 0] -= dvx
        v[j, 1] -= dvy
        dw = -2 * eta * gt / q
        w[i] += dw
        w[j] += dw
        coll += int(hit.sum())
        hist.append((2 * coll / n, (v**2).sum(axis=1).mean() / 2, (inertia * w**2).mean()))
    return np.array(hist)


def plateau(beta, seed, r=0.99):
    """K/T averaged over 80-200 collisions per particle, and per window."""
    start = time.process_time()
    h = run(r, beta, seed=seed)
    windows = {}
    for lo, hi in [(40, 80), (80, 120), (120, 160), (160, 200)]:
        m = (h[:, 0] >= lo) & (h[:, 0] < hi)
        windows[f"{lo}-{hi}"] = float(np.mean(h[m, 2] / h[m, 1]))
    m = (h[:, 0] >= 80) & (h[:, 0] < 200)
    return float(np.mean(h[m, 2] / h[m, 1])), windows, time.process_time() - start


if __name__ == "__main__":
    import multiprocessing

    r, seeds = 0.99, [1, 2, 3]
    betas = [float(b) for b in sys.argv[1:]] or [-0.5, 0.0, 0.5]
    tasks = [(beta, seed) for beta in betas for seed in seeds]
    with multiprocessing.Pool(2) as pool:
        results = pool.starmap(plateau, tasks)
    out = {"r": r, "q": 0.5, "n": 200_000, "seeds": seeds, "points": []}
    for beta in betas:
        rows = [res for (b, _), res in zip(tasks, results) if b == beta]
        values = np.array([x[0] for x in rows])
        ratio, err = float(values.mean()), float(values.std(ddof=1) / math.sqrt(len(values)))
        hz = hz_ratio(r, beta, 0.5)
        point = {"beta": beta, "K_over_T": ratio, "err": err, "per_seed": values.tolist(),
                 "windows_seed_1": rows[0][1], "hz_fixed_point": hz,
                 "deviation_percent": 100 * (ratio / hz - 1), "err_percent": 100 * err / hz,
                 "cpu_seconds": sum(x[2] for x in rows)}
        print(json.dumps(point))
        out["points"].append(point)
    path = os.path.join(ROOT, "results", "figures", "dsmc_rough_disks.json")
    json.dump(out, open(path, "w"), indent=1)
    print(f"wrote {os.path.relpath(path, ROOT)}")
