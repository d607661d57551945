"""`gearbox run / modes / info` end to end on the rigid-case limit (coarse window for speed)."""
import json

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from mbs.cli import app

CFG = '[case]\nmodel = "rigid"\n[solver]\nn_mesh_periods = 200\n'
BEARINGS = ["input", "output", "planet_diff_1", "planet_diff_2", "planet_diff_3"] + [f"planet_enc_{j}" for j in range(1, 6)]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    (d / "c.toml").write_text(CFG)
    r = CliRunner().invoke(app, ["run", str(d / "c.toml"), "--out", str(d / "out")])
    assert r.exit_code == 0, r.output
    return d / "out"


def test_run_writes_documented_schema(run_dir):
    s = json.loads((run_dir / "summary.json").read_text())
    for k in ("f1", "f2", "fH", "fp", "fr1", "fs2", "fm", "fr2"):
        assert k in s["frequencies_Hz"]
    assert s["frequencies_Hz"]["f1"] == pytest.approx(1944.40, abs=0.01)
    assert sorted(s["bearing_force_N"]) == sorted(BEARINGS)
    for b in BEARINGS:
        v = s["bearing_force_N"][b]
        assert v["Z"]["min"] <= v["Z"]["max"] and v["Y"]["min"] <= v["Y"]["max"] and v["rms_resultant"] > 0
    for st, n in (("differential", 3), ("encased", 5)):
        lsc = s["lsc"][st]
        assert len(lsc["external"]) == n and len(lsc["internal"]) == n
        assert lsc["B"] == pytest.approx(max(lsc["external"] + lsc["internal"]))
    for f in ("bearing_output.png", "bearing_planet_enc_1.png", "lsc_differential.png", "lsc_encased.png"):
        assert (run_dir / f).stat().st_size > 10_000


def _lsc_by_hand(P, t, f_mesh):
    """Eq. 28-30 written out with loops (period by period, planet by planet): the planets' LSC."""
    n_periods = int(np.floor((t[-1] - t[0]) * f_mesh + 1e-9))
    lsc = np.ones(len(P))
    for k in range(n_periods):
        inside = (t - t[0] >= k / f_mesh - 1e-12) & (t - t[0] < (k + 1) / f_mesh - 1e-12)
        peaks = [max(P[i][inside]) for i in range(len(P))]
        for i in range(len(P)):
            lsc[i] = max(lsc[i], abs(len(P) * peaks[i] / sum(peaks) - 1.0) + 1.0)
    return lsc


def test_lsc_equals_eq28_by_hand_from_the_stored_mesh_forces(run_dir):
    """B − 1 of each stage, recomputed from results.nc's mesh-force histories by a loop over periods,
    equals the summary's to 1e-9 of B − 1 (not of B: B − 1 is the quantity, ~3e-3 here)."""
    s = json.loads((run_dir / "summary.json").read_text())
    ds = xr.open_dataset(run_dir / "results.nc", engine="h5netcdf")
    t = ds["time"].values
    for st, tag, f in (("differential", "p", s["frequencies_Hz"]["f1"]), ("encased", "m", s["frequencies_Hz"]["f2"])):
        B = 1.0
        for kind, lead in (("external", "s"), ("internal", "r")):
            names = sorted(m for m in ds["mesh"].values if m.startswith(lead + tag))
            got = _lsc_by_hand(ds["mesh_force"].sel(mesh=names).values, t, f)
            np.testing.assert_allclose(got - 1, np.array(s["lsc"][st][kind]) - 1, rtol=1e-9, atol=0)
            B = max(B, got.max())
        assert B - 1 == pytest.approx(s["lsc"][st]["B"] - 1, rel=1e-9) and B - 1 > 1e-4
    ds.close()


def test_results_netcdf_has_units_and_provenance(run_dir):
    ds = xr.open_dataset(run_dir / "results.nc", engine="h5netcdf")
    assert ds["bearing_force"].attrs["units"] == "N"
    assert ds["time"].attrs["units"] == "s"
    assert list(ds["direction"].values) == ["Z", "Y"]
    cfg = json.loads(ds.attrs["config_json"])
    assert cfg["case"]["model"] == "rigid"
    assert ds.attrs["package_version"]
    # the stored summary is the same as summary.json
    s = json.loads((run_dir / "summary.json").read_text())
    assert json.loads(ds.attrs["summary_json"])["lsc"] == s["lsc"]
    # RMS resultant recomputed from the stored force history (Eq. 31)
    F = ds["bearing_force"].sel(bearing="output").values
    assert np.sqrt(np.mean(F[0] ** 2 + F[1] ** 2)) == pytest.approx(s["bearing_force_N"]["output"]["rms_resultant"], rel=1e-9)
    D = F - F.mean(axis=1, keepdims=True)          # the same on the dynamic part
    assert np.sqrt(np.mean(D[0] ** 2 + D[1] ** 2)) == pytest.approx(s["bearing_force_N"]["output"]["rms_dynamic"], rel=1e-9)
    assert s["bearing_force_N"]["output"]["rms_dynamic"] < s["bearing_force_N"]["output"]["rms_resultant"]
    ds.close()


def test_modes_json(tmp_path):
    (tmp_path / "c.toml").write_text(CFG)
    r = CliRunner().invoke(app, ["modes", str(tmp_path / "c.toml"), "--out", str(tmp_path / "m")])
    assert r.exit_code == 0, r.output
    m = json.loads((tmp_path / "m" / "modes.json").read_text())
    f = np.array(m["natural_frequencies_Hz"])
    assert len(f) > 40 and np.all(np.diff(f) >= 0)
    assert m["unstable"] == []
    # overdamped roots (real eigenvalues) apart from the natural frequencies, in the JSON and the listing
    od = {r["mode"] for r in m["overdamped_roots"]}
    assert od and od.isdisjoint(m["oscillatory_modes"]) and len(od) + len(m["oscillatory_modes"]) == len(f)
    assert all(r["decay_rate_1_s"] > 0 for r in m["overdamped_roots"])
    assert all(m["damped_frequencies_Hz"][k - 1] < 1e-6 * f[k - 1] for k in od)
    listing = r.output.split("overdamped roots:")
    assert len(listing) == 2 and f"{len(od)} real eigenvalues" in listing[1]
    first_od = min(od)
    assert f"\n{first_od:4d} " not in listing[0]          # not listed among the natural frequencies


def test_info_lists_frequencies_and_rules(tmp_path):
    (tmp_path / "c.toml").write_text(CFG)
    r = CliRunner().invoke(app, ["info", str(tmp_path / "c.toml")])
    assert r.exit_code == 0, r.output
    assert "19.41329" in r.output and "f1" in r.output and "1944.40" in r.output
    assert "ISO 6336-1 method B" in r.output and "planet_enc_1" in r.output


def test_help_names_config_tables_as_written():
    """Help texts that name config tables ([stl], [solver]) print them: not swallowed as markup."""
    r = CliRunner().invoke(app, ["reduce", "--help"], terminal_width=200)
    assert r.exit_code == 0 and "[stl] table" in r.output, r.output
    r = CliRunner().invoke(app, ["transient", "--help"], terminal_width=200)
    assert r.exit_code == 0 and "[solver] n_mesh_periods" in r.output, r.output
