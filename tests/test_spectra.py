"""Bearing-force line spectra and their split by origin (mbs.post.spectra)."""
import numpy as np
import pytest

from conftest import rigid_system
from mbs import api
from mbs.model.lines import Lines
from mbs.solvers.response import coupling_forces
from mbs.post.spectra import GROUPS, force_lines, line_group, rms_by_group, rotate_lines


def test_rotate_lines_is_the_carrier_rotation():
    rng = np.random.default_rng(0)
    f = np.array([0.0, 3.0, 17.5, 40.0])
    A = rng.standard_normal((4, 2)) + 1j * rng.standard_normal((4, 2))
    A[0] = A[0].real
    t = np.linspace(0, 1.3, 500)
    for W in (16.2, -7.0):
        x = Lines(f, A).evaluate(t)
        c, s = np.cos(W * t), np.sin(W * t)
        ref = np.vstack([c * x[0] - s * x[1], s * x[0] + c * x[1]])
        # Lines keeps frequencies to 1e-9 Hz: a phase error of 2π·1e-9·t, ~1e-8 of the amplitude here
        np.testing.assert_allclose(rotate_lines(f, A, W).evaluate(t), ref, atol=1e-7 * np.abs(ref).max())


@pytest.mark.parametrize("solver", ["fourier", "exact"])
def test_force_lines_equal_the_time_domain_law(solver):
    """Every bearing's force line spectrum, evaluated in time, is the force the results compute by the coupling
    law on the same response (carrier-frame planets rotated, the carrier journals' periodic law)."""
    cfg, s = rigid_system()
    r = api.run(cfg, solver=solver, system=s).response
    t = r.t[:400]
    sub = type(r)(s, t, None, None, r.q_static, r.solver, lines=r.lines)
    ref = coupling_forces(sub, s.bearings)
    for b in s.bearings:
        F = force_lines(sub, b).evaluate(t)
        np.testing.assert_allclose(F, ref[b.name], atol=1e-9 * np.abs(ref[b.name]).max(), err_msg=b.name)


def test_groups_add_in_quadrature_and_classify_by_origin():
    fq = {"f1": 1944.4, "f2": 538.3, "fH": 2.5756, "fp": 20.685, "fs1": 47.42, "fr1": 8.49, "fs2": 5.915, "fm": 9.124}
    g = line_group(np.array([0.0, 2.5756, 5.1512, 20.685, 100.0, 538.3, 538.3 + 2.5756, 2 * 1944.4 - 9.124,
                             1944.4 - 538.3]), fq)
    assert list(g) == ["static", "fH", "fH", "fp", "rotation other", "1xf2", "1xf2", "2xf1", "intermodulation"]
    F = Lines(np.array([0.0, 2.5756, 538.3, 1944.4]), np.array([[3.0, 4.0], [1.0, 0], [0, 2.0], [2.0, 2.0]], complex))
    rms = rms_by_group(F, fq)
    assert set(GROUPS) <= set(rms)
    assert rms["static"] == pytest.approx(5.0) and rms["1xf1"] == pytest.approx(2.0)
    assert sum(rms[k] ** 2 for k in GROUPS) == pytest.approx(rms["total"] ** 2)
    assert rms["total"] ** 2 == pytest.approx(25 + 0.5 + 2 + 4)
