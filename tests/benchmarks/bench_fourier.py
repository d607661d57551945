"""Benchmark (run on demand, not a test): the paper's Fourier steady state of the baseline model — the
reference path it replaced in the same run (``--baseline``) and the same steady state by scipy solve_ivp —
medians and ratios.

    python tests/benchmarks/bench_fourier.py [--case rigid|reduced] [--repeat 9] [--baseline] [--ivp on|off]

Timed: what :func:`mbs.solvers.fourier.run_fourier` does before the lazy response, i.e. one frame solver
(its line solver, the train's modes), the static state, the excitation lines and every line solved.
Targets (issue 2, again issue 29): Fourier solve ≤ 50 ms and ≥ 1000× faster than solve_ivp.
The solve_ivp run integrates the same LTI equations (same M, D, K, same forcing lines) from the static
state until the transients have decayed to 1e-3 (t = 7/min decay rate) plus the same output window; on the
reduced case Radau needs ~700 s for 10 ms simulated, so ``--ivp auto`` runs it on the rigid case only.

History, reduced default, 2-core machine:
* before the tilting carrier and the exact carrier-journal law: 46 ms, 76 lines;
* 2026-12-21 (issue 29 filed): 498 ms median of 9, 387 lines (quiet, load 0.5);
* 2026-12-22, issue 29 (one solve per distinct |sideband frequency|, the periodic law on its rank 12,
  sidebands through the train's modes, merged before the case recovery, balanced case modes, mesh
  lines merged in one table), machine shared with two test runs: ``--baseline`` at load 3.0: 205 ms
  median of 9 (418 lines) vs 697 ms for the reference path in the same run (3.4×); at load 5–6,
  interleaved with the code of d9479db (``run_fourier``): 242–262 ms vs 1004–1039 ms (4.1×).  Where the
  rest goes (CPU, load ~3): the case interior recovered on 418 lines (a 836 × 764 × 382 real product,
  ~18 ms), the case receptance at 488 sideband slots (~12 ms), the coupled sideband systems (77 of
  84 × 84, ~9 ms), the factorised centre slots (~6 ms), the 18 × 18 interface solves (~5 ms), the
  frame solver's setup (~25 ms), the static state (~10 ms) and the mesh lines (~5 ms): the 50 ms
  target is not reached.
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from _machine import Machine  # noqa: E402
from mbs import api  # noqa: E402
from mbs.model.config import loads  # noqa: E402
from mbs.solvers.fourier import excitation_lines, frequency_response  # noqa: E402
from mbs.solvers.frame import FrameSolver  # noqa: E402
from mbs.solvers.modal import run_modal  # noqa: E402
from mbs.solvers.static import static_solution  # noqa: E402


def fourier_once(system, solver_cls=FrameSolver):
    solver = solver_cls(system)
    q0 = static_solution(system, solver)
    return frequency_response(system, excitation_lines(system, q0), solver)


def timed(system, repeat, solver_cls=FrameSolver):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        X = fourier_once(system, solver_cls)
        times.append(time.perf_counter() - t0)
    return X, times


def ivp(system, cfg, t_f, cap):
    md = run_modal(system)
    decay = min(-md.eigenvalues.real[md.natural_frequencies_Hz > 1e-6])
    window = cfg.solver.n_mesh_periods / system.frequencies_Hz["f1"]
    full = 7.0 / decay + window
    t_end = min(full, cap) if cap else full
    from mbs.solvers.exact import PeriodicModel
    n = system.n
    Minv = np.linalg.inv(system.M)
    q0 = static_solution(system)
    L = excitation_lines(system, q0)                 # DC included
    w, A = 2 * math.pi * L.freqs, L.amps
    pm = PeriodicModel.of(system, meshes=False)      # the same equations: mean mesh stiffness, the bearing law exact
    J = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ system.K, -Minv @ system.D]])

    def rhs(t, y):
        K, D = pm.stiffness_at(t) if system.frame_harmonics else (system.K, system.D)
        return np.concatenate([y[n:], Minv @ ((A.T @ np.exp(1j * w * t)).real - K @ y[:n] - D @ y[n:])])

    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t_end), np.concatenate([q0, np.zeros(n)]), method="Radau", jac=J, rtol=1e-6, atol=1e-12)
    t_ivp = time.perf_counter() - t0
    scale = full / t_end
    print(f"solve_ivp (Radau, rtol 1e-6): {t_ivp:.2f} s for {t_end:.3f} s simulated ({sol.t.size} steps, "
          f"status {sol.status}); settling needs {full:.3f} s -> {t_ivp * scale:.1f} s estimated")
    print(f"ratio solve_ivp / Fourier: {t_ivp * scale / t_f:.0f}x  (target >= 1000x)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="rigid", choices=("rigid", "reduced"))
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--baseline", action="store_true", help="also time the reference path (tests/reference_frame.py)")
    ap.add_argument("--ivp", default="auto", choices=("auto", "on", "off"))
    ap.add_argument("--ivp-max-s", type=float, default=None, help="cap the simulated time of solve_ivp")
    a = ap.parse_args()
    cfg = loads(f'[case]\nmodel = "{a.case}"\n')
    system = api.build_system(cfg)
    fourier_once(system)                                   # the case modes are cached after the first build
    machine = Machine()
    X, times = timed(system, a.repeat)
    t_f = statistics.median(times)
    print(f"model: {a.case} case, {system.n} DOFs, {len(X.freqs)} response lines")
    print(f"Fourier steady state: median {t_f * 1e3:.1f} ms (min {min(times) * 1e3:.1f}, max {max(times) * 1e3:.1f}) "
          f"over {a.repeat} runs")
    if a.baseline:
        from reference_frame import ReferenceFrameSolver
        Xr, tr = timed(system, max(3, a.repeat // 3), ReferenceFrameSolver)
        t_r = statistics.median(tr)
        print(f"reference path (before issue 29) in the same run: median {t_r * 1e3:.1f} ms over {len(tr)} runs, "
              f"{len(Xr.freqs)} lines -> ratio {t_r / t_f:.1f}x")
    print(machine.report())
    print(f"Fourier target <= 50 ms: {'met' if t_f <= 0.05 else 'NOT met'}")
    if a.ivp == "on" or (a.ivp == "auto" and a.case == "rigid"):
        ivp(system, cfg, t_f, a.ivp_max_s)


if __name__ == "__main__":
    main()
