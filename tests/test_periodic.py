"""Exact periodic steady state (harmonic balance of the LPTV system) against independent references."""
import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mbs import api
from mbs.model.config import LumpedStage, loads
from mbs.model.lumped import build_lumped_stage
from mbs.model.elements import Bearing, Body, GearTrain
from mbs.post.results import Results
from mbs.solvers.exact import PeriodicModel, run_periodic, solve_periodic
from mbs.model.system import assemble

from conftest import ISOTROPIC_CARRIER_JOURNALS, RIGID, assert_lsc_close


@pytest.mark.slow
def test_harmonic_balance_equals_long_time_integration_of_the_periodic_system():
    """Single stage with a 20 % mesh-stiffness harmonic (strong parametric coupling ΔK·ΔX): integrate the
    LPTV equations with solve_ivp from rest until the transient has decayed (e^-18), compare two mesh
    periods with the harmonic-balance solution.  Tolerance 1e-4 relative to the dynamic amplitude."""
    p = dataclasses.replace(LumpedStage(), n_planets=3, sun_torque=300.0, sun_speed=500.0, carrier_speed=40.0,
                            stiffness_harmonic=0.2, mesh_damping_ratio=0.1, ring_phase=0.25, k_torsion_carrier=1e8,
                            pin_position_errors=(4e-6, 0.0, -1e-6))
    s = assemble(build_lumped_stage(p))
    s.Cb = s.Cb + 2e-4 * s.Kb
    sol = solve_periodic(s, tol=1e-12)
    pm = PeriodicModel.of(s)
    F = s.forces + s.mesh_rhs_lines(None)
    n = s.n
    Minv = np.linalg.inv(s.M)

    def rhs(t, y):
        K, D = pm.stiffness_at(t)
        Ft = F.evaluate(np.array([t]))[:, 0]
        return np.concatenate([y[n:], Minv @ (Ft - D @ y[n:] - K @ y[:n])])

    from mbs.solvers.modal import modes_of
    decay = min(-modes_of(s.M, s.D, s.K, s.dof_names).eigenvalues.real)
    T = 1.0 / s.meshes[0].f_mesh
    t_end = (math.ceil(18.0 / decay / T) + 2) * T
    t_eval = t_end - 2 * T + np.linspace(0, 2 * T, 101)
    y0 = np.concatenate([sol.X.split_dc()[0], np.zeros(n)])
    ivp = solve_ivp(rhs, (0, t_end), y0, method="DOP853", rtol=1e-11, atol=1e-16, t_eval=t_eval)
    q_hb = sol.X.evaluate(t_eval)
    dyn = np.abs(q_hb - q_hb.mean(axis=1, keepdims=True)).max()
    err = np.abs(ivp.y[:n] - q_hb).max()
    assert err < 1e-4 * dyn, f"{err:.3g} vs dynamic amplitude {dyn:.3g}"
    assert sol.residual < 1e-8


def _rotating_body_on_fixed_bearing(law="exact"):
    """One carrier-frame body (the carrier, turning at Ω) on an anisotropic, cross-coupled fixed-frame bearing."""
    W = 30.0
    body = Body("c", "carrier", mass=50.0, inertia=1.0, r_ref=0.1, torsion=False)
    K = np.array([[4e7, 1.5e7], [-2e7, 7e7]])
    C = np.array([[3e4, 5e3], [5e3, 6e4]])
    br = Bearing("output", "c", None, np.zeros(2), K, C, "fixed")
    tr = GearTrain([body], [], [br], [], [], [], carrier_speed=W, gravity=9.81, centrifugal=False,
                   frequencies_Hz={"fH": W / 2 / math.pi}, frame_coupling=law)
    return assemble(tr), K


