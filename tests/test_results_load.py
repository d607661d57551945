"""Results re-open and plot themselves: ``Results.load(out).plot()`` on the output of `gearbox run` and of
`gearbox transient`, with the same accessors as the results computed in memory."""
import json

import matplotlib.figure
import numpy as np
import pytest
from typer.testing import CliRunner

from mbs.cli import app
from mbs.post.results import Results
from gearbox_base.units import ConfigError

from conftest import RIGID
from test_transient import lumped_toml


@pytest.mark.parametrize("command, toml", [("run", RIGID + "[solver]\nn_mesh_periods = 60\n"),
                                            ("transient", lumped_toml() + "\n[solver]\nn_mesh_periods = 30\n")])
def test_load_reopens_and_plots_every_output(tmp_path, command, toml):
    (tmp_path / "c.toml").write_text(toml)
    extra = ["--settle", "0.01"] if command == "transient" else []
    r = CliRunner().invoke(app, [command, str(tmp_path / "c.toml"), "--out", str(tmp_path / "o"), "--no-figures", *extra])
    assert r.exit_code == 0, r.output
    res = Results.load(tmp_path / "o")
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert res.summary() == s and res.solver == s["solver"]
    for name, rec in s["bearing_force_N"].items():
        assert res.rms_resultant(name) == pytest.approx(rec["rms_resultant"], rel=1e-12)
        assert res.bearing_force(name, "Y").min() == pytest.approx(rec["Y"]["min"], rel=1e-12)
    for st, rec in s["lsc"].items():
        assert res.lsc(st)["B"] == pytest.approx(rec["B"], rel=1e-12)
    fig = res.plot()
    assert isinstance(fig, matplotlib.figure.Figure) and fig.axes
    assert isinstance(res.plot("lsc"), matplotlib.figure.Figure)
    f, a = res.spectrum(next(iter(res.bearing)), "Z")
    assert len(f) == len(a) and np.all(a >= 0)
    with pytest.raises(KeyError, match="no bearing 'nowhere'"):
        res.plot("bearing", "nowhere")


def test_load_of_what_is_no_output_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        Results.load(tmp_path)
    (tmp_path / "results.nc").write_text("not netcdf")
    with pytest.raises(ConfigError, match="is not a results.nc"):
        Results.load(tmp_path)
