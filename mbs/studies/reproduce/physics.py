"""The isolators' own dynamics, which the paper's explanation of its stiffness knees rests on.

The paper: between 30 and 200 N/µm "the natural frequency of the system is gradually approaching the
excitation frequency".  That needs an *underdamped* root that moves with the isolator stiffness and
comes near an excitation line.  Here: the state-space roots of the case superelement (isolators, feet
bolted, the bores free: the train's ~500 kg on its bearings not attached) over the stiffness grid, per isolator damping; a root is isolator-dependent when
it moves by more than 0.5 % between neighbouring stiffness points (roots that stay are the shells'
own); each is reported with its frequency |Im λ|/2π and damping ratio −Re λ/|λ| (ζ ≥ 1: overdamped,
a real root), next to the isolator's corner frequency k/(2πc) and the ratio of its damper to its spring
force at the encased mesh frequency, cω₂/k.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ... import api

EXCITATIONS = ("fH", "fp", "fr1", "fs2", "fm", "f2", "f1")
MOVE = 5e-3


def case_roots(n: int, k: float, c: float, scale: float = 1.0, cfg=None) -> np.ndarray:
    """State-space eigenvalues [1/s] of the case superelement of ``cfg`` (default: the paper's gearbox) with
    ``n`` isolators of stiffness ``k`` [N/m] and damping ``c`` [N·s/m], its inner shell's mass scaled by
    ``scale`` (Im ≥ 0 kept); built by :func:`mbs.api.load_case`, the one route to a case."""
    import scipy.linalg as sla

    cfg = cfg or api.load_config()
    cs = api.load_case(cfg.with_changes(case=replace(cfg.case, n_isolators=n, isolator_stiffness=k,
                                                     isolator_damping=c, inner_shell_mass_scale=scale)))
    m = cs.n_dof
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -np.linalg.solve(cs.M, cs.K)
    A[m:, m:] = -np.linalg.solve(cs.M, cs.C)
    lam = sla.eigvals(A)
    return np.sort_complex(lam[lam.imag >= -1e-9 * np.abs(lam)])


def isolator_roots(stiffness_N_m, damping_Ns_m, n: int = 18, freqs_Hz: dict | None = None) -> dict:
    """Isolator-dependent roots over the stiffness grid for one damping (see the module docstring)."""
    ks = [float(k) for k in stiffness_N_m]
    roots = [case_roots(n, k, damping_Ns_m) for k in ks]
    out = []
    for i, (k, lam) in enumerate(zip(ks, roots)):
        neighbours = [roots[j] for j in (i - 1, i + 1) if 0 <= j < len(ks)]
        dep = []
        for z in lam:
            moved = min((np.min(np.abs(r - z)) / max(abs(z), 1e-300) for r in neighbours), default=0.0)
            if moved > MOVE:
                wn = abs(z)
                dep.append({"frequency_Hz": float(abs(z.imag) / (2 * math.pi)), "natural_Hz": float(wn / (2 * math.pi)),
                            "zeta": float(-z.real / wn) if wn > 0 else 1.0, "underdamped": bool(abs(z.imag) > 1e-9 * wn)})
        f2 = (freqs_Hz or {}).get("f2", 538.29)
        out.append({"k_N_per_um": k / 1e6,
                    "corner_Hz": k / (2 * math.pi * damping_Ns_m) if damping_Ns_m > 0 else math.inf,
                    "damper_to_spring_at_f2": 2 * math.pi * f2 * damping_Ns_m / k,
                    "roots": dep, "n_overdamped": sum(not r["underdamped"] for r in dep),
                    "underdamped": [r for r in dep if r["underdamped"] and r["zeta"] < 1.0]})
    return {"damping_Ns_m": damping_Ns_m, "points": out}


def nearest_approach(table: dict, freqs_Hz: dict, lo: float = 30.0, hi: float = 200.0) -> dict:
    """The underdamped isolator-dependent root closest (relatively) to an excitation line for lo ≤ k ≤ hi N/µm."""
    best = {"relative_distance": math.inf}
    zmin = math.inf
    for p in table["points"]:
        if not lo <= p["k_N_per_um"] <= hi:
            continue
        for r in p["underdamped"]:
            zmin = min(zmin, r["zeta"])
            for name in EXCITATIONS:
                f = freqs_Hz.get(name)
                if f:
                    d = abs(r["frequency_Hz"] - f) / f
                    if d < best["relative_distance"]:
                        best = {"relative_distance": d, "line": name, "line_Hz": f, "root_Hz": r["frequency_Hz"],
                                "zeta": r["zeta"], "k_N_per_um": p["k_N_per_um"]}
    best["smallest_zeta_underdamped"] = zmin
    best["underdamped_roots"] = sum(len(p["underdamped"]) for p in table["points"] if lo <= p["k_N_per_um"] <= hi)
    return best
