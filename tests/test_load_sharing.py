"""Load sharing: equal for a symmetric error-free train, raised by a planet position error."""
import dataclasses

import numpy as np
import pytest

from mbs import api
from mbs.model.config import LumpedStage, loads
from mbs.post.results import Results, load_sharing
from mbs.solvers.fourier import run_fourier

from conftest import ISOTROPIC_CARRIER_JOURNALS, RIGID

def symmetric(pin_error_um: float = 0.0) -> str:
    return RIGID + f"""
[operating]
gravity = 0
[errors]
eccentricity = false
pin_position_error = "{pin_error_um} um"
transmission_error = false
[mesh]
phasing = "in_phase"
[solver]
n_mesh_periods = 60
""" + ISOTROPIC_CARRIER_JOURNALS


def test_symmetric_error_free_train_shares_load_equally():
    """No errors, no gravity, in-phase meshes: every planet sees the same force history, LSC = 1 to
    solver precision (1e-9) in both stages."""
    cfg = loads(symmetric())
    res = api.run(cfg)
    for st in ("differential", "encased"):
        lsc = res.lsc(st)
        assert lsc["B"] == pytest.approx(1.0, abs=1e-9)
        assert np.allclose(lsc["external"], 1.0, atol=1e-9) and np.allclose(lsc["internal"], 1.0, atol=1e-9)


def test_pin_position_error_raises_lsc_of_the_encased_stage():
    base = api.run(loads(symmetric())).lsc("encased")["B"]
    errs = [api.run(loads(symmetric(e))).lsc("encased")["B"] for e in (2, 5)]
    assert base == pytest.approx(1.0, abs=1e-9)
    assert 1.0 < errs[0] < errs[1]           # grows with the error
    assert errs[1] - 1 > 2.0 * (errs[0] - 1)  # roughly in proportion (static part linear in the error)


def test_three_planet_floating_sun_compensates_pin_error_statically():
    """With a floating sun and 3 planets the static loads stay equal (statically determinate)."""
    p = dataclasses.replace(LumpedStage(), n_planets=3, sun_torque=100.0, k_bearing_sun=0.0,
                            k_torsion_carrier=1e9, pin_position_errors=(20e-6, 0.0, 0.0))
    from mbs.model.lumped import build_lumped_stage
    from mbs.model.system import assemble
    from mbs.solvers.static import static_solution
    s = assemble(build_lumped_stage(p))
    q = static_solution(s)
    P = [m.k_mean * (m.w @ q) for m in s.meshes if m.kind == "external"]
    assert np.ptp(P) < 1e-9 * np.mean(P)


def test_load_sharing_definition_per_period():
    t = np.arange(1000) / 100.0          # 10 periods at f = 1 Hz, 100 samples each
    P = np.vstack([1 + 0.1 * np.sin(2 * np.pi * t), np.ones_like(t), np.ones_like(t)])
    b = load_sharing(P, t, 1.0)
    assert b.shape == (3, 9)             # the last, incomplete period is dropped
    assert b[0].max() == pytest.approx(3 * 1.1 / 3.1, rel=1e-3)
