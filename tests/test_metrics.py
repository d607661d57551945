"""The metric registry (mbs.post.metrics): every registered metric reaches the run summary, the sweep store's
variables and curves, the sweep figures and the ``gearbox run`` table, with the value the registry computes.

A small rigid-case sweep over two torques (short bearing theory, 10 mesh periods: about a second).
"""
import json

import numpy as np
import pytest

from mbs.cli.app import summary_text
from mbs.post.metrics import FORCE_METRICS, RANGE_STATS, STAGE_METRICS, STAGES, force_record, rms_dynamic, rms_resultant
from mbs.studies.sweep import SerialExecutor, loads_spec, run_sweep

SWEEP = """
[sweep]
solver = "fourier"
save_results = true
[config]
case.model = "rigid"
bearings.theory = "short"
solver.n_mesh_periods = 10
[parameters]
"operating.input_torque" = [2000.0, 3000.0]
"""


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("metrics")
    rep = run_sweep(loads_spec(SWEEP), out, executor=SerialExecutor(), figures=True)
    assert rep.done == 2
    return out, rep


def test_force_metrics_of_a_history():
    t = np.linspace(0.0, 1.0, 400, endpoint=False)
    F = np.vstack([3.0 + np.cos(2 * np.pi * 5 * t), -4.0 + 0 * t])
    assert rms_resultant(F) == pytest.approx(np.sqrt(9 + 0.5 + 16))
    assert rms_dynamic(F) == pytest.approx(np.sqrt(0.5))
    rec = force_record(F)
    assert list(rec) == ["Z", "Y", *(m.name for m in FORCE_METRICS)]
    assert list(rec["Z"]) == list(RANGE_STATS)
    assert rec["Y"] == {"min": -4.0, "max": -4.0, "mean": -4.0}


def test_every_metric_reaches_summary_store_curves_figures_and_table(sweep):
    out, rep = sweep
    import xarray as xr
    ds = xr.open_dataset(out / "sweep.nc", engine="h5netcdf")
    curves = json.loads((out / "summary.json").read_text())
    records = [json.loads(p.read_text()) for p in sorted((out / "cases").glob("*.json"))]
    for rec in records:
        s = rec["summary"]
        i = int(np.argmin(np.abs(ds["operating.input_torque"].values - rec["values"]["operating.input_torque"])))
        case_ds = xr.open_dataset(out / "cases" / f"{rec['key']}.nc", engine="h5netcdf")
        for b in ds["bearing"].values.tolist():
            F = case_ds["bearing_force"].sel(bearing=b).values
            for m in FORCE_METRICS:
                assert s["bearing_force_N"][b][m.name] == pytest.approx(m.of(F), rel=1e-12)
                assert ds[m.name].sel(bearing=b).values[i] == s["bearing_force_N"][b][m.name]
                assert curves[m.curve][b][i] == s["bearing_force_N"][b][m.name]
        for st in STAGES:
            for m in STAGE_METRICS:
                assert ds[m.name].sel(stage=st).values[i] == s["lsc"][st][m.name]
                assert curves[m.curve][st][i] == s["lsc"][st][m.name]
        table = summary_text(s)
        header = next(line for line in table.splitlines() if line.startswith("bearing"))
        assert all(m.column in header for m in FORCE_METRICS)
        row = next(line for line in table.splitlines() if line.startswith("output "))
        assert float(row.split()[-1]) == round(s["bearing_force_N"]["output"][FORCE_METRICS[-1].name])
    names = {p.name for p in rep.figures}
    for m in FORCE_METRICS:
        assert f"bearing_shafts{m.figure_suffix}_vs_input_torque.png" in names
        assert f"bearing_planets_encased{m.figure_suffix}_vs_input_torque.png" in names
    for m in STAGE_METRICS:
        assert f"{m.figure}_vs_input_torque.png" in names
