"""The frame-exact line solve (:mod:`mbs.solvers.frame`, issue 29) against the path it replaced.

The fast path solves once per distinct sideband frequency, carries the periodic bearing law on its rank
(12 directions, not the 24 coordinates it touches), solves the sidebands through the train's own modes
(:mod:`mbs.solvers.ports`) and merges before it recovers the case interior once per output line.  The
reference (``tests/reference_frame.py``, the algorithm of commit d9479db) runs on the same line solver
here, so only the restructuring is compared.  Measured on the reduced default (2026-12-22): largest
relative difference of the bearing RMS and B − 1, 1.1e-10 (input journal RMS) — at the round-off of the
static state itself (the mean stiffness has condition 1e7; a dense 427-DOF solve differs from either
by 3.5e-10 on the encased planet pins' RMS).  The factorised route (no train modes) agrees as well.
"""
from __future__ import annotations

import numpy as np
import pytest

from reference_frame import ReferenceFrameSolver

from mbs import api
from mbs.model.config import loads
from mbs.post.results import Results
from mbs.solvers.case_modal import case_modal
from mbs.solvers.fourier import excitation_lines, frequency_response, time_grid
from mbs.solvers.frame import FrameSolver
from mbs.solvers.response import Response
from mbs.solvers.static import static_solution

pytest.importorskip("reduced_case")


@pytest.fixture(scope="module")
def reduced():
    cfg = loads('[case]\nmodel = "reduced"\n')
    return cfg, api.build_system(cfg)


def figures(cfg, system, solver):
    """Bearing RMS of every reported bearing and B − 1 of every stage, from the Fourier steady state."""
    q0 = static_solution(system, solver)
    X = frequency_response(system, excitation_lines(system, q0), solver)
    t = time_grid(system, cfg.solver.n_mesh_periods, cfg.solver.samples_per_period)
    r = Results.from_response(Response(system, t, None, None, q0, "fourier", lines=X))
    out = {f"rms {b}": r.rms_resultant(b) for b in r.bearing}
    out.update({f"B-1 {st}": r.lsc(st)["B"] - 1.0 for st in sorted({m.stage for m in system.meshes})})
    return out


@pytest.fixture(scope="module")
def reference(reduced):
    return figures(*reduced, ReferenceFrameSolver(reduced[1]))


def _worst(a, b):
    rel = {k: abs(a[k] / b[k] - 1.0) for k in b}
    k = max(rel, key=rel.get)
    return rel[k], k


@pytest.mark.parametrize("route", ["train modes", "factorised"])
def test_fast_frame_solve_equals_the_reference_path(reduced, reference, route):
    cfg, system = reduced
    fast = FrameSolver(system)
    assert fast.info["frame_receptance"] == "train modes"
    if route == "factorised":
        fast.ports = None
    assert fast.info["frame_coupled_coordinates"] == 12
    worst, key = _worst(figures(cfg, system, fast), reference)
    assert worst < 1e-9, f"{route}: {key} differs by {worst:.2e}"


def test_case_receptance_is_the_direct_solve(reduced):
    """The case's state-space modes in balanced coordinates reproduce (K − ω²M + iωC)⁻¹ to ~1e-12
    (2.5e-12 measured; the unbalanced state gave 1.2e-9), at the frequencies of the default's lines."""
    case = reduced[1].train.case
    modal = case_modal(case.M, case.K, case.C)
    rhs = np.random.default_rng(3).standard_normal((len(case.M), 4))
    for f in (0.0, 1.75, 47.4, 538.3, 1944.4, 9774.6):
        w = 2 * np.pi * f
        x_ref = np.linalg.solve(case.K - w * w * case.M + 1j * w * case.C, rhs)
        x = modal.P @ ((modal.Q @ rhs) / (1j * w - modal.lam)[:, None])
        assert np.linalg.norm(x - x_ref) < 1e-10 * np.linalg.norm(x_ref), f
