#!/usr/bin/env python3
"""Campaigns I (free cooling and aggregation): theory comparisons and figures.

Reads the ensemble files written by `sweep run manifests/campaign_*.json`
(results/<name>/<name>.h5), compares them with kinetic theory and writes
figures to results/figures/ and the numbers quoted in results/README.md to
stdout (and results/figures/campaign1.json). Exponents over time windows
use the same estimator as `sweep fit`: a least-squares slope of ln y on ln t
per realization, then the mean over realizations +- its standard error.

    python3 results/analysis/campaign1.py [study ...]

Studies whose file is missing are skipped. Needs h5py, numpy, matplotlib.
"""

import json
import math
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIG = os.path.join(ROOT, "results", "figures")
OUT = {}


# Kinetic theory (the engine's formulas) lives in theory.py.
from theory import g2, haff_rate, hz_curves, hz_ratio, sonine_a2  # noqa: E402


# ---------------------------------------------------------------- data
def open_study(name):
    path = os.path.join(ROOT, "results", name, name + ".h5")
    if not os.path.exists(path):
        print(f"[{name}] skipped: {path} not found")
        return None
    return h5py.File(path, "r")


def points(f):
    for pid in f.attrs["point_ids"]:
        pid = pid.decode() if isinstance(pid, bytes) else pid
        yield pid, f["points"][pid]


def attr(g, key, default=None):
    v = g.attrs.get(key, default)
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.generic):
        v = v.item()
    return v


def cpu_seconds(f):
    return float(sum(np.sum(g["wall_seconds"][:]) for _, g in points(f)))


def slope_per_realization(t, rows, lo, hi):
    """Per-realization OLS slopes of ln y on ln t over lo <= t <= hi."""
    sel = (t >= lo) & (t <= hi) & (t > 0)
    slopes = []
    dropped_values, dropped_rows = 0, 0
    for y in rows:
        ok = sel & np.isfinite(y) & (y > 0)
        # A log-log fit cannot take y <= 0 or NaN: say what it leaves out
        # (as `sweep fit` does) instead of fitting the rest silently.
        dropped_values += int((sel & ~ok).sum())
        if ok.sum() >= 3:
            slopes.append(np.polyfit(np.log(t[ok]), np.log(y[ok]), 1)[0])
        else:
            dropped_rows += 1
    if dropped_values or dropped_rows:
        print(f"  warning: slope over t = {lo:.3g}..{hi:.3g}: {dropped_values} value(s) <= 0 or NaN left out, "
              f"{dropped_rows} of {len(rows)} realization(s) skipped (under 3 samples left)")
    slopes = np.array(slopes)
    if len(slopes) == 0:
        return float("nan"), float("nan"), 0
    err = slopes.std(ddof=1) / math.sqrt(len(slopes)) if len(slopes) > 1 else float("nan")
    return float(slopes.mean()), float(err), len(slopes)


def window_mean(rows, mask):
    """Mean over the masked samples per realization, then mean +- stderr."""
    per = np.array([np.nanmean(y[mask]) for y in rows])
    per = per[np.isfinite(per)]
    return float(per.mean()), float(per.std(ddof=1) / math.sqrt(len(per))), len(per)


def save(fig, name):
    os.makedirs(FIG, exist_ok=True)
    path = os.path.join(FIG, name)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    print(f"  figure {os.path.relpath(path, ROOT)}")


