"""Full coupled model: Exudyn transient (inertial frame) vs the Fourier steady state, and where
the paper's LTI approximation causes the difference.

Reference for the cause: a harmonic-balance iteration of the SAME linear system keeping
ΔK_m(t)·ΔX(t) (exact products of line spectra, :class:`mbs.lines.Lines`), with the carrier
journals as the linear system writes them (paper Eq. 5).  The transient run with the same
journal law (``carrier_bearings="paper"``) must agree with it; the Fourier solution (which drops
ΔK·ΔX) does not.  Measured on the rigid-case baseline (40 differential mesh periods):

=====================  ==========  ==========  ==============
quantity               transient   Fourier     HB (ΔK·ΔX)
=====================  ==========  ==========  ==============
rp1 max force [N]      21 144      25 829      21 143
input bearing RMS [N]  1 512       2 102       1 511
LSC differential B     1.0039      1.117       1.0039
=====================  ==========  ==========  ==============

so dropping ΔK·ΔX (Eq. 27) is what moves the differential-stage LSC and the carrier-journal
forces; the exact fixed-frame journal law changes the carrier journals by a further few 0.1 %.
"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import rigid_system
from mbs import api
from mbs.config import loads
from mbs.lines import Lines
from mbs.response import Response
from mbs.results import Results
from mbs.solvers.fourier import excitation_lines, frequency_response, run_fourier, static_solution
from mbs.solvers.transient import TransientOptions, run_transient, transient_results


def harmonic_balance_with_dk_dx(s, iterations=6, prune=1e-7):
    """Steady state of M q̈ + D q̇ + (K + ΔK(t)) q = F(t) by fixed-point iteration on line spectra."""
    q0 = static_solution(s)
    F0 = excitation_lines(s, q0)
    X = frequency_response(s, F0)
    dc = np.zeros(s.n)
    for _ in range(iterations):
        extra = Lines.zero((s.n,))
        for m in s.meshes:
            _, dk = m.stiffness_lines().split_dc()
            extra = extra + dk.times(Lines(X.freqs, X.amps @ m.w)).scale(-m.w)
        dc, ac = extra.split_dc()
        rhs = F0 + ac
        a = np.abs(rhs.amps).max(axis=1)
        keep = a > prune * a.max()
        X = frequency_response(s, Lines(rhs.freqs[keep], rhs.amps[keep]))
    return q0 + np.linalg.solve(s.K, dc), X


def synthetic_case(n_modes=3, seed=0):
    """A small CaseSuperelement on the masters mbs uses (in, out, m1..m5), SPD M, K, C."""
    from reduced_case.superelement import CaseSuperelement
    masters = ["in", "out"] + [f"m{j}" for j in range(1, 6)]
    names = [f"{m}.{d}" for m in masters for d in ("X", "Y", "Z", "RX", "RY", "RZ")]
    names += [f"mode_{k}" for k in range(1, n_modes + 1)]
    n = len(names)
    rng = np.random.default_rng(seed)
    B = rng.standard_normal((n, n)) / np.sqrt(n)
    K = np.diag(np.full(n, 2e9)) + 2e8 * (B @ B.T)
    M = np.diag(np.full(n, 80.0)) + 5.0 * np.eye(n)
    C = 2e-5 * K + 5.0 * M
    return CaseSuperelement(tuple(names), M, K, C, master_names=tuple(masters), master_xyz=np.zeros((len(masters), 3)))


def test_static_deflection_reproduced_in_carrier_frame_with_case():
    """No excitation (constant stiffness, no errors, no gravity): the rotating-frame model is static.
    The Exudyn run in the inertial frame (carrier turning, planets orbiting, case attached)
    converted back to the carrier frame stays at X̄, case DOFs included.

    The synthetic case couples its bores, so the encased planets' reactions move the carrier's
    journal housings and the carrier centre sits off-centre in X̄ (c.H, c.V ≈ 1e-7 m).  The
    rotating-frame model holds it there with the fixed-frame journals acting in the carrier frame
    (Eq. 5); the exact law sees a fixed-frame offset, i.e. one that turns in the carrier frame, so
    X̄ is reproduced exactly with the Eq. 5 law, and to within that offset with the exact law."""
    cfg = loads('[case]\nmodel = "rigid"\n[operating]\ngravity = "0 m/s**2"\n[mesh]\nharmonics = 0\n'
                '[errors]\neccentricity = false\npin_position_error = "0 m"\n')
    s = api.build_system(cfg, case=synthetic_case())
    ic = [s.index(n) for n in s.dof_names if n.startswith("case.")]
    assert ic
    q0 = None
    for law in ("paper", "exact"):
        r = run_transient(s, TransientOptions(n_periods=10, initial="static", settle=0.0, carrier_bearings=law,
                                              newton_rel_tol=1e-10, newton_abs_tol=1e-6))
        q0 = r.q_static
        dev = np.abs(r.q - q0[:, None]).max(axis=1)
        if law == "paper":
            assert dev.max() < 1e-6 * np.abs(q0).max(), s.dof_names[int(np.argmax(dev))]
            assert np.abs(q0[ic]).max() > 0 and dev[ic].max() < 1e-6 * np.abs(q0[ic]).max()
        else:
            c_off = np.hypot(q0[s.index("c.H")], q0[s.index("c.V")])
            assert c_off > 0 and dev.max() < 1.0 * c_off
    # the carrier really turned: its inertial angle advanced by Ω·t
    assert r.t[-1] * s.Omega > 0.05


def test_full_model_transient_vs_fourier_and_the_lti_cause():
    cfg, s = rigid_system()
    runs = {}
    for law in ("exact", "paper"):
        r = run_transient(s, TransientOptions(n_periods=40, initial="fourier", settle=0.02, carrier_bearings=law))
        runs[law] = transient_results(r)
    t = runs["exact"].t
    fo = Results.from_response(run_fourier(s, t=t))
    qh0, X = harmonic_balance_with_dk_dx(s)
    hb = Results.from_response(Response(s, t, qh0[:, None] + X.evaluate(t), X.derivative().evaluate(t), qh0, "hb"))
    ex, pa = runs["exact"], runs["paper"]
    rows = []
    for name in fo.bearing:
        rows.append((name, ex.rms_resultant(name), pa.rms_resultant(name), hb.rms_resultant(name), fo.rms_resultant(name)))
    print("\nbearing RMS |F| [N]: transient exact / transient paper-law / HB(ΔK·ΔX) / Fourier")
    for r_ in rows:
        print(f"  {r_[0]:15s} {r_[1]:10.1f} {r_[2]:10.1f} {r_[3]:10.1f} {r_[4]:10.1f}  exact vs Fourier {r_[1] / r_[4] - 1:+.2%}")
    for st in ("differential", "encased"):
        print(f"  LSC {st}: {ex.lsc(st)['B']:.4f} {pa.lsc(st)['B']:.4f} {hb.lsc(st)['B']:.4f} {fo.lsc(st)['B']:.4f}")
    # 1. the transient with the paper's journal law IS the periodic solution of the linear system
    for name, _, p, h, _f in rows:
        assert p == pytest.approx(h, rel=2e-3), name
    for st in ("differential", "encased"):
        assert pa.lsc(st)["B"] == pytest.approx(hb.lsc(st)["B"], rel=2e-3)
    # 2. the Fourier solution departs from it where ΔK·ΔX matters (differential stage, carrier journals)
    assert abs(fo.lsc("differential")["B"] / hb.lsc("differential")["B"] - 1) > 0.05
    assert abs(fo.rms_resultant("input") / hb.rms_resultant("input") - 1) > 0.1
    # ... while the planet bearings (dominated by the static load) agree within 1 %
    for name in [n for n in fo.bearing if n.startswith("planet")]:
        assert ex.rms_resultant(name) == pytest.approx(fo.rms_resultant(name), rel=1e-2)
    # 3. the exact fixed-frame law of the carrier journals is a separate, small effect here
    d_law = abs(ex.rms_resultant("input") / pa.rms_resultant("input") - 1)
    print(f"  carrier-journal law (exact vs Eq. 5) on input RMS: {d_law:.3%}")
    assert d_law < 0.05


def test_condensed_case_equals_full_case():
    """The case DOFs that no bearing touches, integrated inside each generalized-α step
    (exudyn_model.CaseCondensation: their Schur complement on the bores), give the discrete solution
    of the full model (every case DOF an Exudyn coordinate) to the Newton tolerance: through the
    force-mode user function, and in prestep mode both as a linear element whose force vector is set
    per step from the replicated u-predictor (case_force="linear", the default) and through its own
    force user function (case_force="user").  Chunks of 250 steps: the restarts (initial
    accelerations, a_alg reset) are part of what is compared."""
    cfg = loads('[case]\nmodel = "rigid"\n')
    s = api.build_system(cfg, case=synthetic_case())
    runs = {}
    variants = (("full", "force", "linear"), ("condensed", "force", "linear"), ("condensed", "prestep", "linear"),
                ("condensed", "prestep", "user"))
    for cpl, mode, cf in variants:
        r = run_transient(s, TransientOptions(n_periods=3, initial="fourier", settle=0.0, case_coupling=cpl,
                                              coupling=mode, case_force=cf, newton_rel_tol=1e-9, newton_abs_tol=1e-4,
                                              chunk_steps=250))
        assert r.meta["case_coupling"] == cpl
        runs[cpl, mode, cf] = r.q
    assert r.meta["condensed_case_dofs"] > 0
    a = runs["full", "force", "linear"]
    dyn = np.abs(a - a[:, :1]).max(axis=1)
    for key in variants[1:]:
        assert np.all(np.abs(a - runs[key]).max(axis=1) <= 1e-7 * dyn + 1e-15), key
    # the two prestep forms of the condensed case: the same step equations, the same Jacobian
    b = runs["condensed", "prestep", "user"]
    assert np.all(np.abs(b - runs["condensed", "prestep", "linear"]).max(axis=1) <= 1e-8 * dyn + 1e-15)


def test_batched_operator_equals_force():
    """The time-varying force as f(t) − L(t)·[q; q̇] on its sparsity pattern (what the Exudyn force
    evaluates) equals InertialModel.force, at constant speed and during a run-up."""
    from mbs.solvers.inertial import build_inertial_model
    from mbs.solvers.transient import runup_profile
    cfg, s = rigid_system()
    rng = np.random.default_rng(3)
    for ratio in (None, runup_profile(0.02, 0.2)):
        m = build_inertial_model(s, speed_ratio=ratio)
        nu = m._nu
        ts = np.array([0.0, 1.3e-3, 7.1e-3, 0.3141])
        vals, f = m.operator_values(ts)
        for b, t in enumerate(ts):
            q, v = 1e-5 * rng.standard_normal(m.lay.ne), 1e-3 * rng.standard_normal(m.lay.ne)
            L = np.zeros(nu * 2 * nu)
            L[m._op_pattern] = vals[b]
            F = m.force(t, q, v)[:nu]
            np.testing.assert_allclose(f[b] - L.reshape(nu, 2 * nu) @ np.concatenate([q[:nu], v[:nu]]), F,
                                       rtol=0, atol=1e-11 * np.abs(F).max())