def test_exact_frame_coupling_reproduces_fixed_frame_statics():
    """In the fixed frame a body on a bearing under gravity sits still: u = K⁻¹(−M g e_Y) and the bearing
    carries exactly M·g.  In carrier-frame coordinates that is a rotating offset, which the paper's LTI
    coupling gets wrong and the exact law gets right (to solver precision) — in the exact periodic solver
    and in the frame-exact line solve of the Fourier method alike."""
    from mbs.solvers.fourier import run_fourier
    s, K = _rotating_body_on_fixed_bearing()
    t = np.linspace(0, 0.4, 400)
    for r in (run_periodic(s, t=t), run_fourier(s, t=t)):
        F = Results.from_response(r).bearing["output"]
        np.testing.assert_allclose(F[0], 0.0, atol=1e-6 * 50 * 9.81)
        np.testing.assert_allclose(F[1], -50 * 9.81, rtol=1e-9)
        # fixed-frame displacement R(Ωt)·x is the static deflection
        x = r.q[[s.index("c.H"), s.index("c.V")]]
        c, sn = np.cos(s.Omega * r.t), np.sin(s.Omega * r.t)
        X = np.vstack([c * x[0] - sn * x[1], sn * x[0] + c * x[1]])
        np.testing.assert_allclose(X, np.linalg.solve(K, [0.0, -50 * 9.81])[:, None] * np.ones_like(r.t), rtol=1e-8,
                                   atol=1e-15)
    # the paper's Eq. 5: the same gravity gives a bearing force turning at fH instead
    sp, _ = _rotating_body_on_fixed_bearing("paper")
    Fp = Results.from_response(run_fourier(sp, t=t)).bearing["output"]
    assert np.ptp(Fp[1]) > 0.5 * 50 * 9.81


@pytest.fixture(scope="module")
def compare_rigid():
    cfg = loads(RIGID + "[solver]\nn_mesh_periods = 300\n[operating]\ngravity = 0\n[errors]\neccentricity = false\n"
                + ISOTROPIC_CARRIER_JOURNALS)
    s = api.build_system(cfg)
    pa = api.run(cfg, system=s)
    ex = Results.from_response(run_periodic(s, n_periods=300))
    return pa, ex


def test_exact_and_paper_method_agree_where_theory_says_they_should(compare_rigid):
    """Without gravity and eccentricities the carrier journals are nearly unloaded dynamically, so the
    frame-coupling approximation hardly matters, and ΔK·ΔX is second order (|Δk|/k ≈ 2.7 %): planet bearing
    RMS within 0.1 %; the dynamic quantity B − 1 moves by the relative size of that term, |Δk|/k, so within
    5 % (measured: differential 2.2 % of B − 1 = 2.6e-5, encased 0.07 %)."""
    pa, ex = compare_rigid
    for b in ("planet_diff_1", "planet_enc_1", "planet_enc_3"):
        assert ex.rms_resultant(b) == pytest.approx(pa.rms_resultant(b), rel=1e-3)
    for st in ("differential", "encased"):
        assert_lsc_close(ex.lsc(st)["B"], pa.lsc(st)["B"], 5e-2, st)
    assert ex.response.meta["time_domain_residual"] < 1e-8


def test_floquet_multipliers_of_the_baseline_are_inside_the_unit_circle():
    from mbs.solvers.exact import stability_report
    cfg = loads(RIGID)
    rep = stability_report(api.build_system(cfg))
    assert rep["stable"] and rep["lti_unstable"] == []
    # a stable periodic system's multipliers are e^{σT}: the slowest decay rate sets the largest one
    T1 = 1 / 1944.4022587013847
    assert rep["floquet_max_abs"]["differential_mesh"] == pytest.approx(math.exp(rep["lti_max_real_1_s"] * T1), rel=1e-3)


def test_unstable_configuration_is_reported_not_solved(tmp_path):
    """Strongly cross-coupled, lightly damped carrier journals (kxy = −kyx = 5e9 N/m): a growing whirl.
    `gearbox run` must refuse with a one-line message naming the mode, and write nothing."""
    from typer.testing import CliRunner
    from mbs.cli import app
    bad = "".join(f"""
[bearing_coefficients.{n}]
kxx = "1e8 N/m"
kxy = "5e9 N/m"
kyx = "-5e9 N/m"
kyy = "1e8 N/m"
cxx = "10 N*s/m"
cxy = 0
cyx = 0
cyy = "10 N*s/m"
""" for n in ("input", "output"))
    (tmp_path / "u.toml").write_text(RIGID + bad)
    r = CliRunner().invoke(app, ["run", str(tmp_path / "u.toml"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2, r.output
    err = [ln for ln in r.output.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and err[0].startswith("error: unstable: mode") and "Re λ" in err[0]
    assert not (tmp_path / "o").exists()


def test_a_line_set_that_does_not_close_is_refused_in_one_line():
    """The harmonic balance stops when its admitted lines outgrow the budget (a gearbox whose products do
    not decay: examples/gearbox_4x6 at 2400 r/min grows 10,832 lines in 15 steps), before the memory."""
    from mbs.solvers.exact import NotConverged, solve_periodic
    cfg = loads(RIGID + "[solver]\nn_mesh_periods = 20\n")
    with pytest.raises(NotConverged, match=r"line set grew to \d+ lines in \d+ admission steps .* use the fourier"):
        solve_periodic(api.build_system(cfg), max_lines=60)