# ---------------------------------------------------------------- studies
def haff_2d():
    f = open_study("campaign_haff_2d")
    if f is None:
        return
    (pid, g), = list(points(f))
    d, r, n_part, side = 2, attr(g, "r"), attr(g, "N"), attr(g, "L")
    n = n_part / side**2
    phi = n * math.pi / 4
    c = haff_rate(d, n, phi, r)
    t = g["time"][:]
    T, dT = g["T/mean"][:], g["T/stderr"][:]
    haff = 1 / (1 + 0.5 * c * t) ** 2
    dev = (T - haff) / haff
    cpp = g["collisions_per_particle/mean"][:]
    a2 = g["a2/realizations"][:]
    late = cpp > 20
    a2m, a2e, _ = window_mean(a2, late)
    worst = float(np.max(np.abs(dev[1:])))
    worst_k = int(np.argmax(np.abs(dev[1:]))) + 1
    res = {
        "N": n_part, "seeds": len(g["seeds"]), "haff_rate": c,
        "T_end": float(T[-1]), "T_end_err": float(dT[-1]), "haff_end": float(haff[-1]),
        "worst_rel_dev": worst, "worst_at_t": float(t[worst_k]),
        "worst_dev_in_stderr": float(abs(T[worst_k] - haff[worst_k]) / max(dT[worst_k], 1e-300)),
        "collisions_per_particle_end": float(cpp[-1]),
        "a2_measured": a2m, "a2_err": a2e, "a2_theory": sonine_a2(2, r),
        "cpu_seconds": cpu_seconds(f),
    }
    OUT["haff_2d"] = res
    print("[haff_2d]", json.dumps(res, indent=1))
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    ax[0].loglog(t[1:], T[1:], "o", ms=3, label=f"simulation (N = {n_part}, {len(g['seeds'])} seeds)")
    ax[0].loglog(t[1:], haff[1:], "k-", lw=1, label="Haff, Enskog rate + Sonine correction")
    ax[0].set_xlabel("t"), ax[0].set_ylabel("T(t)"), ax[0].legend()
    ax[0].set_title(f"2D, n = 0.01, r = {r}")
    ax[1].semilogx(t[1:], dev[1:] * 100, "o-", ms=3)
    ax[1].fill_between(t[1:], -dT[1:] / haff[1:] * 100, dT[1:] / haff[1:] * 100, alpha=0.3,
                       label="+- 1 standard error")
    ax[1].axhline(0, color="k", lw=0.8)
    ax[1].set_xlabel("t"), ax[1].set_ylabel("(T - T_Haff) / T_Haff  [%]"), ax[1].legend()
    save(fig, "campaign1_haff_2d.png")


def sonine():
    f = open_study("campaign_sonine")
    if f is None:
        return
    rows = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for pid, g in points(f):
        d, r = attr(g, "dim"), attr(g, "r")
        cpp = g["collisions_per_particle/mean"][:]
        a2 = g["a2/realizations"][:]
        # The homogeneous cooling state: after the Maxwellian start has relaxed
        # (5 collisions per particle), before the gas can cluster (20).
        mask = (cpp >= 5) & (cpp <= 20)
        m, e, nr = window_mean(a2, mask)
        rows.append({"dim": d, "r": r, "a2": m, "a2_err": e, "theory": sonine_a2(d, r),
                     "seeds": nr, "samples": int(mask.sum()),
                     "late_a2": float(np.nanmean(g["a2/mean"][:][cpp > 25])) if (cpp > 25).any() else None})
        ax[d - 2].plot(cpp, g["a2/mean"][:], "-", lw=1, label=f"r = {r}")
    for d in (2, 3):
        ax[d - 2].set_xlabel("collisions per particle"), ax[d - 2].set_ylabel("a2")
        ax[d - 2].axvspan(5, 20, color="grey", alpha=0.15)
        ax[d - 2].set_title(f"{d}D: a2 over time (grey: averaging window)")
        ax[d - 2].legend(fontsize=8)
    save(fig, "campaign1_sonine_time.png")
    fig, ax = plt.subplots(figsize=(6, 4.2))
    rr = np.linspace(0.0, 1.0, 101)
    for d, mk in ((2, "o"), (3, "s")):
        sel = [x for x in rows if x["dim"] == d]
        ax.errorbar([x["r"] for x in sel], [x["a2"] for x in sel], [x["a2_err"] for x in sel],
                    fmt=mk, capsize=3, label=f"{d}D simulation")
        ax.plot(rr, [sonine_a2(d, x) for x in rr], "-", lw=1, label=f"{d}D van Noije-Ernst")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("r"), ax.set_ylabel("a2"), ax.legend()
    save(fig, "campaign1_sonine_a2.png")
    OUT["sonine"] = {"points": rows, "cpu_seconds": cpu_seconds(f)}
    print("[sonine]", json.dumps(OUT["sonine"], indent=1))


