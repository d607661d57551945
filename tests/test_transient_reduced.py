"""Full coupled model on the coarse default reduced case (``reduced_case.default_case``): the Exudyn
transient (inertial frame, the case condensed exactly inside each generalized-α step) against the
exact periodic steady state (:func:`mbs.solvers.exact.run_periodic`: harmonic balance keeping
ΔK·ΔX and the exact carrier-journal law — the right reference; the paper's Fourier method drops
ΔK·ΔX and is ~50 % off on the carrier journals, see ``test_transient_full.py``).

Windows, and why they are the shortest honest ones:

* start ON the exact periodic state at t = 0 (q, q̇ from its line spectrum).  The slowest modes of
  this model decay with τ up to 0.34 s (the drive torsion at 1.3 Hz and the isolator-locked case
  modes, ζ up to ~20): from the static state, or from the Fourier state (which lacks the DC part of
  ΔK·ΔX), they would need > 1.5 s of simulated time (~10 min here).  Started on the exact state,
  a difference between the two models is a deviation that grows from zero; the drift check (second
  half of the record vs the first) is what would show a slow one;
* settle 10 ms: the generalized-α discretisation (phase error ≈ (ωh)²/12 ≈ 3.6e-4 per mesh cycle at
  96 steps per differential mesh period) moves the numerical orbit slightly off the exact one; that
  transient lives in the mesh modes (ζ = 0.05 at 460–1500 Hz, τ ≤ 7 ms);
* record 80 differential mesh periods (41 ms, 22 encased mesh periods: whole periods of both stages
  for the LSC), both solutions compared on the same samples.

Measured 2026-12-17 (2-core machine) on the model with the carrier tilting on its journals and the
supports referenced to the case: exact solver 65 fixed-point + GMRES iterations to a relative change of
9.4e-7 (5632 lines, time-domain residual 1.3e-4), transient ~5.5 s (9547 steps).  Relative differences
of the transient to the exact solution:

=======================  =============
bearing RMS |F|          rel. diff
=======================  =============
planet_diff_1..3         ≤ +1.8e-5
planet_enc_1..5          ≤ +3.0e-6
input (carrier journal)  +5.5e-5
output (carrier journal) +3.5e-4
LSC differential         −4.3e-5
LSC encased              −1.4e-5
=======================  =============

(on the earlier model, without the tilt, the carrier journals differed by up to 1.1e-3: the exact answer
there moved by ~0.5 % between stopping points of the exact solver)
so within the issue's 1 % by orders of magnitude (the remaining differences are the step: 96 steps
per mesh period, see the table in :mod:`mbs.solvers.transient`).
"""
from __future__ import annotations

import time

import numpy as np
import pytest

from conftest import assert_lsc_close
from mbs.post.metrics import lsc_rel_diff
from mbs import api
from mbs.model.config import loads
from mbs.solvers.response import Response
from mbs.post.results import Results

pytest.importorskip("reduced_case")

SETTLE_S = 0.01
N_PERIODS = 80
EXACT_TOL = 1e-6


@pytest.fixture(scope="module")
def reduced():
    cfg = loads('[case]\nmodel = "reduced"\n')
    return cfg, api.build_system(cfg)


def _rel(a, b):
    return a / b - 1.0


@pytest.mark.slow    # 214 s measured, 204 s of it the exact solver; the transient is 5 s
def test_full_model_reduced_case_transient_vs_exact_periodic(reduced):
    from mbs.solvers.exact import run_periodic
    from mbs.solvers.transient import TransientOptions, run_transient
    cfg, s = reduced
    assert s.train.case is not None
    t0 = time.perf_counter()
    # tol: relative change of the line amplitudes; 1e-6 is four orders below the 1 % compared here
    # (the default 1e-9 did not converge within 200 iterations on this case: change 3.7e-8 after 700 s)
    ex = run_periodic(s, t=np.zeros(1), tol=EXACT_TOL)
    t_exact = time.perf_counter() - t0
    X = ex.lines
    t0 = time.perf_counter()
    # six steps per sample (192 per mesh period): the per-planet LSC − 1 of the differential external meshes is
    # ~3e-3 and each is one period's peak, sampled 32 times a period: at the default 96 steps the transient moves
    # it by 1.8 % of itself (3e-5 of the LSC), at 192 by 1.0 %; B − 1 agrees to 0.23 %
    r = run_transient(s, TransientOptions(n_periods=N_PERIODS, initial="exact", initial_lines=X, settle=SETTLE_S,
                                          steps_per_sample=6))
    t_tr = time.perf_counter() - t0
    assert r.meta["case_coupling"] == "condensed" and r.meta["condensed_case_dofs"] > 0
    tr = Results.from_response(r)
    ref = Results.from_response(Response(s, r.t, X.evaluate(r.t), X.derivative().evaluate(r.t), ex.q_static,
                                         "exact", meta=dict(ex.meta)))
    print(f"\nexact solver: {ex.meta.get('iterations')} iterations, relative change {ex.meta.get('relative_change'):.1e}, "
          f"time-domain residual {ex.meta.get('time_domain_residual'):.1e}, {ex.meta.get('n_lines')} lines")
    print(f"reduced case: {s.n} DOFs; exact solver {t_exact:.1f} s, transient {t_tr:.1f} s "
          f"({r.meta['steps']} steps, {r.meta['us_per_step']:.0f} µs/step incl. post-processing)")
    print("bearing RMS |F| [N]: transient / exact / rel. diff")
    worst = 0.0
    for name in ref.bearing:
        a, b = tr.rms_resultant(name), ref.rms_resultant(name)
        worst = max(worst, abs(_rel(a, b)))
        print(f"  {name:15s} {a:12.2f} {b:12.2f} {_rel(a, b):+.2e}")
    for st in ("differential", "encased"):
        a, b = tr.lsc(st)["B"], ref.lsc(st)["B"]
        print(f"  LSC {st:12s} {a:.6f} {b:.6f} B − 1 {lsc_rel_diff(a, b):+.2e}")
    for name in ref.bearing:
        assert tr.rms_resultant(name) == pytest.approx(ref.rms_resultant(name), rel=1e-2), name
    for st in ("differential", "encased"):
        assert_lsc_close(tr.lsc(st)["B"], ref.lsc(st)["B"], 1e-2, st)
        for kind in ("external", "internal"):
            assert_lsc_close(tr.lsc(st)[kind], ref.lsc(st)[kind], 2e-2, f"{st} {kind}")      # see above
    # no drift: the transient does not walk away from the exact orbit during the record
    half = len(r.t) // 2
    for name in ref.bearing:
        d = tr.bearing[name] - ref.bearing[name]
        scale = np.sqrt(np.mean(np.sum(ref.bearing[name] ** 2, axis=0)))
        e1 = np.sqrt(np.mean(np.sum(d[:, :half] ** 2, axis=0))) / scale
        e2 = np.sqrt(np.mean(np.sum(d[:, half:] ** 2, axis=0))) / scale
        assert e2 <= 2.0 * e1 + 1e-4, (name, e1, e2)
