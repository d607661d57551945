"""Rigid-body (zero) modes are classified, not left to round-off.

A free rotation is a double zero of the state matrix; LAPACK splits it into two real roots of either
sign at ~√ε·max|λ| (6.1e-5 1/s seen on one machine: "UNSTABLE mode 1"), or into a tiny complex pair on
another.  Both splittings are reproduced here on purpose by a stiffness perturbation of that size, so
the classification is tested on every machine, not only on the one whose LAPACK splits that way.
"""
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from mbs import api
from mbs.cli import app
from mbs.model.config import loads
from mbs.solvers.modal import ZERO_TOL, growing_roots, modes_of, run_modal

FREE = "[lumped_stage]\nn_planets = {n}\nk_torsion_ring = \"{k_ring}\"\nmesh_damping_ratio = {zeta}\n"


def free_stage(n=3, k_ring="1e9 N/m", zeta=0.0):
    return api.build_system(loads(FREE.format(n=n, k_ring=k_ring, zeta=zeta)))


@pytest.mark.parametrize("n", [3, 4, 5])
def test_free_stage_has_one_rigid_mode_and_as_many_modes_as_dofs(n):
    s = free_stage(n)
    md = run_modal(s, damped=False)
    assert s.n == 3 * (n + 3) and len(md.eigenvalues) == s.n and md.n_rigid == 1
    assert md.unstable == [] and md.natural_frequencies_Hz[0] == 0.0
    assert set(md.overdamped) == set()                    # undamped: no real root once the zero pair is out
    moved = md.rigid_body_modes()["modes"][0]["moves"]
    # the sun and carrier turn (x: the rotational coordinate r·θ), the ring is held; nothing translates
    assert {"s.x", "c.x"} <= set(moved) and not any(d.startswith("r.") or d in ("s.H", "s.V", "c.H", "c.V")
                                                     for d in moved)


def test_two_free_rotations_are_two_rigid_modes():
    """Sun, ring and carrier all free in torsion: the rigid rotation and the differential freedom."""
    s = free_stage(3, k_ring="0 N/m", zeta=0.05)
    md = run_modal(s)
    assert md.n_rigid == 2 and md.unstable == [] and len(md.oscillatory) + md.n_rigid == s.n
    assert md.rigid_body_modes()["count"] == 2


@pytest.mark.parametrize("sign", [-1.0, +1.0])
def test_round_off_splitting_of_the_double_zero_is_still_one_rigid_mode(sign):
    """K + δ·M v vᵀ M moves the double zero to λ = ±√(−δ): two real roots of either sign (δ < 0,
    what one machine's LAPACK did at ±6.1e-5 1/s) or a tiny complex pair (δ > 0); at |δ| = (1e-3 1/s)²
    the perturbation dominates any machine's round-off, and stays 70× inside the zero tolerance."""
    s = free_stage(3)
    md0 = run_modal(s, damped=False)
    v = np.real(md0.shapes[:, 0])
    v /= np.sqrt(v @ s.M @ v)
    K = s.K + sign * 1e-3 ** 2 * np.outer(s.M @ v, s.M @ v)
    md = modes_of(s.M, np.zeros_like(K), K, s.dof_names)
    assert md.n_rigid == 1 and md.unstable == [] and len(md.eigenvalues) == s.n
    assert 0.9e-3 < np.abs(md.rigid_roots).max() < 1.2e-3          # the splitting was made, and classified
    assert growing_roots(s.M, np.zeros_like(K), K)[0].size == 0


def test_a_genuinely_soft_mode_is_not_rigid():
    """A torsional support 1e-8 of the mesh stiffness is a low mode (ω ~ 1e-4 ω_max), above the zero
    tolerance (1e-6 ω_max): counted as oscillatory, not rigid."""
    s = free_stage(3, k_ring="5 N/m")
    md = run_modal(s, damped=False)
    assert md.n_rigid == 1                                 # the carrier/sun rotation stays free
    low = md.natural_frequencies_Hz[md.oscillatory[0]]
    assert low > ZERO_TOL * md.stiffness_scale_1_s / (2 * np.pi)


def test_a_slow_whirl_is_growth_whatever_the_fast_roots():
    """Unloaded carrier journals under the paper's Eq. 5 law whirl at Re λ ≈ +0.015 1/s, while the stiff
    film roots reach |λ| ~ 1.7e7 1/s: the growth tolerance follows round-off (floor ~4e-6 1/s), not the
    fastest root (1e-8 of it would be 0.17 1/s and hide the whirl)."""
    s = api.build_system(loads('[case]\nmodel = "rigid"\n[operating]\ngravity = 0.0\n'
                               '[coupling]\ncarrier_bearing_coupling = "paper"\n'))
    md = run_modal(s)
    assert md.growth_floor_1_s < 1e-4 and np.abs(md.eigenvalues).max() > 1e6
    grow = [u["eigenvalue_real_1_s"] for u in md.unstable]
    assert len(grow) >= 1 and max(grow) == pytest.approx(0.0152, rel=0.05)
    assert min(grow) > 10 * md.growth_floor_1_s                 # every growth named is far above round-off


def test_default_gearbox_has_no_rigid_mode():
    md = run_modal(api.build_system(api.load_config()))
    assert md.n_rigid == 0 and md.unstable == []


def test_modes_command_on_a_free_stage_reports_18_modes_one_rigid(tmp_path):
    (tmp_path / "c.toml").write_text(FREE.format(n=3, k_ring="1e9 N/m", zeta=0.0))
    r = CliRunner().invoke(app, ["modes", str(tmp_path / "c.toml"), "--out", str(tmp_path / "m")])
    assert r.exit_code == 0, r.output
    assert "UNSTABLE" not in r.output and "rigid-body modes: 1" in r.output
    m = json.loads((tmp_path / "m" / "modes.json").read_text())
    assert len(m["natural_frequencies_Hz"]) == 18 and m["unstable"] == []
    assert m["rigid_body_modes"]["count"] == 1 and m["rigid_body_modes"]["modes"][0]["mode"] == 1
    assert len(m["oscillatory_modes"]) == 17 and m["overdamped_roots"] == []