def rough_hz():
    f = open_study("campaign_rough_hz")
    if f is None:
        return
    rows = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, (pid, g) in enumerate(points(f)):
        r, beta, q, k0 = attr(g, "r"), attr(g, "beta"), attr(g, "q"), attr(g, "K0")
        n = attr(g, "N") / attr(g, "L") ** 2
        phi = n * math.pi / 4
        G = 4 * n * math.sqrt(math.pi) * g2(2, phi)
        t = g["time"][:]
        th = hz_curves(r, beta, q, k0, t * G)
        T, K = g["T/mean"][:], g["K/mean"][:]
        ratio = g["K_over_T/realizations"][:]
        late = t * G > 0.6 * t[-1] * G
        rm, re, _ = window_mean(ratio, late)
        dev_t = np.max(np.abs(T[1:] - th[1:, 0]) / th[1:, 0])
        dev_k = np.max(np.abs(K[1:] - th[1:, 1]) / np.maximum(th[1:, 1], 0.2 * th[1:, 0]))
        rows.append({"beta": beta, "K_over_T_late": rm, "err": re, "hz_ratio_fixed_point": hz_ratio(r, beta, q),
                     "hz_ratio_at_end": float(th[-1, 1] / th[-1, 0]),
                     "worst_T_dev": float(dev_t), "worst_K_dev": float(dev_k),
                     "tau_end": float(t[-1] * G)})
        col = f"C{k}"
        ax[0].loglog(t[1:] * G, T[1:], "o", ms=2.5, color=col, label=f"beta = {beta}")
        ax[0].loglog(t[1:] * G, th[1:, 0], "-", lw=0.8, color=col)
        ax[0].loglog(t[1:] * G, K[1:], "s", ms=2.5, color=col, mfc="none")
        ax[0].loglog(t[1:] * G, th[1:, 1], "--", lw=0.8, color=col)
        ax[1].semilogx(t[1:] * G, g["K_over_T/mean"][1:], "o", ms=2.5, color=col, label=f"beta = {beta}")
        ax[1].semilogx(t[1:] * G, th[1:, 1] / th[1:, 0], "-", lw=0.8, color=col)
    ax[0].set_xlabel("tau = G t"), ax[0].set_ylabel("T (filled), K (open); lines: HZ")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("tau = G t"), ax[1].set_ylabel("K / T; lines: HZ")
    save(fig, "campaign1_rough_hz.png")
    OUT["rough_hz"] = {"points": rows, "cpu_seconds": cpu_seconds(f)}
    print("[rough_hz]", json.dumps(OUT["rough_hz"], indent=1))


def rough_hz_size():
    """K/T against HZ in fixed tau windows, for two box sizes and two densities."""
    f = open_study("campaign_rough_hz_size")
    if f is None:
        return
    windows = [(50.0, 150.0), (400.0, 559.0)]
    rows = []
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2), sharey=False)
    betas = sorted({attr(g, "beta") for _, g in points(f)})
    for pid, g in points(f):
        r, beta, q, k0 = attr(g, "r"), attr(g, "beta"), attr(g, "q"), attr(g, "K0")
        side, n_part = attr(g, "L"), attr(g, "N")
        n = n_part / side**2
        phi = n * math.pi / 4
        G = 4 * n * math.sqrt(math.pi) * g2(2, phi)
        free_path = 1 / (2 * math.sqrt(2) * n * g2(2, phi))
        tau = g["time"][:] * G
        th = hz_curves(r, beta, q, k0, tau)
        ratio = g["K_over_T/realizations"][:]
        row = {"beta": beta, "L": side, "phi": phi, "N": n_part, "L_over_free_path": side / free_path,
               "seeds": int(ratio.shape[0])}
        for lo, hi in windows:
            mask = (tau >= lo) & (tau <= hi)
            m, e, _ = window_mean(ratio, mask)
            hz = float(np.mean(th[mask, 1] / th[mask, 0]))
            row[f"tau {lo:g}-{hi:g}"] = {"K_over_T": m, "err": e, "hz": hz,
                                         "deviation_percent": 100 * (m / hz - 1),
                                         "sigma": (m - hz) / e}
        rows.append(row)
        a = ax[betas.index(beta)]
        label = f"L = {side:g}, phi = {phi:.3g} (N = {n_part}, L/lambda = {side / free_path:.0f})"
        a.semilogx(tau[1:], g["K_over_T/mean"][1:] / (th[1:, 1] / th[1:, 0]), "-", lw=1, label=label)
    # The Boltzmann equation's own plateau, from results/analysis/dsmc_rough_disks.py.
    dsmc_path = os.path.join(FIG, "dsmc_rough_disks.json")
    dsmc = json.load(open(dsmc_path))["points"] if os.path.exists(dsmc_path) else []
    for a, beta in zip(ax, betas):
        a.axhline(1, color="k", lw=0.6)
        for p in dsmc:
            if p["beta"] == beta:
                a.axhline(p["K_over_T"] / p["hz_fixed_point"], color="k", ls="--", lw=0.8,
                          label="DSMC (homogeneous Boltzmann), plateau")
        a.set_xlabel("tau = G t"), a.set_title(f"beta = {beta}")
        a.set_ylim(0.8, 1.05)
    ax[0].set_ylabel("(K/T) / (K/T)_HZ")
    ax[0].legend(fontsize=7)
    save(fig, "campaign1_rough_hz_size.png")
    OUT["rough_hz_size"] = {"points": rows, "cpu_seconds": cpu_seconds(f)}
    print("[rough_hz_size]", json.dumps(OUT["rough_hz_size"], indent=1))


