"""Force transmitted to the foundation: static equilibrium, and the rigid case against Newton's law of the train."""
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
    weight = sum(b.weight_mass for b in system.train.bodies if b.translation) * cfg.operating.gravity
    for solver in ("exact", "fourier"):
        F = api.run(cfg, solver=solver, system=system).foundation
        np.testing.assert_allclose(F[1], -weight, rtol=1e-6)
        np.testing.assert_allclose(F[0], 0.0, atol=1e-6 * weight)
    paper = loads(quiet + '[coupling]\ncarrier_bearing_coupling = "paper"\n')
    Fp = api.run(paper, solver="fourier").foundation
    assert np.ptp(Fp[1]) > 0.05 * weight


def _train_momentum_rate(resp) -> np.ndarray:
    """Σ m·a over the train's translating bodies, global (Z, Y) [N], from the response's own DOF histories:
    a carrier-frame body's inertial acceleration is R(φ)[R_a(ẍ + 2ΩJẋ − Ω²x) − Ω²c] (its DOF axes R_a)."""
    from gearbox_base.frames import J2, rot
    system, W = resp.system, resp.system.Omega
    total = np.zeros((2, len(resp.t)))
    for b in system.train.bodies:
        if not b.translation:
            continue
        rows = np.zeros((2, system.n))
        rows[0, system.index(f"{b.name}.H")] = rows[1, system.index(f"{b.name}.V")] = 1.0
        x, v, a = (rot(b.axis_angle) @ resp.project(rows, k) for k in (0, 1, 2))
        if b.frame == "carrier":
            rel = a + 2 * W * (J2 @ v) - W ** 2 * (x + np.asarray(b.center, float)[:, None])
            cs, sn = np.cos(resp.phi), np.sin(resp.phi)
            a = np.vstack([cs * rel[0] - sn * rel[1], sn * rel[0] + cs * rel[1]])
        total += b.mass * a
    return total


def test_rigid_case_foundation_force_is_newtons_law_of_the_train():
    """Rigid case: everything the train does not keep in its own momentum goes to the foundation,
    F = W − Σ m·a (the elements' forces and the Fourier lines are not used to form the right side), at
    every instant of the window; its dynamic part is what the bearings put into the (rigid) case."""
    r = api.run(loads(RIGID + "[solver]\nn_mesh_periods = 100\n"))
    W = sum(b.weight_mass for b in r.response.system.train.bodies if b.translation) * r.response.system.train.gravity
    expected = np.array([[0.0], [-W]]) - _train_momentum_rate(r.response)
    scale = np.abs(r.foundation - r.foundation.mean(axis=1, keepdims=True)).max()
    assert np.abs(r.foundation - expected).max() < 1e-6 * scale
    assert scale > 100.0                                          # a dynamic force, not a static one


def test_reduced_case_reports_the_foundation_force():
    """Default reduced twin-layer case (cached after its first reduction, ~1-2 min cold): the superelement
    carries the foundation-force recovery, so the summary reports the force on the foundation.

    * Static state (over one carrier revolution, its mean): the force on the foundation (feet + elements to
      ground) is the force entering the support structure plus the case's own weight, straight down (1e-6):
      with the exact bearing law the carrier-frame members' weight reaches the foundation as the constant
      force it is, and the shells' weight reaches it through the isolators and the feet.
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
    g = cfg.operating.gravity
    weight = sum(b.weight_mass for b in system.train.bodies if b.translation) * g
    shells = case.mass_kg * g
    np.testing.assert_allclose(F.mean(axis=1), entering.mean(axis=1) + [0.0, -shells], rtol=0, atol=1e-6 * weight)
    assert entering[1].mean() == pytest.approx(-weight, rel=1e-6)
    assert F[1].mean() == pytest.approx(-(weight + shells), rel=1e-6)
    assert abs(F[0].mean()) < 1e-6 * weight
