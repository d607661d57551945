"""Long runs speak in logs: plain progress lines without a terminal; a transient that did not settle
says so (stderr, summary.json) and ``--require-settled`` makes it exit 1."""
import json
import re

import pytest
from typer.testing import CliRunner

from gearbox_base import progress
from mbs.cli import app
from test_transient import lumped_toml

LINE = re.compile(r"^transient: (settling|recording) \d+ % \(t = [\d.]+ ms\), \d+ s elapsed, ETA ")


def test_plain_lines_carry_phase_fraction_and_eta(monkeypatch, capsys):
    monkeypatch.setenv("GEARBOX_PROGRESS_INTERVAL", "0")
    with progress.Progress("job", total=4) as p:
        p.update(1, phase="phase A", info="1/4")
        p.update(3, phase="phase B")
        p.update(4)
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("job: phase A 25 % (1/4), 0 s elapsed, ETA ")
    assert err[1].startswith("job: phase B 75 % (1/4)")
    assert err[-1].startswith("job: done in ")
    with progress.PlainTasks("reduce") as ui:
        t = ui.add_task("eigen solve", total=2)
        ui.update(t, completed=1, info="inner basis 96")
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("reduce: eigen solve inner basis 96; 50 % of the phases") and "ETA" in err[0]


def test_status_heartbeat_without_a_terminal(monkeypatch, capsys):
    monkeypatch.setenv("GEARBOX_PROGRESS_INTERVAL", "0.05")
    import time
    with progress.status("building"):
        time.sleep(0.18)
    err = capsys.readouterr().err.splitlines()
    assert len([ln for ln in err if ln.startswith("building: ") and ln.endswith("elapsed")]) >= 2
    assert err[-1].startswith("building: ") and err[-1].endswith(" s")


@pytest.fixture
def stage(tmp_path):
    f = tmp_path / "stage.toml"
    f.write_text(lumped_toml() + "\n[solver]\nn_mesh_periods = 20\n")
    return f


@pytest.mark.slow
def test_transient_prints_progress_lines_in_a_log(tmp_path, stage, monkeypatch):
    monkeypatch.setenv("GEARBOX_PROGRESS_INTERVAL", "0")
    r = CliRunner().invoke(app, ["transient", str(stage), "--out", str(tmp_path / "o"), "--no-figures"])
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.stderr.splitlines() if LINE.match(ln)]
    assert any(ln.startswith("transient: recording") for ln in lines), r.stderr
    assert "transient: done in" in r.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["settled"] is True


def test_unsettled_transient_says_so_and_require_settled_exits_1(tmp_path, stage, monkeypatch):
    import mbs.solvers.transient as tr
    real = tr.options_from_config
    monkeypatch.setattr(tr, "options_from_config", lambda cfg, **kw: real(cfg, max_settle=0.0, **kw))
    r = CliRunner().invoke(app, ["transient", str(stage), "--out", str(tmp_path / "o"), "--no-figures"])
    assert r.exit_code == 0, r.output
    warn = [ln for ln in r.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warn) == 1 and "did not settle" in warn[0] and "settled false" in warn[0]
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["settled"] is False and s["solver_info"]["settled"] is False
    r = CliRunner().invoke(app, ["transient", str(stage), "--out", str(tmp_path / "o2"), "--no-figures",
                                 "--require-settled"])
    assert r.exit_code == 1, r.output
    assert "error: --require-settled" in r.stderr and (tmp_path / "o2" / "summary.json").exists()