def aggregation(name, dim):
    """Ballistic aggregation: exponents of T (and K with rotation) against phi.
    Mean field (Carnevale, Pomeau & Young, PRL 64, 2913 (1990)): the energy
    per initial particle decays as t^(-2D/(D+2)), 6/5 in 3D, 1 in 2D."""
    f = open_study(name)
    if f is None:
        return
    rows = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, (pid, g) in enumerate(points(f)):
        phi, n_part = attr(g, "phi"), attr(g, "N")
        t = g["time"][:]
        S = g["S/mean"][:]
        # Window by the state, not the clock: from S = N/10 (past the
        # initial transient) to S = 500 (before the box-size cut-off).
        ok = np.isfinite(S)
        lo = t[ok][np.argmax(S[ok] <= n_part / 10)]
        below = np.where(ok & (S <= 500))[0]
        hi = t[below[0]] if len(below) else t[ok][-1]
        row = {"phi": phi, "N": n_part, "window": [float(lo), float(hi)]}
        for obs in ("T", "K", "S"):
            if obs in g:
                a, e, nr = slope_per_realization(t, g[obs + "/realizations"][:], lo, hi)
                row[obs + "_exponent"] = [-a, e]
                row["seeds"] = nr
        rows.append(row)
        m = np.isfinite(g["T/mean"][:]) & (t > 0)
        ax[0].loglog(t[m], g["T/mean"][:][m], "-", lw=1, color=f"C{k}", label=f"phi = {phi}")
        if "K" in g:
            ax[0].loglog(t[m], g["K/mean"][:][m], "--", lw=1, color=f"C{k}")
    ax[0].set_xlabel("t"), ax[0].set_ylabel("T" + (" (solid), K (dashed)" if "K" in g else ""))
    ax[0].legend(fontsize=8)
    ax[0].set_title(f"{dim}D ballistic aggregation")
    for obs, mk in (("T", "o"), ("K", "s")):
        sel = [x for x in rows if obs + "_exponent" in x]
        if sel:
            ax[1].errorbar([x["phi"] for x in sel], [x[obs + "_exponent"][0] for x in sel],
                           [x[obs + "_exponent"][1] for x in sel], fmt=mk, capsize=3,
                           label=f"{obs} ~ t^-exponent")
    ax[1].axhline(2 * dim / (dim + 2), color="k", lw=0.8, ls="--", label=f"mean field 2D/(D+2) = {2 * dim / (dim + 2):.3g}")
    ax[1].set_xscale("log"), ax[1].set_xlabel("phi"), ax[1].set_ylabel("decay exponent"), ax[1].legend()
    save(fig, f"campaign1_aggregation_{dim}d.png")
    OUT[name] = {"points": rows, "cpu_seconds": cpu_seconds(f)}
    print(f"[{name}]", json.dumps(OUT[name], indent=1))


