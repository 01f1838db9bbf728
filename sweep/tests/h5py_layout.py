#!/usr/bin/env python3
"""Checks an ensemble file with h5py (a reader no one here wrote) against the
layout documented in sweep/src/store/mod.rs and results/README.md.

usage: h5py_layout.py FILE.h5 [N_POINTS N_REALIZATIONS]
Exits non-zero with a message on the first violation; prints OK otherwise.
"""
import hashlib
import json
import sys

import h5py
import numpy as np


def fail(msg):
    print(f"h5py layout check FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


path = sys.argv[1]
f = h5py.File(path, "r")

root_attrs = ["layout", "name", "scene", "manifest", "manifest_sha256", "tool", "tool_version",
              "git_commit", "git_dirty", "rng_algorithm", "n_points", "point_ids"]
for a in root_attrs:
    if a not in f.attrs:
        fail(f"root attribute {a} missing (have {sorted(f.attrs)})")
if text(f.attrs["layout"]) != "granular-sweep/1":
    fail(f"layout is {f.attrs['layout']!r}")
manifest = text(f.attrs["manifest"])
if hashlib.sha256(manifest.encode()).hexdigest() != text(f.attrs["manifest_sha256"]):
    fail("manifest_sha256 does not match the manifest text")
json.loads(manifest)
if text(f.attrs["git_dirty"]) not in ("true", "false", "unknown"):
    fail(f"git_dirty = {f.attrs['git_dirty']!r}")
if "Xoshiro256++" not in text(f.attrs["rng_algorithm"]):
    fail("rng_algorithm does not name Xoshiro256++")

if "provenance" not in f:
    fail("/provenance group missing")
for a in ["host", "hosts", "assembled_at", "first_job_started", "last_job_finished", "cpu_seconds", "resumed_jobs"]:
    if a not in f["provenance"].attrs:
        fail(f"/provenance attribute {a} missing")

points = f["points"]
ids = [text(x) for x in f.attrs["point_ids"]]
if sorted(ids) != sorted(points.keys()):
    fail(f"point_ids {ids} != groups {list(points.keys())}")
if int(f.attrs["n_points"]) != len(ids):
    fail("n_points wrong")
if len(sys.argv) > 2 and len(ids) != int(sys.argv[2]):
    fail(f"{len(ids)} points, expected {sys.argv[2]}")

for pid in ids:
    g = points[pid]
    scene = text(g.attrs["scene"])
    common = ["scene", "dim", "L", "phi", "N", "t_max", "t_first", "samples", "params_json", "n_realizations"]
    per_scene = {
        "free_cooling": ["r", "delta", "sigma"],
        "explosion": ["r", "delta", "sigma", "v0", "lambda"],
        "aggregation": ["rotation", "q"],
        "viscoelastic_explosion": ["v0", "rho", "A", "h", "integrator"],
    }[scene]
    for a in common + per_scene:
        if a not in g.attrs:
            fail(f"/points/{pid} attribute {a} missing (have {sorted(g.attrs)})")
    pj = text(g.attrs["params_json"])
    if hashlib.sha256(pj.encode()).hexdigest()[:16] != pid:
        fail(f"point id {pid} is not the hash of its params_json")
    params = json.loads(pj)
    if abs(params["L"] - float(g.attrs["L"])) > 0 or params["dim"] != int(g.attrs["dim"]):
        fail(f"attributes of {pid} disagree with params_json")
    n = int(g.attrs["n_realizations"])
    if len(sys.argv) > 3 and n != int(sys.argv[3]):
        fail(f"{pid}: {n} realizations, expected {sys.argv[3]}")
    t = g["time"][...]
    if t.dtype != np.float64 or t.ndim != 1 or t[0] != 0.0 or not np.all(np.diff(t) > 0):
        fail(f"{pid}/time is not an increasing f64 grid from 0")
    reached = g["samples_reached"][...]
    if reached.shape != (n,) or reached.min() != len(t):
        fail(f"{pid}/samples_reached {reached} does not end the time axis ({len(t)} samples)")
    stops = [text(x) for x in g.attrs["realization_stops"]]
    if len(stops) != n:
        fail(f"{pid}/realization_stops has {len(stops)} entries for {n} realizations")
    for d in ["seeds", "engine_seeds", "collisions", "events", "initial_collision_time", "wall_seconds"]:
        if g[d].shape != (n,):
            fail(f"{pid}/{d} has shape {g[d].shape}, expected ({n},)")
    if list(g["seeds"][...]) != sorted(g["seeds"][...]):
        fail(f"{pid}/seeds not ascending")
    expected = {
        "free_cooling": ["T", "collisions_per_particle"],
        "explosion": ["R", "Na", "Pr"],
        "aggregation": ["T", "S"],
        "viscoelastic_explosion": ["R", "Na", "E", "Pr"],
    }[scene]
    if "K" in g and scene == "aggregation" and not g.attrs["rotation"]:
        fail(f"{pid}: K stored for aggregation without rotation")
    if scene == "explosion":
        # E(t) is constant (not stored) when every collision is elastic and nobody hops.
        constant_e = g.attrs["r"] == 1.0 and "kappa" not in g.attrs
        if constant_e == ("E" in g):
            fail(f"{pid}: E {'stored' if constant_e else 'missing'} with r = {g.attrs['r']}")
    for obs in expected:
        if obs not in g:
            fail(f"{pid}/{obs} missing for scene {scene}")
    if "K" in g and scene == "free_cooling" and "beta" not in g.attrs:
        fail(f"{pid}: K stored for smooth particles")
    for obs in g:
        if not isinstance(g[obs], h5py.Group):
            continue
        o = g[obs]
        if obs == "snapshots":
            for rn in o:
                for k in o[rn]:
                    snap = o[rn][k]
                    pos, act = snap["positions"], snap["active"]
                    if pos.ndim != 2 or pos.shape[1] != int(g.attrs["dim"]) or act.shape != (pos.shape[0],):
                        fail(f"{pid}/snapshots/{rn}/{k}: shapes {pos.shape}, {act.shape}")
                    if "time" not in snap.attrs:
                        fail(f"{pid}/snapshots/{rn}/{k}: no time attribute")
            continue
        if text(o.attrs.get("kind", "")) == "histogram":
            nb = o["edges"].shape[0] - 1
            if o["mean"].shape != (len(t), nb) or o["realizations"].shape != (n, len(t), nb):
                fail(f"{pid}/{obs}: histogram shapes {o['mean'].shape}, {o['realizations'].shape}")
            continue
        if text(o.attrs.get("kind", "")) != "series":
            fail(f"{pid}/{obs} has no kind attribute")
        real = o["realizations"][...]
        if real.shape != (n, len(t)):
            fail(f"{pid}/{obs}/realizations shape {real.shape}, expected {(n, len(t))}")
        mean = o["mean"][...]
        se = o["stderr"][...]
        # No NaN or inf anywhere: early-ending realizations are cut to the common samples.
        for what, a in (("realizations", real), ("mean", mean), ("stderr", se)):
            if not np.all(np.isfinite(a)):
                fail(f"{pid}/{obs}/{what} holds non-finite values")
        if not np.allclose(mean, real.mean(axis=0), rtol=1e-12, atol=0):
            fail(f"{pid}/{obs}/mean is not the mean of the realizations")
        want = real.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.zeros(len(t))
        if not np.allclose(se, want, rtol=1e-9, atol=1e-300):
            fail(f"{pid}/{obs}/stderr is not sd/sqrt(n)")
    if scene == "free_cooling" and abs(g["T"]["mean"][0] - 1.0) > 1e-12:
        fail(f"{pid}: T(0) = {g['T']['mean'][0]}, expected 1")

print(f"h5py layout check: OK ({len(ids)} points)")
