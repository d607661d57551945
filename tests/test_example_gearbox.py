"""A gearbox of its own, end to end: examples/gearbox_4x6 (4 differential and 6 encased planets, other
tooth numbers and modules, twelve isolators in a bottom cradle, its own journal layout).  Its case follows
its train (six pin bores; meshed and reduced once per test session, ~1.5-3 min), every self-check passes,
and every command runs on it."""
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mbs import api
from mbs.cli import app
from mbs.model.config import load

pytestmark = pytest.mark.slow
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "gearbox_4x6"
GEARBOX = EXAMPLE / "gearbox.toml"


def gearbox(*argv):
    r = CliRunner().invoke(app, [str(a) for a in argv])
    assert r.exit_code == 0, r.output
    return r.output


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    """The example with a short window (the same case), for the commands that solve in time."""
    d = tmp_path_factory.mktemp("example")
    (d / "short.toml").write_text(GEARBOX.read_text() + "\n[solver]\nn_mesh_periods = 40\n")
    return d / "short.toml"


def test_its_case_follows_its_train_and_every_check_passes(tmp_path):
    cfg = load(GEARBOX)
    case = api.load_case(cfg)
    assert [m for m in case.master_names if m.startswith("m")] == [f"m{j}" for j in range(1, 7)]
    out = gearbox("check", GEARBOX, "--out", tmp_path / "check")
    checks = json.loads((tmp_path / "check" / "check.json").read_text())
    assert all(c["passed"] for c in checks) and "13 of 13 checks pass" in out
    info = gearbox("info", GEARBOX)
    assert "station.input_journal" in info and "override (user)" in info and "planet_enc_6" in info


def test_run_and_modes(short, tmp_path):
    gearbox("run", short, "--out", tmp_path / "run", "--no-figures")
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert len(s["lsc"]["differential"]["external"]) == 4 and len(s["lsc"]["encased"]["external"]) == 6
    assert s["lsc"]["differential"]["B"] > 1 and "planet_enc_6" in s["bearing_force_N"]
    gearbox("modes", short, "--out", tmp_path / "modes", "--no-stability")
    m = json.loads((tmp_path / "modes" / "modes.json").read_text())
    assert m["unstable"] == [] and m["rigid_body_modes"]["count"] == 0


def test_transient_and_compare(short, tmp_path):
    gearbox("transient", short, "--out", tmp_path / "tr", "--periods", "20", "--settle", "5 ms", "--no-figures")
    assert json.loads((tmp_path / "tr" / "summary.json").read_text())["solver"] == "transient"
    out = gearbox("compare", short, "--out", tmp_path / "cmp", "--periods", "20", "--initial", "exact",
                  "--against", "exact", "--no-figures")
    v = json.loads((tmp_path / "cmp" / "compare.json").read_text())["exact"]["verdict"]
    assert v["verdict"] in ("agree", "differ") and v["text"] in out


def test_isolator_map(short, tmp_path):
    gearbox("isolator-map", short, "--out", tmp_path / "map", "--stiffness", "10,100", "--counts", "6,12")
    m = json.loads((tmp_path / "map" / "isolator_map_count.json").read_text())
    assert m["values"] == [6.0, 12.0] and len(m["natural_frequencies_Hz"]) == 2


def test_montecarlo_with_its_measured_linearisation(tmp_path):
    """The batch runs; its --verify shows the linearisation is coarse here: the four-planet differential
    stage shares its load by its pins' films, which stiffen with each sample's own loads."""
    gearbox("montecarlo", EXAMPLE / "montecarlo.toml", "--out", tmp_path / "mc", "--samples", "100", "--serial",
            "--no-figures", "--verify", "2")
    s = json.loads((tmp_path / "mc" / "summary.json").read_text())
    assert s["samples"] == 100 and s["verification"]["max_abs_rel_diff"]["B.differential"] > 0.03


def test_optimize(tmp_path):
    pytest.importorskip("pymoo")
    text = (EXAMPLE / "optimize.toml").read_text().replace("population = 8", "population = 2").replace(
        "generations = 3", "generations = 1").replace("report = 2", "report = 1").replace(
        'base = "gearbox.toml"', f'base = "{GEARBOX}"')
    (tmp_path / "opt.toml").write_text(text)
    gearbox("optimize", tmp_path / "opt.toml", "--out", tmp_path / "opt", "--serial")
    p = json.loads((tmp_path / "opt" / "pareto.json").read_text())
    assert p and (tmp_path / "opt" / "report.md").is_file()
