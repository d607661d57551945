"""Campbell diagram: consistent with `gearbox modes`, and the gyroscopic splitting of a rotating-frame
isotropic oscillator reproduced (ω0 ± Ω; e.g. Genta, Dynamics of Rotating Systems, 2005, ch. 4:
an isotropic rotor seen from a frame rotating at Ω has whirl frequencies ω0 ± Ω)."""
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from mbs import api
from mbs.analyses.campbell import find_crossings, run_campbell
from mbs.cli import app
from mbs.model.config import loads
from mbs.model.elements import Body, GearTrain, Support
from mbs.solvers.modal import run_modal
from mbs.model.system import assemble

from conftest import RIGID


def test_campbell_at_the_operating_speed_equals_modes(tmp_path):
    cfg = loads(RIGID + '[bearings]\ntheory = "short"\n')
    res = run_campbell(cfg, [3000.0], n_modes=30)
    md = run_modal(api.build_system(cfg))
    np.testing.assert_allclose(res.frequencies_Hz[0], md.natural_frequencies_Hz[:30], rtol=1e-10)
    assert res.excitations_Hz["f1"][0] == pytest.approx(1944.4022587, rel=1e-9)


def test_gyroscopic_splitting_of_an_isotropic_oscillator_in_the_rotating_frame():
    m, k = 10.0, 4e6
    w0 = math.sqrt(k / m)
    for W in (0.0, 50.0, 300.0):
        tr = GearTrain([Body("c", "carrier", m, 0.0, 1.0, torsion=False)], [], [], [], [Support("s", "c", k)], [],
                       carrier_speed=W, gravity=0.0, centrifugal=False)
        f = np.sort(run_modal(assemble(tr), damped=False).eigenvalues.imag) * 1 / (2 * math.pi)
        expected = np.sort([abs(w0 - W), w0 + W]) / (2 * math.pi)
        np.testing.assert_allclose(np.sort(np.abs(f)), expected, rtol=1e-10)


def test_crossings_are_interpolated():
    speeds = np.array([0.0, 1.0, 2.0])
    F = np.array([[10.0], [10.0], [10.0]])
    exc = {"f1": np.array([0.0, 8.0, 16.0])}
    c = find_crossings(speeds, F, exc)
    assert len(c) == 1 and c[0]["speed_rpm"] == pytest.approx(1.25) and c[0]["frequency_Hz"] == pytest.approx(10.0)


def test_campbell_cli(tmp_path):
    (tmp_path / "c.toml").write_text(RIGID)
    r = CliRunner().invoke(app, ["campbell", str(tmp_path / "c.toml"), "--speeds", "1000:3000:3", "--modes", "20",
                                 "--theory", "short", "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    d = json.loads((tmp_path / "o" / "campbell.json").read_text())
    assert np.array(d["natural_frequencies_Hz"]).shape == (3, 20)
    assert (tmp_path / "o" / "campbell.png").stat().st_size > 10000
    r = CliRunner().invoke(app, ["campbell", str(tmp_path / "c.toml"), "--speeds", "0:3000:3", "--out", str(tmp_path / "p")])
    assert r.exit_code == 2 and "--speeds: 0 r/min is out of range, allowed (0," in r.output and not (tmp_path / "p").exists()
