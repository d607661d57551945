"""Full coupled model: Exudyn transient (inertial frame) vs the exact periodic steady state and the
Fourier steady state, and where the paper's method causes the difference.

Reference: the exact periodic solver (:mod:`mbs.solvers.exact`: harmonic balance of the SAME linear
system keeping ΔK_m(t)·ΔX(t) and the bearing law as the system writes it).  The transient (an
independent integration in the inertial frame, the carrier really turning, its tilt a 3D Exudyn
rigid body) must agree with it under either bearing law; the Fourier solution (which drops ΔK·ΔX,
Eq. 27) does not where ΔK·ΔX matters.  Measured on the rigid-case baseline (40 differential mesh
periods, exact law): input-journal RMS transient 2542 N, Fourier 3888 N; differential LSC B 1.0030 vs
1.1337, so dropping ΔK·ΔX is what moves the differential-stage LSC and the carrier-journal forces.
"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import assert_lsc_close, rigid_system
from mbs.post.metrics import lsc_rel_diff
from mbs import api
from mbs.model.config import loads
from mbs.solvers.response import Response
from mbs.post.results import Results
from mbs.solvers.fourier import run_fourier
from mbs.solvers.static import static_state
from mbs.solvers.exact import solve_periodic
from mbs.solvers.transient import TransientOptions, run_transient

PAPER_LAW = '[coupling]\ncarrier_bearing_coupling = "paper"\n'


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


def test_static_state_reproduced_in_carrier_frame_with_case():
    """No excitation (constant stiffness, no errors, no gravity): the static state is an equilibrium.
    With the exact bearing law it is periodic in carrier coordinates (the synthetic case's bores sit off
    centre in the fixed frame under the encased reactions, so the turning carrier follows them around);
    with Eq. 5 it is constant.  The Exudyn run in the inertial frame (carrier turning, planets orbiting,
    case attached), converted back to the carrier frame, stays on it: 1e-6 of its largest value."""
    for law in ("paper", "exact"):
        cfg = loads('[case]\nmodel = "rigid"\n[operating]\ngravity = "0 m/s**2"\n[mesh]\nharmonics = 0\n'
                    '[errors]\neccentricity = false\npin_position_error = "0 m"\n'
                    f'[coupling]\ncarrier_bearing_coupling = "{law}"\n')
        s = api.build_system(cfg, case=synthetic_case())
        ic = [s.index(n) for n in s.dof_names if n.startswith("case.")]
        X = static_state(s)
        r = run_transient(s, TransientOptions(n_periods=10, initial="exact", initial_lines=X, settle=0.0,
                                              newton_rel_tol=1e-10, newton_abs_tol=1e-6))
        ref = X.evaluate(r.t)
        dev = np.abs(r.q - ref).max(axis=1)
        assert dev.max() < 1e-6 * np.abs(ref).max(), (law, s.dof_names[int(np.argmax(dev))])
        assert np.abs(ref[ic]).max() > 0 and dev[ic].max() < 1e-6 * np.abs(ref[ic]).max()
        cHV = [s.index("c.H"), s.index("c.V")]
        fH = abs(s.Omega) / (2 * np.pi)
        turning = np.abs(X.amps[np.isclose(X.freqs, fH)][:, cHV]).max(initial=0.0)   # the offset turning at fH
        assert (turning > 0.5 * np.abs(X.split_dc()[0][cHV]).max()) if law == "exact" else turning == 0.0, law
    # the carrier really turned: its inertial angle advanced by Ω·t
    assert r.t[-1] * s.Omega > 0.05


@pytest.mark.slow
def test_full_model_transient_vs_exact_and_the_cause_of_the_fourier_difference():
    """Transient = exact periodic steady state within 2e-3 (bearing RMS, LSC) for both bearing laws;
    the Fourier solution departs from it where ΔK·ΔX matters (differential LSC > 5 %, carrier journals
    > 10 %) and agrees on the planet bearings (dominated by their static load) within 1 %."""
    rms = {}
    for law, extra in (("exact", ""), ("paper", PAPER_LAW)):
        _cfg, s = rigid_system(extra)
        X = solve_periodic(s, tol=1e-8).X
        tr = Results.from_response(run_transient(s, TransientOptions(n_periods=40, initial="exact", initial_lines=X,
                                                                 settle=0.02)))
        t = tr.t
        ex = Results.from_response(Response(s, t, None, None, X.split_dc()[0], "exact", lines=X))
        fo = Results.from_response(run_fourier(s, t=t))
        print(f"\n{law} law: bearing RMS |F| [N]: transient / exact / Fourier")
        for name in fo.bearing:
            print(f"  {name:15s} {tr.rms_resultant(name):10.1f} {ex.rms_resultant(name):10.1f} "
                  f"{fo.rms_resultant(name):10.1f}")
            assert tr.rms_resultant(name) == pytest.approx(ex.rms_resultant(name), rel=2e-3), (law, name)
        for st in ("differential", "encased"):
            print(f"  LSC {st}: {tr.lsc(st)['B']:.4f} {ex.lsc(st)['B']:.4f} {fo.lsc(st)['B']:.4f}")
            assert_lsc_close(tr.lsc(st)["B"], ex.lsc(st)["B"], 1e-2, f"{law} {st}")
        assert abs(lsc_rel_diff(fo.lsc("differential")["B"], ex.lsc("differential")["B"])) > 1.0
        assert abs(fo.rms_resultant("input") / ex.rms_resultant("input") - 1) > 0.1
        for name in [n for n in fo.bearing if n.startswith("planet")]:
            assert ex.rms_resultant(name) == pytest.approx(fo.rms_resultant(name), rel=1e-2)
        rms[law] = ex.rms_resultant("input")
    d_law = abs(rms["exact"] / rms["paper"] - 1)
    print(f"  carrier-journal law (exact vs Eq. 5) on the input journal's RMS: {d_law:.3%}")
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
