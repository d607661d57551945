"""The paper's Fourier steady-state method (Eq. 26–27).

The mesh stiffness is split into its mean and fluctuation; the mean stays on the left,
``ΔK_m(t)·X̄`` and every error term go to the right, so the problem is linear with a finite set
of excitation lines (mesh harmonics h·f1, h·f2, member rotation frequencies, their sums and
differences, rotating gravity at fH).  Each line is solved exactly: from the frequency response
``(K − ω²M + iωD)·X = F`` when the bearing law is constant (the paper's Eq. 5), or with the
sidebands ω + kfH of the exact, carrier-angle-periodic law of the carrier journals
(:mod:`.frame`) — that part is not an approximation of the paper's method but the physics of the
frames.  The neglected term is ``ΔK_m(t)·ΔX(t)`` (the exact periodic solver keeps it).
"""
from __future__ import annotations

import numpy as np

from ..lines import Lines
from ..response import Response
from ..system import LinearSystem
from .frame import FrameSolver


class SingularSystemError(ValueError):
    """The mean stiffness has a null space: some rigid-body motion is unrestrained."""


def _check_regular(system: LinearSystem) -> None:
    dc, _ = (system.forces + system.mesh_rhs_lines(None)).split_dc()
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
    _check_regular(system)
    dc, _ = system.mesh_rhs_lines(None).split_dc()
    F = system.forces + Lines.from_pairs([0.0], dc[None, :], (system.n,))
    return (solver or FrameSolver(system)).solve(F)


def static_solution(system: LinearSystem, solver: FrameSolver | None = None) -> np.ndarray:
    """X̄ [m]: the DC line of :func:`static_state`."""
    return static_state(system, solver).split_dc()[0]


def excitation_lines(system: LinearSystem, q_static: np.ndarray) -> Lines:
    """Forcing lines of Eq. 27 (vector amplitudes), DC included."""
    F = system.forces + system.mesh_rhs_lines(q_static)
    keep = np.abs(F.amps).max(axis=1) > 0 if len(F.freqs) else np.zeros(0, bool)
    return Lines(F.freqs[keep], F.amps[keep])


def frequency_response(system: LinearSystem, lines: Lines, solver: FrameSolver | None = None) -> Lines:
    """Solve every line (batched; the reduced case condensed, see :mod:`.line_solver`; sidebands of
    the periodic bearing law, see :mod:`.frame`)."""
    if len(lines.freqs) == 0:
        return Lines.zero((system.n,))
    return (solver or FrameSolver(system)).solve(lines)


def time_grid(system: LinearSystem, n_periods: int, samples_per_period: int) -> np.ndarray:
    f_ref = max(m.f_mesh for m in system.meshes) if system.meshes else 1.0
    f_ref = f_ref or 1.0
    n = int(n_periods * samples_per_period)
    return np.arange(n) / (f_ref * samples_per_period)


def run_fourier(system: LinearSystem, t: np.ndarray | None = None, n_periods: int = 800,
                samples_per_period: int = 32) -> Response:
    """Steady state by the paper's method on the time grid ``t`` (default: ``n_periods`` mesh periods)."""
    solver = FrameSolver(system)
    q0 = static_solution(system, solver)
    X = frequency_response(system, excitation_lines(system, q0), solver)
    if t is None:
        t = time_grid(system, n_periods, samples_per_period)
    meta = {"n_lines": int(len(X.freqs)), "line_frequencies_Hz": X.freqs.tolist(),
            "bearing_law": system.train.frame_coupling if system.train is not None else "exact",
            **{k: v for k, v in solver.info.items() if k in ("path", "n_coupled", "n_retained", "sidebands",
                                                              "frame_coupled_coordinates")}}
    return Response(system, t, None, None, q0, "fourier", meta=meta, lines=X)
