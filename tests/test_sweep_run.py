"""Sweep runner and results store (issue 6): resume after a kill, LocalCluster = serial bit for bit,
failures recorded, combined view, CLI.

Cases use the rigid-case limit, short bearing theory and 10 mesh periods (~0.1 s each).
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from mbs.cli import app
from mbs.studies.sweep import ResultStore, SerialExecutor, generate_cases, loads_spec, run_sweep

SWEEP = """
[sweep]
solver = "fourier"
[config]
case.model = "rigid"
bearings.theory = "short"
solver.n_mesh_periods = 10
[parameters]
"operating.input_torque" = { start = "1 kN*m", stop = "3 kN*m", num = 3 }
"case.n_isolators" = [3, 18]
"""
N = 6


def case_files(out: Path) -> list[Path]:
    return sorted((out / "cases").glob("*.json"))


def summaries(out: Path) -> dict:
    return {p.stem: json.dumps(json.loads(p.read_text())["summary"], sort_keys=True) for p in case_files(out)}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted serial run of the 6-case sweep."""
    out = tmp_path_factory.mktemp("ref")
    rep = run_sweep(loads_spec(SWEEP), out, executor=SerialExecutor(), figures=True)
    return out, rep


def test_serial_run_writes_store_combined_view_and_figures(reference):
    out, rep = reference
    assert (rep.computed, rep.done, rep.failed, rep.pending) == (N, N, 0, 0)
    cases = generate_cases(loads_spec(SWEEP))
    assert {p.stem for p in case_files(out)} == {c.key for c in cases}
    rec = json.loads((out / "cases" / f"{cases[0].key}.json").read_text())
    assert rec["status"] == "done" and rec["config"] == cases[0].config and rec["values"] == cases[0].values
    ds = xr.open_dataset(out / "sweep.nc", engine="h5netcdf")
    assert ds["rms_resultant"].dims == ("operating.input_torque", "case.n_isolators", "bearing")
    assert ds["operating.input_torque"].values.tolist() == [1000.0, 2000.0, 3000.0]
    assert ds["case.n_isolators"].values.tolist() == [3, 18]
    assert ds["case.n_isolators"].dtype.kind == "i"                    # integer field stays integer
    v = ds["rms_resultant"].sel(bearing="input", **{"operating.input_torque": 2000.0, "case.n_isolators": 18}).item()
    assert v == rec_for(out, cases[3])["summary"]["bearing_force_N"]["input"]["rms_resultant"]
    assert np.isfinite(ds["B"].values).all() and (ds["status"].values == "done").all()
    s = json.loads((out / "summary.json").read_text())
    assert s["counts"] == {"done": N, "failed": 0, "pending": 0}
    assert np.array(s["rms_resultant_N"]["output"]).shape == (3, 2)
    assert s["B"]["encased"][1][0] == ds["B"].sel(stage="encased").values[1, 0]
    # more torque, more bearing force (a sanity check on the curves, rigid case)
    assert np.all(np.diff(ds["rms_resultant"].sel(bearing="output").values[:, 0]) > 0)
    names = {p.name for p in rep.figures}
    assert {"bearing_shafts_vs_n_isolators.png", "bearing_planets_encased_vs_n_isolators.png", "lsc_vs_n_isolators.png",
            "bearing_shafts_vs_input_torque.png"} <= names
    assert all(p.stat().st_size > 5000 for p in rep.figures)


def rec_for(out, case):
    return json.loads((out / "cases" / f"{case.key}.json").read_text())


def test_second_run_recomputes_nothing(reference, tmp_path):
    out, _ = reference
    before = {p.name: p.stat().st_mtime_ns for p in case_files(out)}
    rep = run_sweep(loads_spec(SWEEP), out, executor=SerialExecutor(), figures=False)
    assert rep.computed == 0 and rep.reused == N and rep.done == N
    assert {p.name: p.stat().st_mtime_ns for p in case_files(out)} == before


class Injected(Exception):
    pass


def test_interrupted_sweep_resumes_computing_only_missing_cases(reference, tmp_path):
    ref, _ = reference
    out = tmp_path / "s"
    k = 2

    def stop_after_k(record, seen=[]):
        seen.append(record["key"])
        if len(seen) == k:
            raise Injected("kill after k cases")

    with pytest.raises(Injected):
        run_sweep(loads_spec(SWEEP), out, executor=SerialExecutor(), figures=False, on_record=stop_after_k)
    assert len(case_files(out)) == k
    assert ResultStore(out).status()["pending"].__len__() == N - k
    computed = []
    rep = run_sweep(loads_spec(SWEEP), out, executor=SerialExecutor(), figures=False,
                    on_record=lambda r: computed.append(r["key"]))
    assert rep.computed == N - k and rep.reused == k and len(set(computed)) == N - k
    assert len(case_files(out)) == N                     # every case exactly once
    assert summaries(out) == summaries(ref)              # identical to the uninterrupted run


