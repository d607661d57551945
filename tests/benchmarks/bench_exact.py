"""Exact periodic steady state on the reduced default case: time per steady state (issue 17: <= 10 s;
issue 29: <= 1 s quiet).

    python3 tests/benchmarks/bench_exact.py [--repeat 5] [--baseline] [--reference] [--case rigid|reduced]

``--reference``: also the harmonic balance as it was before issue 29 (tests/reference_harmonic.py) on the
same system in the same run, its median and the ratio.

Prints the median over ``--repeat`` runs of :func:`mbs.solvers.exact.solve_periodic` (system built once,
case shells cached), the line count, the GMRES residual and the time-domain residual, the CPU steal
during the runs, and with ``--baseline`` the previous algorithm (tests/benchmarks/_previous_periodic.py:
fixed point + Anderson on merged line spectra, then GMRES with a line solve per line and product) on the
same system in the same run, with the ratio and the largest relative difference of the bearing RMS and
LSC between the two on one window.

Measured 2026-12-18, reduced default (427 DOFs), 2 cores shared with two other test runs (load 2.2-4.0,
steal 1 %): new algorithm 3.5 s single runs, median of 3 14.1 s under the heaviest load (773-777 lines,
7-8 admission rounds, 1-5 GMRES products, time-domain residual 1.2e-8); the previous algorithm on the same
system 624 s in the same run (65 iterations, 5632 lines; 280 s in a quieter phase): ratio 44x; bearing RMS
and LSC of the two within 1.7e-4 (the previous one stopped at a relative change of 1e-6).
Measured 2026-12-18 02:35 on the quiet machine (load 1.3, steal 0.7 %), code of 6267e03: median 3.50 s
(min 3.27, max 3.78) over 5 runs; 779 lines, 13 steps, GMRES residual 4.6e-12, time-domain residual
1.2e-8: target met.
Measured 2026-12-22 (issue 29: the harmonic balance on 28 directions, the bearing-law preconditioner
factorised on its rank 12, balanced case modes), machine shared with two test runs: ``--reference`` at
load 3.4: median 1.02 s (min 0.88) vs 2.48 s for the pre-issue-29 harmonic balance on today's line
solver (2.4×); at load 5.5: 1.94 s vs 5.15 s (2.7×); interleaved with the code of d9479db at load ~6:
1.74–1.79 s vs 4.99–5.32 s (2.9×).  777 lines, 13 steps, GMRES residual 4.7e-12.  The 1 s target needs
a quiet machine (not measured quiet today).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402

from mbs import api  # noqa: E402
from mbs.model.config import loads  # noqa: E402
from mbs.solvers.response import Response  # noqa: E402
from mbs.post.results import Results  # noqa: E402
from mbs.solvers.exact import solve_periodic  # noqa: E402


def steal_s() -> float:
    with open("/proc/stat") as f:
        v = f.readline().split()
    return int(v[8]) / os.sysconf("SC_CLK_TCK") if len(v) > 8 else float("nan")


def figures(system, X, t):
    r = Results.from_response(Response(system, t, None, None, X.split_dc()[0], "exact", lines=X))
    out = {b: r.rms_resultant(b) for b in r.bearing}
    out.update(B_p=r.lsc("differential")["B"], B_m=r.lsc("encased")["B"])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--baseline", action="store_true", help="also run the previous algorithm once (minutes)")
    ap.add_argument("--reference", action="store_true", help="also the pre-issue-29 harmonic balance, same run")
    ap.add_argument("--case", default="reduced", choices=("rigid", "reduced"))
    a = ap.parse_args()
    cfg = loads(f'[case]\nmodel = "{a.case}"\n')
    system = api.build_system(cfg)
    t = np.arange(80 * 32) / (system.frequencies_Hz["f1"] * 32)
    from _machine import Machine
    solve_periodic(system)                 # the case modes are cached after the first build
    machine = Machine()
    times, s0 = [], steal_s()
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        sol = solve_periodic(system)
        times.append(time.perf_counter() - t0)
    steal = (steal_s() - s0) / max(sum(times), 1e-9)
    med = statistics.median(times)
    print(f"{a.case} case, {system.n} DOFs: exact steady state median {med:.2f} s (min {min(times):.2f}, max "
          f"{max(times):.2f}) over {a.repeat} runs; {len(sol.X.freqs)} lines, {sol.iterations} steps, GMRES residual "
          f"{sol.change:.1e}, time-domain residual {sol.residual:.1e}; CPU steal {100 * steal:.1f} %")
    if a.reference:
        import reference_harmonic
        import mbs.solvers.exact as ex
        fast = ex.solve_harmonic_balance
        ex.solve_harmonic_balance = reference_harmonic.solve_harmonic_balance
        tr = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            ex.solve_periodic(system)
            tr.append(time.perf_counter() - t0)
        ex.solve_harmonic_balance = fast
        print(f"reference path (before issue 29) in the same run: median {statistics.median(tr):.2f} s over "
              f"{a.repeat} runs -> ratio {statistics.median(tr) / med:.2f}x")
    print(machine.report())
    print(f"target <= 10 s: {'met' if med <= 10 else 'NOT met'}; issue 29 target <= 1 s: "
          f"{'met' if med <= 1 else 'NOT met'}")
    if a.baseline:
        import _previous_periodic as prev
        t0 = time.perf_counter()
        Xb, it = prev.solve(system, tol=1e-6)
        tb = time.perf_counter() - t0
        fa, fb = figures(system, sol.X, t), figures(system, Xb, t)
        diff = max(abs(fa[k] / fb[k] - 1) for k in fa)
        print(f"previous algorithm: {tb:.1f} s ({it} iterations, {len(Xb.freqs)} lines) -> ratio {tb / med:.0f}x; "
              f"largest relative difference of bearing RMS / LSC between the two: {diff:.1e}")


if __name__ == "__main__":
    main()
