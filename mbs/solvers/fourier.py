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

from ..model.lines import Lines
from .response import Response
from ..model.system import LinearSystem
from .frame import FrameSolver
from .static import static_solution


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
