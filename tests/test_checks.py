"""The model's self-checks (``gearbox check``): the physical forms pass to round-off, each paper form
of the train-case seam is named by the rigid-body checks it fails, on the default (reduced case), the
rigid case and a lumped literature stage."""
import dataclasses
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from mbs import api
from mbs.analyses.checks import MOTIONS, rigid_motion, run_checks
from mbs.cli import app
from mbs.model.config import LumpedStage, loads
from mbs.model.lumped import build_lumped_stage
from mbs.model.system import assemble

from conftest import RIGID, rigid_system


def by_name(checks):
    return {c.name: c for c in checks}


@pytest.fixture(scope="module")
def default_checks():
    return by_name(run_checks(api.build_system(loads(""))))


def test_default_passes_every_check(default_checks):
    assert all(c.passed for c in default_checks.values()), [c for c in default_checks.values() if not c.passed]
    for m in MOTIONS:
        assert default_checks[f"rigid_body.{m}"].residual < 1e-14
    assert {"static.torque_balance", "static.case_reaction_torque", "static.weight_on_supports",
            "static.planet_bearings", "mass.symmetric", "mass.positive_definite"} <= set(default_checks)
    assert "c-load" in default_checks["rigid_body.rotate_X"].detail       # the drive line, named as left out


def test_rigid_case_passes_every_check():
    checks = by_name(run_checks(rigid_system()[1]))
    assert all(c.passed for c in checks.values()), [c for c in checks.values() if not c.passed]


PAPER_FORMS = {
    '[coupling]\nsupport_reference = "ground"\n':
        ({"translate_Y", "translate_Z", "tilt_Y", "tilt_Z"}, {"r1-support", "s2-support", "r2-support"}),
    '[coupling]\ncarrier_bearing_coupling = "paper"\n':
        ({"translate_Y", "translate_Z", "tilt_Y", "tilt_Z"}, {"input", "output"}),
    "[coupling]\ncarrier_tilt = false\n": ({"tilt_Y", "tilt_Z"}, {"input", "output"}),
    '[coupling]\nencased_pins = "bore_master"\n': ({"tilt_Y", "tilt_Z"}, {"planet_enc_1", "planet_enc_3"}),
}


@pytest.mark.parametrize("extra", list(PAPER_FORMS), ids=["ground", "eq5", "no_tilt", "bore_master"])
def test_each_paper_form_is_named_by_the_checks_it_fails(extra):
    motions, elements = PAPER_FORMS[extra]
    checks = by_name(run_checks(api.build_system(loads(RIGID + extra))))
    failed = {n.split(".", 1)[1] for n, c in checks.items() if n.startswith("rigid_body.") and not c.passed}
    assert motions <= failed, failed
    named = " ".join(checks[f"rigid_body.{m}"].detail for m in motions)
    assert all(e in named for e in elements), named
    assert "rigid_body.translate_X" not in {n for n, c in checks.items() if not c.passed}


def test_eq5_misplaces_the_carrier_weight():
    """With Eq. 5 the carrier-frame weight turns at fH in the journals: the train's mean force on its supports
    is not its weight (the static check says so); the exact law gets it to round-off."""
    eq5 = by_name(run_checks(api.build_system(loads(RIGID + '[coupling]\ncarrier_bearing_coupling = "paper"\n'))))
    assert not eq5["static.weight_on_supports"].passed and eq5["static.weight_on_supports"].residual > 1e-3


def test_rigid_motion_vectors_are_rigid():
    """The rigid motions themselves: a unit translation moves every translating body and master by 1 m, a unit
    rotation turns every torsion coordinate by 1 rad (x = −r_ref·θ about +X) — at any carrier angle."""
    _cfg, s = rigid_system()
    for phi in (0.0, 1.1):
        q = rigid_motion(s, "translate_Y", phi)
        for b in s.train.bodies:
            if b.translation:
                R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]]) \
                    if b.frame == "carrier" else np.eye(2)
                ca, sa = math.cos(b.axis_angle), math.sin(b.axis_angle)
                d = R @ np.array([[ca, -sa], [sa, ca]]) @ q[[s.index(f"{b.name}.H"), s.index(f"{b.name}.V")]]
                np.testing.assert_allclose(d, [0.0, 1.0], atol=1e-15)
        q = rigid_motion(s, "rotate_X", phi)
        for b in s.train.bodies:
            if b.torsion:
                assert q[s.index(f"{b.name}.x")] == pytest.approx(-b.r_ref)


def test_lumped_stage_checks():
    """Lin & Parker's lumped stage: its bearings to the (rigid) housing pass the translations; the literature's
    lever arms (Table 1 does not close: R·cos α ≠ r_s + r_p) load the meshes in a rigid rotation, which the
    check names; with radii that close it passes."""
    p = LumpedStage()
    checks = by_name(run_checks(assemble(build_lumped_stage(p))))
    assert checks["rigid_body.translate_Y"].passed and checks["rigid_body.translate_Z"].passed
    assert not checks["rigid_body.rotate_X"].passed and "sp1" in checks["rigid_body.rotate_X"].detail
    a = p.pressure_angle_sun
    closed = dataclasses.replace(p, carrier_radius=(p.base_radius_sun + p.base_radius_planet) / math.cos(a),
                                 base_radius_ring=p.base_radius_sun + 2 * p.base_radius_planet)
    checks = by_name(run_checks(assemble(build_lumped_stage(closed))))
    assert all(c.passed for c in checks.values()), [c for c in checks.values() if not c.passed]


def test_cli_check_writes_json_and_exits_by_result(tmp_path):
    r = CliRunner().invoke(app, ["check", "--out", str(tmp_path / "ok")])
    assert r.exit_code == 0, r.output
    data = json.loads((tmp_path / "ok" / "check.json").read_text())
    assert {"name", "residual", "tolerance", "passed"} <= set(data[0])
    assert all(d["passed"] for d in data) and "13 of 13 checks pass" in r.output
    (tmp_path / "g.toml").write_text('[coupling]\nsupport_reference = "ground"\n')
    r = CliRunner().invoke(app, ["check", str(tmp_path / "g.toml"), "--out", str(tmp_path / "bad")])
    assert r.exit_code == 1
    assert "failing: rigid_body.translate_Y" in r.output and "s2-support" in r.output
    data = json.loads((tmp_path / "bad" / "check.json").read_text())
    assert not next(d for d in data if d["name"] == "rigid_body.translate_Y")["passed"]
