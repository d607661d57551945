"""Benchmark (run on demand, not a test): the paper's Fourier steady state of the baseline model vs
the same steady state by scipy solve_ivp, medians and ratio.

    python tests/benchmarks/bench_fourier.py [--case rigid|reduced]

Targets (issue 2): Fourier solve ≤ 50 ms and ≥ 1000× faster than solve_ivp.
The solve_ivp run integrates the same LTI equations (same M, D, K, same forcing lines) from the static
state until the transients have decayed to 1e-3 (t = 7/min decay rate) plus the same output window.
"""
from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from mbs import api
from mbs.model.config import loads
from mbs.solvers.fourier import excitation_lines, frequency_response
from mbs.solvers.static import static_solution
from mbs.solvers.modal import run_modal


def fourier_once(system):
    q0 = static_solution(system)
    return frequency_response(system, excitation_lines(system, q0))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="rigid", choices=("rigid", "reduced"))
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--ivp-max-s", type=float, default=None, help="cap the simulated time of solve_ivp")
    a = ap.parse_args()
    cfg = loads(f'[case]\nmodel = "{a.case}"\n')
    system = api.build_system(cfg)
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        X = fourier_once(system)
        times.append(time.perf_counter() - t0)
    t_f = statistics.median(times)
    print(f"model: {a.case} case, {system.n} DOFs, {len(X.freqs)} excitation lines")
    print(f"Fourier steady state: median {t_f * 1e3:.2f} ms over {a.repeat} runs")

    md = run_modal(system)
    decay = min(-md.eigenvalues.real[md.natural_frequencies_Hz > 1e-6])
    window = cfg.solver.n_mesh_periods / system.frequencies_Hz["f1"]
    t_end = 7.0 / decay + window
    if a.ivp_max_s:
        t_end = min(t_end, a.ivp_max_s)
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
    full = 7.0 / decay + window
    scale = full / t_end
    print(f"solve_ivp (Radau, rtol 1e-6): {t_ivp:.2f} s for {t_end:.3f} s simulated ({sol.t.size} steps, "
          f"status {sol.status}); settling needs {full:.3f} s -> {t_ivp * scale:.1f} s estimated")
    print(f"ratio solve_ivp / Fourier: {t_ivp * scale / t_f:.0f}x  (target >= 1000x); Fourier target <= 50 ms: "
          f"{'met' if t_f <= 0.05 else 'NOT met'}")


if __name__ == "__main__":
    main()