def test_killed_process_resumes(reference, tmp_path):
    """SIGKILL a `gearbox sweep --serial` process after a few cases, then restart it."""
    ref, _ = reference
    out = tmp_path / "k"
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text(SWEEP)
    # the process must run this tree, not whatever `mbs` is installed (an editable install of another checkout)
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    proc = subprocess.Popen([sys.executable, "-c", "from mbs.cli import app; app()", "sweep", str(sweep_file),
                             "--out", str(out), "--serial", "--no-figures"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=tmp_path)
    t0 = time.time()
    while len(case_files(out)) < 2 and proc.poll() is None and time.time() - t0 < 60:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    k = len(case_files(out))
    assert 2 <= k < N, f"the process finished {k} of {N} cases before the kill"
    for p in case_files(out):                            # what is there is complete
        assert json.loads(p.read_text())["status"] == "done"
    rep = run_sweep(loads_spec(SWEEP), out, executor=SerialExecutor(), figures=False)
    assert rep.computed == N - k and rep.reused == k
    assert len(case_files(out)) == N and summaries(out) == summaries(ref)


def test_local_cluster_equals_serial_bit_for_bit(reference, tmp_path):
    from mbs.studies.sweep import DaskExecutor
    ref, _ = reference
    out = tmp_path / "d"
    with DaskExecutor(n_workers=2) as ex:
        assert ex.n_workers == 2
        env = ex.client.run(lambda: (os.environ.get("OMP_NUM_THREADS"), os.environ.get("OPENBLAS_NUM_THREADS")))
        assert set(env.values()) == {("1", "1")}
        rep = run_sweep(loads_spec(SWEEP), out, executor=ex, figures=False)
        # the same cluster reached by address, as `--scheduler tcp://HOST:PORT` does
        with DaskExecutor(scheduler=ex.cluster.scheduler_address) as remote:
            assert remote.n_workers == 2 and remote.describe().startswith("dask scheduler tcp://")
            rep2 = run_sweep(loads_spec(SWEEP.replace("num = 3", "num = 2")), tmp_path / "r", executor=remote, figures=False)
    assert rep2.computed == 4 and rep2.failed_now == 0
    assert summaries(tmp_path / "r").items() <= summaries(ref).items()
    assert rep.computed == N and rep.failed_now == 0
    workers = {json.loads(p.read_text())["worker"] for p in case_files(out)}
    assert all(not w.endswith(f":{os.getpid()}") for w in workers)     # really computed elsewhere
    assert summaries(out) == summaries(ref)                             # JSON-exact
    a = xr.open_dataset(ref / "sweep.nc", engine="h5netcdf").drop_vars("elapsed_s")
    b = xr.open_dataset(out / "sweep.nc", engine="h5netcdf").drop_vars("elapsed_s")
    xr.testing.assert_identical(a, b)


def test_failed_cases_are_recorded_and_do_not_stop_the_sweep(tmp_path):
    # without gravity the carrier journals are unloaded; the paper's Eq. 5 law then predicts a growing
    # half-speed whirl of the carrier (Re λ ≈ +0.015 1/s) that the exact law does not (≈ −0.002 1/s): the
    # Eq. 5 model is refused as unstable
    text = SWEEP.replace('"case.n_isolators" = [3, 18]',
                         '"coupling.carrier_bearing_coupling" = ["exact", "paper"]').replace(
        '{ start = "1 kN*m", stop = "3 kN*m", num = 3 }', '["1 kN*m"]').replace(
        'solver.n_mesh_periods = 10', 'solver.n_mesh_periods = 10\noperating.gravity = 0.0')
    rep = run_sweep(loads_spec(text), tmp_path, executor=SerialExecutor(), figures=False)
    assert (rep.computed, rep.done, rep.failed) == (2, 1, 1)
    st = ResultStore(tmp_path).status()
    assert st["failed"][0]["values"] == {"operating.input_torque": 1000.0, "coupling.carrier_bearing_coupling": "paper"}
    assert st["failed"][0]["error"]["type"] == "UnstableSystem" and "unstable" in st["failed"][0]["error"]["message"]
    ds = xr.open_dataset(tmp_path / "sweep.nc", engine="h5netcdf")
    assert ds["status"].values.ravel().tolist() == ["done", "failed"]
    assert np.isnan(ds["rms_resultant"].values[0, 1]).all() and np.isfinite(ds["rms_resultant"].values[0, 0]).all()
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["counts"]["failed"] == 1 and s["failed"][0]["error"].startswith("unstable")
    # a restart does not retry recorded failures unless asked
    assert run_sweep(loads_spec(text), tmp_path, executor=SerialExecutor(), figures=False).computed == 0
    assert run_sweep(loads_spec(text), tmp_path, executor=SerialExecutor(), figures=False, retry_failed=True).computed == 1


def test_cli_sweep_status_and_bad_input(reference, tmp_path):
    ref, _ = reference
    r = CliRunner().invoke(app, ["sweep", "--status", str(ref)])
    assert r.exit_code == 0, r.output
    assert f"{N} cases: {N} done, 0 failed, 0 pending" in r.output
    bad = tmp_path / "bad.toml"
    bad.write_text('[parameters]\n"case.n_isolator" = [3, 4]\n')
    r = CliRunner().invoke(app, ["sweep", str(bad), "--out", str(tmp_path / "o"), "--serial"])
    assert r.exit_code == 2
    assert "parameters.case.n_isolator: not a config field" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "o").exists()                              # nothing written
    good = tmp_path / "good.toml"
    good.write_text(SWEEP)
    r = CliRunner().invoke(app, ["sweep", str(good), "--out", str(ref), "--serial", "--no-figures"])   # all cases in the store
    assert r.exit_code == 0, r.output
    assert f"{N} cases: 0 computed (0 failed), {N} reused" in r.output
    r = CliRunner().invoke(app, ["sweep", str(good), "--out", str(tmp_path / "none"), "--status"])
    assert r.exit_code == 0 and f"{N} pending" in r.output