def clusters_velocities():
    """Study 5: the clustered 3D smooth gas (largest L of study 3) against
    3D aggregation at phi = 0.2."""
    fg = open_study("campaign_fss_3d")
    fa = open_study("campaign_aggregation_3d")
    if fg is None or fa is None:
        return
    gas = max(points(fg), key=lambda p: attr(p[1], "L"))[1]
    agg = [g for _, g in points(fa) if abs(attr(g, "phi") - 0.2) < 1e-9][0]
    res = {}
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    for name, g, col in (("smooth gas (r = 0.1)", gas, "C0"), ("aggregation", agg, "C1")):
        t = g["time"][:]
        n0 = attr(g, "N")
        mmax = g["cluster_M_max/mean"][:] if "cluster_M_max" in g else g["M_max/mean"][:]
        m = (t > 0) & np.isfinite(mmax)
        ax[0, 0].loglog(t[m], mmax[m] / n0, "-", color=col, label=name)
        kurt = g["kurtosis/mean"][:]
        ax[0, 1].semilogx(t[m], kurt[m], "-", color=col, label=name)
        # Cluster-size distribution at the last sample every realization reached.
        hname = "cluster_mass_distribution" if "cluster_mass_distribution" in g else "mass_distribution"
        h = g[hname]
        edges = h["edges"][:]
        centres = np.sqrt(edges[:-1] * edges[1:])
        mean = h["mean"][:]
        # Compare states with many clusters left: the gas deep in its
        # clustered regime (t = 1000), aggregation while S >= 2000.
        if "S" in g:
            last = int(np.max(np.where(g["S/mean"][:] >= 2000)[0]))
        else:
            last = int(np.argmin(np.abs(t - 1000.0)))
        sel = mean[last] > 0
        ax[1, 0].loglog(centres[sel], mean[last][sel], "o-", ms=3, color=col, label=f"{name}, t = {t[last]:.3g}")
        v = g["velocity_distribution"]
        ve = v["edges"][:]
        vc = 0.5 * (ve[:-1] + ve[1:])
        vm = v["mean"][:][last]
        ok = vm > 0
        ax[1, 1].semilogy(vc[ok], vm[ok], "-", color=col, label=f"{name}, t = {t[last]:.3g}")
        res[name] = {"M_max_fraction_end": float(mmax[m][-1] / n0), "kurtosis_end": float(kurt[m][-1]),
                     "kurtosis_max": float(np.nanmax(kurt[m])), "t_end": float(t[m][-1])}
        # Growth exponent of the largest cluster over the last decade reached.
        te = t[m][-1]
        a, e, _ = slope_per_realization(t, (g["cluster_M_max/realizations"] if "cluster_M_max" in g
                                            else g["M_max/realizations"])[:], te / 10, te)
        res[name]["M_max_growth_exponent_last_decade"] = [a, e]
    x = np.linspace(-6, 6, 200)
    ax[1, 1].semilogy(x, np.exp(-x * x / 2) / math.sqrt(2 * math.pi), "k--", lw=0.8, label="Gaussian")
    ax[0, 0].set_xlabel("t"), ax[0, 0].set_ylabel("largest cluster / N"), ax[0, 0].legend(fontsize=8)
    ax[0, 1].set_xlabel("t"), ax[0, 1].set_ylabel("kurtosis of the speed"), ax[0, 1].legend(fontsize=8)
    ax[1, 0].set_xlabel("cluster mass"), ax[1, 0].set_ylabel("clusters per unit mass"), ax[1, 0].legend(fontsize=8)
    ax[1, 1].set_xlabel("v_x / v_rms"), ax[1, 1].set_ylabel("P(v_x / v_rms)"), ax[1, 1].legend(fontsize=8)
    ax[1, 1].set_ylim(1e-7, 1)
    save(fig, "campaign1_clusters_velocities.png")
    OUT["clusters_velocities"] = res
    print("[clusters_velocities]", json.dumps(res, indent=1))


def exponents(name, obs_windows):
    f = open_study(name)
    if f is None:
        return
    rows = []
    for pid, g in points(f):
        row = {k: attr(g, k) for k in ("L", "phi", "r", "beta", "delta", "sigma") if k in g.attrs}
        for obs, (lo, hi) in obs_windows.items():
            if obs in g:
                a, e, nr = slope_per_realization(g["time"][:], g[obs + "/realizations"][:], lo, hi)
                row[obs] = [a, e]
                row["seeds"] = nr
        rows.append(row)
    OUT[name] = {"points": rows, "cpu_seconds": cpu_seconds(f), "windows": obs_windows}
    print(f"[{name}]", json.dumps(OUT[name], indent=1))


STUDIES = {
    "haff_2d": haff_2d,
    "sonine": sonine,
    "rough_hz": rough_hz,
    "rough_hz_size": rough_hz_size,
    "aggregation_3d": lambda: aggregation("campaign_aggregation_3d", 3),
    "aggregation_2d": lambda: aggregation("campaign_aggregation_2d", 2),
    "clusters_velocities": clusters_velocities,
    "universality_3d": lambda: exponents("campaign_universality_3d", {"T": (1000, 100000)}),
    "fss_late": lambda: exponents("campaign_fss_3d", {"T": (1000, 100000)}),
    "rough_2d": lambda: exponents("campaign_rough_2d", {"T": (300, 10000), "K": (300, 10000)}),
}

if __name__ == "__main__":
    chosen = sys.argv[1:] or list(STUDIES)
    for s in chosen:
        STUDIES[s]()
    os.makedirs(FIG, exist_ok=True)
    path = os.path.join(FIG, "campaign1.json")
    old = json.load(open(path)) if os.path.exists(path) else {}
    old.update(OUT)
    json.dump(old, open(path, "w"), indent=1)
