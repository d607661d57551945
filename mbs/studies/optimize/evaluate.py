"""One design: what a worker computes (:func:`evaluate_design`) and how the driver scores it (:func:`assess`).

A worker builds the design's linear system (the film coefficients at the study's static loads, which
the isolators do not change: < 0.1 % across the paper's sweeps), computes its damped modes (the
stability check and the resonance constraint) and, when stable, its steady state and the results
summary of ``gearbox run``.  The record holds raw results only (summary, peak resultant bearing
forces, every mode's frequency, damping and share of kinetic energy in the case), so changing a
limit of the study re-scores the store without recomputing anything.
"""
from __future__ import annotations

import fnmatch
import json
import math
import os
import socket
import time
import traceback

import numpy as np

from ..sweep.threads import single_thread
from ...model.config import from_dict
from ..montecarlo.responses import build_at_loads, solve
from ...post.results import Results
from ...solvers.modal import run_modal

EVALUATOR = "design-1"    # part of the store key: records of other evaluators are never mixed in


def _modes(system) -> dict:
    md = run_modal(system)
    case = np.array([d.startswith("case.") for d in system.dof_names])
    ph = md.shapes
    Mph = system.M @ ph                                  # kinetic energy of each shape, φᴴMφ, and its case part
    ke = np.real(np.sum(ph.conj() * Mph, axis=0))
    ke_case = np.real(np.sum(ph[case].conj() * (system.M[np.ix_(case, case)] @ ph[case]), axis=0))
    return {"frequencies_Hz": md.natural_frequencies_Hz.tolist(), "damping_ratios": md.damping_ratios.tolist(),
            "case_energy": (ke_case / np.maximum(ke, 1e-300)).tolist(), "unstable": md.unstable}


def evaluate_design(job: dict):
    """``(record, None)`` for ``{"key", "config", "loads", "solver", "values"}`` (the sweep executor's protocol)."""
    record = {"key": job["key"], "values": job["values"], "solver": job["solver"], "config": job["config"],
              "evaluator": EVALUATOR, "worker": f"{socket.gethostname()}:{os.getpid()}"}
    t0 = time.perf_counter()
    try:
        with single_thread():
            cfg = from_dict(job["config"])
            system = build_at_loads(cfg, job["loads"])
            modes = _modes(system)
            design = {"stable": not modes["unstable"], "modes": modes}
            summary = None
            if design["stable"]:
                res = Results.from_response(solve(system, cfg, job["solver"]))
                summary = json.loads(json.dumps(res.summary()))
                design["peak_N"] = {b: float(np.sqrt((F ** 2).sum(axis=0)).max()) for b, F in res.bearing.items()}
        record.update(status="done", summary=summary, design=design)
    except Exception as e:  # recorded, never raised: one bad design must not stop the study
        record.update(status="failed", error={"type": type(e).__name__, "message": (str(e).splitlines() or [""])[0],
                                              "traceback": traceback.format_exc(limit=20)})
    record["elapsed_s"] = time.perf_counter() - t0
    record["finished_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    return record, None


# ------------------------------------------------------------------------------------------ scoring
def separation(modes: dict, res, excitation_Hz: dict, speed: float) -> tuple[float, dict | None]:
    """Smallest relative separation of the considered modes from the excitation bands, and where.

    The band of order o over the speed range is [f_o·s_lo/s, f_o·s_hi/s]; every f_e in it must keep
    ``|f_n − f_e| >= margin·f_e``, i.e. f_n outside [lo·(1 − m), hi·(1 + m)].  The separation of f_n
    is the largest such m: ``max(1 − f_n/lo, f_n/hi − 1)`` (negative inside the band)."""
    f = np.asarray(modes["frequencies_Hz"])
    z = np.asarray(modes["damping_ratios"])
    e = np.asarray(modes["case_energy"])
    af = np.where(z > 0, 1.0 / (2 * np.maximum(z, 1e-300)), np.inf)
    sel = (f <= res.max_frequency) & (e >= res.case_energy) & (af >= res.amplification) & (f > 0)
    best, where = math.inf, None
    lo_r, hi_r = res.speed_range[0] / speed, res.speed_range[1] / speed
    for o in res.orders:
        lo, hi = excitation_Hz[o] * lo_r, excitation_Hz[o] * hi_r
        sep = np.maximum(1 - f[sel] / lo, f[sel] / hi - 1)
        if len(sep) and sep.min() < best:
            i = int(np.argmin(sep))
            best = float(sep[i])
            where = {"order": o, "band_Hz": [lo, hi], "mode_Hz": float(f[sel][i]),
                     "damping_ratio": float(z[sel][i]), "case_energy": float(e[sel][i])}
    return best, where


def _matching(names, pattern):
    return [n for n in names if fnmatch.fnmatchcase(n, pattern)]


def assess(record: dict | None, study, excitation_Hz: dict, speed: float) -> dict:
    """Objectives and constraints of a finished record: ``{"objectives", "constraints", "feasible", "status"}``.

    Each constraint is ``{"value", "limit", "g"}`` with ``g <= 0`` when met (relative to the limit)."""
    v = record["values"] if record else {}
    obj, con = {}, {}
    if "mass" in study.objectives:
        c = record["config"]["case"]
        obj["mass"] = study.mass.total(c["n_isolators"], c["isolator_stiffness"], c["isolator_damping"])
    ok = record is not None and record.get("status") == "done"
    stable = ok and record["design"]["stable"]
    con["stable"] = {"value": 1.0 if stable else 0.0, "limit": 1.0, "g": 0.0 if stable else 1.0}
    if not stable:
        for k in study.objectives:
            obj.setdefault(k, math.inf)
        status = "unstable" if ok else "failed"
        return {"values": v, "objectives": obj, "constraints": con, "feasible": False, "status": status}
    s, d = record["summary"], record["design"]
    if "foundation" in study.objectives:
        obj["foundation"] = s["foundation_force_N"].get("rms_dynamic", math.inf)
    if "bearing" in study.objectives:
        names = [n for p in study.bearings for n in _matching(s["bearing_force_N"], p)]
        obj["bearing"] = max(s["bearing_force_N"][n]["rms_dynamic"] for n in names)
    for stage, lim in study.lsc_limits.items():
        B = s["lsc"][stage]["B"]
        con[f"lsc.{stage}"] = {"value": B, "limit": lim, "g": (B - lim) / lim}
    for pat, lim in study.peak_limits.items():
        peak = max(d["peak_N"][n] for n in _matching(d["peak_N"], pat))
        con[f"bearing_peak.{pat}"] = {"value": peak, "limit": lim, "g": (peak - lim) / lim}
    if study.resonance is not None:
        sep, where = separation(d["modes"], study.resonance, excitation_Hz, speed)
        m = study.resonance.margin
        con["resonance"] = {"value": sep, "limit": m, "g": m - sep if math.isfinite(sep) else -m, "nearest": where}
    feasible = all(c["g"] <= 0 for c in con.values())
    return {"values": v, "objectives": obj, "constraints": con, "feasible": feasible, "status": "done"}
