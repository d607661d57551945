"""The reproduction report: one row per claim with ours, the verdict and its measured cause; the
sensitivity of the study claims to what the paper does not give (the answer to "which assumptions produce
the paper's knees and count trends" is :mod:`.answer`)."""
from __future__ import annotations

import math

import numpy as np

from . import judge
from .claims import Claim, catalogue
from .plan import VARIANTS
from .physics import nearest_approach



def _cause(data, claim: Claim, solver, variant="baseline") -> str:
    """Which line group carries the change of a force-trend claim over its study (from the decomposition)."""
    if claim.study not in ("count", "stiffness") or not claim.forces:
        return ""
    bearing = "planet_enc_1" if "planet" in claim.id else "input"
    lines = data.by_line(claim.study, bearing, variant, solver)
    if not lines:
        return ""
    energy = {g: v ** 2 for g, v in lines.items() if g not in ("total",)}
    d = {g: float(e[-1] - e[0]) for g, e in energy.items() if np.all(np.isfinite(e))}
    if not d:
        return ""
    tot = sum(d.values())
    top = sorted(d, key=lambda g: abs(d[g]), reverse=True)[:2]
    parts = ", ".join(f"{g} {100 * d[g] / abs(tot):+.0f} %" for g in top) if tot else ""
    return (f"{bearing}: the change of its mean square over the study ({'+' if tot >= 0 else '−'}"
            f"{math.sqrt(abs(tot)):.3g} N in RMS terms) is carried by {parts}" if parts else "")


def claim_rows(data, solvers) -> list[dict]:
    rows = []
    for c in catalogue():
        row = {"id": c.id, "section": c.section, "claim": c.claim, "paper": c.paper, "ours": {}, "verdict": {},
               "why": {}}
        if c.forces:
            row.update(verdict_dynamic={}, why_dynamic={})
        for s in solvers:
            j = _safe(c, data, s, "total")
            row["ours"][s] = {"total": j.ours}
            row["verdict"][s] = j.verdict
            cause = _cause(data, c, s)
            row["why"][s] = j.why + (f"; {cause}" if cause and j.verdict != "reproduced" else "")
            if c.forces:
                jd = _safe(c, data, s, "dynamic")
                row["ours"][s]["dynamic"] = jd.ours
                row["verdict_dynamic"][s] = jd.verdict
                row["why_dynamic"][s] = jd.why
        rows.append(row)
    return rows


def _safe(c: Claim, data, solver, measure, variant="baseline") -> judge.Judgement:
    try:
        return c.evaluate(data, solver, measure, variant)
    except (KeyError, RuntimeError, ValueError, IndexError) as e:
        return judge.Judgement("not reproduced", {}, f"could not be evaluated: {e}")


def physics_row(physics: dict, freqs: dict) -> dict:
    """The paper's explanation of its knees: an underdamped isolator root near an excitation, 30–200 N/µm."""
    base = physics.get(6.6e5) or next(iter(physics.values()))
    a = nearest_approach(base, freqs)
    pts = [p for p in base["points"] if 30 <= p["k_N_per_um"] <= 200]
    corner = [p["corner_Hz"] for p in pts]
    ratio = [p["damper_to_spring_at_f2"] for p in pts]
    if not pts:
        why = "no stiffness point in 30–200 N/µm was computed"
        word = "not reproduced"
    elif a["underdamped_roots"] == 0:
        word = "not reproduced"
        why = (f"no isolator-dependent root is underdamped for 30–200 N/µm at the paper's damping 6.6e5 N·s/m "
               f"(all {sum(p['n_overdamped'] for p in pts)} are real, ζ ≥ 1): the corner frequency k/(2πc) is "
               f"{min(corner):.3g}–{max(corner):.3g} Hz and the damper force cω exceeds the spring force at f2 by "
               f"{min(ratio):.3g}–{max(ratio):.3g}×, so the case impedance at the mesh lines barely depends on k")
    else:
        word = "reproduced" if a["relative_distance"] < 0.1 else "partly" if a["relative_distance"] < 0.3 else \
            "not reproduced"
        why = (f"nearest approach: an isolator root at {a['root_Hz']:.3g} Hz (ζ = {a['zeta']:.2g}) to {a['line']} = "
               f"{a['line_Hz']:.4g} Hz ({100 * a['relative_distance']:.0f} %) at {a['k_N_per_um']:.0f} N/µm")
    return {"id": "stiffness.natural_frequency_near_excitation_30_200", "section": "Stiffness",
            "claim": "between 30 and 200 N/µm a natural frequency approaches the excitation frequency",
            "paper": "an isolator mode near an excitation line", "ours": {"isolator_roots": a},
            "verdict": {"modal": word}, "why": {"modal": why if word != "reproduced" else ""}}


def sensitivity(data, solver) -> list[dict]:
    """The study claims on every variant of what the paper does not give (one solver)."""
    out = []
    for v in VARIANTS:
        if v == "baseline" or not (data.has("count", v, solver) and data.has("stiffness", v, solver)):
            continue
        for c in catalogue():
            if c.study in ("count", "stiffness"):
                j = _safe(c, data, solver, "total", v)
                jd = _safe(c, data, solver, "dynamic", v) if c.forces else None
                out.append({"variant": v, "claim": c.id, "solver": solver, "verdict": j.verdict, "why": j.why,
                            "verdict_dynamic": jd.verdict if jd else None})
    return out
