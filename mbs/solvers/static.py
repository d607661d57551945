"""The static state of the linear system and the element loads it puts on every bearing and support.

The static state is the response to the constant loads (torques, weights — turning at fH in the
carrier frame —, centrifugal forces, position errors) with the mean mesh stiffness; its DC line is
X̄ of Eq. 27.  Every solver starts from it, and the film coefficients are iterated on its loads.
"""
from __future__ import annotations

import numpy as np

from ..model.lines import Lines
from ..model.system import LinearSystem
from .frame import FrameSolver
from .response import Response


class SingularSystemError(ValueError):
    """The mean stiffness has a null space: some rigid-body motion is unrestrained."""


def _check_regular(system: LinearSystem, mesh_dc: np.ndarray) -> None:
    dc = system.forces.split_dc()[0] + mesh_dc
    try:
        q = np.linalg.solve(system.K, dc)
        ok = np.linalg.norm(system.K @ q - dc) <= 1e-8 * max(np.linalg.norm(dc), 1e-30) and np.all(np.isfinite(q))
    except np.linalg.LinAlgError:
        ok = False
    if not ok:
        raise SingularSystemError("static solution: the mean stiffness matrix is singular (a rigid-body mode is not "
                                  "restrained; check supports, bearings and the load-side torsional stiffness)")


def static_state(system: LinearSystem, solver: FrameSolver | None = None) -> Lines:
    """The response to the static loads (constant torques, weights — turning at fH in the carrier
    frame —, centrifugal forces, position errors) with the mean mesh stiffness: lines at 0, fH, 2fH, ...
    Its DC line is X̄ of Eq. 27.  With a constant bearing law this is ``K⁻¹F_DC`` plus the rotating-weight
    line; with the exact law the carrier's weight reaches the case as the DC it is."""
    dc, _ = system.mesh_rhs_lines(None).split_dc()
    _check_regular(system, dc)
    F = system.forces + Lines.from_pairs([0.0], dc[None, :], (system.n,))
    return (solver or FrameSolver(system)).solve(F)


def static_solution(system: LinearSystem, solver: FrameSolver | None = None) -> np.ndarray:
    """X̄ [m]: the DC line of :func:`static_state`."""
    return static_state(system, solver).split_dc()[0]


def static_response(system, lines=None, samples: int = 64) -> Response:
    """The static state (:func:`static_state`, or the given lines) on one carrier
    revolution (``samples`` instants; one mesh period if the carrier does not turn)."""
    X = static_state(system) if lines is None else lines
    W = abs(system.Omega)
    T = 2 * np.pi / W if W > 0 else 1.0
    t = np.arange(samples) * T / samples
    return Response(system, t, None, None, X.split_dc()[0], "static", lines=X)


def static_element_loads(system, lines=None) -> dict[str, np.ndarray]:
    """Mean force [N] of every bearing and support over one carrier revolution of the static state, in
    the element's own frame (the frame of its film coefficients)."""
    resp = static_response(system, lines)
    rows = np.vstack([np.vstack([c.Uj, c.Uh]) for c in system.couplings]) if system.couplings else None
    if rows is None:
        return {}
    RQ, RV = resp.project(rows), resp.project(rows, 1)
    cs, sn, pd = np.cos(resp.phi), np.sin(resp.phi), resp.phidot
    out = {}
    for i, c in enumerate(system.couplings):
        F = c.force(RQ[4 * i:4 * i + 2], RQ[4 * i + 2:4 * i + 4], RV[4 * i:4 * i + 2], RV[4 * i + 2:4 * i + 4],
                    cs, sn, pd)
        out[c.name] = F.mean(axis=1)
    return out
