"""Force transmitted to the foundation: static equilibrium and the rigid-case transmissibility."""
import numpy as np
import pytest

from mbs import api
from mbs.model.config import loads

from conftest import RIGID


def test_exact_solution_puts_the_whole_weight_on_the_foundation():
    """Gravity as the only load besides the torque (no errors, no stiffness harmonics): in the fixed frame
    nothing moves, so the exact solution's foundation force is the weight of every translating member,
    straight down, at every instant (1e-6) — from the exact periodic solver and from the Fourier method
    with the exact bearing law (its frame-exact line solve) alike.  The paper's Eq. 5 coupling turns the
    carrier's weight into a force rotating at fH instead — shown too."""
    quiet = RIGID + """[solver]
n_mesh_periods = 100
[errors]
eccentricity = false
pin_position_error = 0
[mesh]
harmonics = 0
"""
    cfg = loads(quiet)
    system = api.build_system(cfg)
    weight = sum(b.mass for b in system.train.bodies if b.translation) * cfg.operating.gravity
    for solver in ("exact", "fourier"):
        F = api.run(cfg, solver=solver, system=system).foundation
        np.testing.assert_allclose(F[1], -weight, rtol=1e-6)
        np.testing.assert_allclose(F[0], 0.0, atol=1e-6 * weight)
    paper = loads(quiet + '[coupling]\ncarrier_bearing_coupling = "paper"\n')
    Fp = api.run(paper, solver="fourier").foundation
    assert np.ptp(Fp[1]) > 0.05 * weight


def test_rigid_case_transmits_everything():
    r = api.run(loads(RIGID + "[solver]\nn_mesh_periods = 100\n"))
    s = r.summary()
    assert s["transmissibility"]["bearings_to_foundation_rms_dynamic"] == pytest.approx(1.0, rel=1e-12)
    assert s["foundation_force_N"]["rms_resultant"] > 0


def test_reduced_case_reports_the_foundation_force():
    """Default reduced twin-layer case (cached after its first reduction, ~1-2 min cold): the superelement
    carries the foundation-force recovery, so the summary reports the force on the foundation.

    * Static state (over one carrier revolution, its mean): the case superelement carries no weight of its
      own, so it is in equilibrium under the bearing and support forces; the force on the foundation (feet
      + elements to ground) equals the force entering the support structure to 1e-6, and its vertical part
      is the weight of every translating member of the train (1e-6): with the exact bearing law the
      carrier-frame members' weight reaches the foundation as the constant force it is.
    * Dynamic: the isolators transmit less than the rigid case (transmissibility 1)."""
    from mbs.post.results import foundation_force
    from mbs.solvers.static import static_response

    cfg = loads("[solver]\nn_mesh_periods = 10\nsamples_per_period = 8\n")
    system = api.build_system(cfg)
    case = system.train.case
    assert case is not None and case.foundation_K.shape == (3, case.n_dof)
    r = api.run(cfg, system=system)
    s = r.summary()
    assert s["foundation_force_N"].get("available", True) and s["foundation_force_N"]["method"].startswith("reduced case")
    T = s["transmissibility"]["bearings_to_foundation_rms_dynamic"]
    assert np.isfinite(T) and 0 < T < 1
    F, entering, _ = foundation_force(static_response(system))
    weight = sum(b.mass for b in system.train.bodies if b.translation) * cfg.operating.gravity
    np.testing.assert_allclose(F.mean(axis=1), entering.mean(axis=1), rtol=0, atol=1e-6 * weight)
    assert F[1].mean() == pytest.approx(-weight, rel=1e-6)
    assert abs(F[0].mean()) < 1e-6 * weight
