"""Your own case mesh by named groups: the committed test mesh (meshes/twin_layer_test.msh, made by
meshes/make_test_mesh.py with CAD-like group names) and its map (meshes/twin_layer_test.toml) reduce
through `gearbox reduce` and act through the config (`case.mesh`): a run, an isolator map and a sweep
over its isolator count.  A missing or extra group is a one-line error naming it."""
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gearbox_base.units import ConfigError
from mbs import api
from mbs.cli import app
from mbs.model.config import loads
from reduced_case.mesh_groups import conventional, mesh_source
from reduced_case.mesh_io import read_mesh
from reduced_case.superelement import CaseSuperelement

MESHES = Path(__file__).resolve().parents[1] / "meshes"
MAP = MESHES / "twin_layer_test.toml"


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MARINE_GEARBOX_CACHE", str(tmp_path / "cache"))


def test_the_map_renames_the_groups_to_the_convention():
    mesh = mesh_source(MAP).load()
    assert set(mesh.volumes) == {"inner", "outer"}
    assert {"bore_in", "bore_out", "seat_inner", "seat_outer", "bolt_holes"} <= set(mesh.surfaces)
    assert [g for g in sorted(mesh.surfaces) if g.startswith("bore_m")] == [f"bore_m{j}" for j in range(1, 6)]
    layout = mesh_source(MAP).layout(mesh)
    assert layout.master_names == ("in", "out", "m1", "m2", "m3", "m4", "m5")


@pytest.mark.parametrize("groups, pins, message", [
    ({}, (), "mesh: twin_layer_test.msh has no group 'inner' (the inner shell (volume)); it has Bore_Input"),
    ({"inner": "Shell_Inner", "outer": "Shell_Outer", "bore_in": "Bore_In"}, (),
     "mesh.groups.bore_in: twin_layer_test.msh has no group 'Bore_In' (the input journal bore)"),
    ({"inner": "Shell_Inner", "outer": "Shell_Outer", "bore_in": "Bore_Input", "bore_out": "Bore_Input"}, (),
     "mesh.groups: 'Bore_Input' is given for both bore_in and bore_out"),
])
def test_a_missing_or_doubled_group_is_one_line(groups, pins, message):
    raw = read_mesh(MESHES / "twin_layer_test.msh")
    with pytest.raises(ConfigError) as e:
        conventional(raw, groups, pins, "twin_layer_test.msh")
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_config_with_other_pin_counts_is_refused_naming_both():
    with pytest.raises(ConfigError, match="case.mesh: twin_layer_test.msh has 5 pin bores; the config's encased "
                                          "stage has 6 planets"):
        api.load_case(loads(f'[encased]\nn_planets = 6\n[case]\nmesh = "{MAP}"\n'))


@pytest.mark.slow    # the level-1 reduction of the test mesh, then its uses: ~2 min
def test_reduce_and_run_isolator_map_and_sweep_on_your_own_mesh(tmp_path):
    cli = CliRunner()
    r = cli.invoke(app, ["reduce", str(MAP), "--out", str(tmp_path / "red"), "--cutoff", "800 Hz",
                         "--isolator-counts", "6,9,12", "--n-isolators", "6"])
    assert r.exit_code == 0, r.output
    (case_file,) = (tmp_path / "red").glob("case-*.npz")
    se = CaseSuperelement.load(case_file)
    assert se.master_names == ("in", "out", "m1", "m2", "m3", "m4", "m5")
    assert se.provenance["mesh_groups"]["inner"] == "Shell_Inner"
    cfg = f'[case]\nmesh = "{MAP}"\nn_isolators = 6\n[solver]\nn_mesh_periods = 20\n[bearings]\ntheory = "short"\n'
    (tmp_path / "c.toml").write_text(cfg)
    r = cli.invoke(app, ["run", str(tmp_path / "c.toml"), "--out", str(tmp_path / "run"), "--no-figures"])
    assert r.exit_code == 0, r.output
    r = cli.invoke(app, ["isolator-map", str(tmp_path / "c.toml"), "--out", str(tmp_path / "map"),
                         "--stiffness", "10,100", "--counts", "6,12"])
    assert r.exit_code == 0, r.output
    for name, n in (("stiffness", 2), ("count", 2)):
        m = json.loads((tmp_path / "map" / f"isolator_map_{name}.json").read_text())
        assert len(m["natural_frequencies_Hz"]) == n
    sweep = ("[config]\n" + f'case.mesh = "{MAP}"\nsolver.n_mesh_periods = 20\nbearings.theory = "short"\n'
             '[parameters]\n"case.n_isolators" = [6, 12]\n')
    (tmp_path / "s.toml").write_text(sweep)
    r = cli.invoke(app, ["sweep", str(tmp_path / "s.toml"), "--out", str(tmp_path / "sw"), "--serial", "--no-figures"])
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "sw" / "summary.json").read_text())
    assert s["counts"]["done"] == 2
