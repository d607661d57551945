"""The harmonic balance of the exact periodic solver (:mod:`mbs.solvers.harmonic`, issue 29) against the
path it replaced (``tests/reference_harmonic.py``, the algorithm of commit d9479db) on the same line solver.

What changed: the periodic terms on 28 orthonormal directions of the retained coordinates (the bearing law's
rank 12 first, then the mesh vectors; they touched ~50 coordinates), so the bearing-law preconditioner is
factorised on 12 instead of 24 coordinates per line (4× fewer non-zeros); products outside the line set
merged per (line, mesh) as scalars before they meet the coupling vectors; the admission threshold still
read on the retained coordinates.  Measured on the reduced default (2026-12-22): the same 777 lines,
largest relative difference of bearing RMS and B − 1 between the two paths 9e-13 (B − 1 differential).
"""
from __future__ import annotations

import pytest

import reference_harmonic

from mbs import api
from mbs.model.config import loads
from mbs.post.results import Results
from mbs.solvers.exact import PeriodicModel
from mbs.solvers.fourier import time_grid
from mbs.solvers.harmonic import solve_harmonic_balance
from mbs.solvers.response import Response

pytest.importorskip("reduced_case")


def figures(cfg, system, X):
    t = time_grid(system, cfg.solver.n_mesh_periods, cfg.solver.samples_per_period)
    r = Results.from_response(Response(system, t, None, None, X.split_dc()[0], "exact", lines=X))
    out = {f"rms {b}": r.rms_resultant(b) for b in r.bearing}
    out.update({f"B-1 {st}": r.lsc(st)["B"] - 1.0 for st in sorted({m.stage for m in system.meshes})})
    return out


def test_fast_harmonic_balance_equals_the_reference_path():
    cfg = loads('[case]\nmodel = "reduced"\n')
    system = api.build_system(cfg)
    tol = cfg.solver.exact_tolerance
    F = system.forces + system.mesh_rhs_lines(None)
    Xf, work, res = solve_harmonic_balance(PeriodicModel.of(system), F, tol=tol, prune=tol)
    Xr, work_r, res_r = reference_harmonic.solve_harmonic_balance(PeriodicModel.of(system), F, tol=tol, prune=tol)
    assert res < tol and res_r < tol
    assert work["lines"] == work_r["lines"]
    a, b = figures(cfg, system, Xf), figures(cfg, system, Xr)
    rel = {k: abs(a[k] / b[k] - 1.0) for k in b}
    worst = max(rel, key=rel.get)
    assert rel[worst] < 1e-6, f"{worst} differs by {rel[worst]:.2e}"
