"""Every study locked and resumable (issue 24): two Monte-Carlo runs on one --out (the second refused, the
first's results whole), a Monte Carlo killed with kill -9 resumes to a byte-identical result, two
optimisations on one store compute each design once, and Ctrl-C in a sweep writes nothing beyond its
finished cases.  Real processes throughout: the locks and claims are per process."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

ROOT = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent

# 60 chunks of 200 samples at ~0.1 s each (double precision, 300 mesh periods): a run samples for several
# seconds after a few seconds of unit responses, long enough to be caught in the middle
STUDY = """[montecarlo]
samples = 12000
seed = 5
chunk = 200
precision = "double"
[config]
solver.n_mesh_periods = 300
bearings.theory = "short"
[errors.eccentricity]
gears = ["s1", "r1"]
amplitude = { distribution = "uniform", low = "0 um", high = "1 tol" }
[errors.pin_position]
planets = ["p1"]
tangential = { distribution = "normal", mean = "0 um", std = "0.5 tol" }
"""


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg",
                GEARBOX_PROGRESS_INTERVAL="1")


def _gearbox(*args):
    return [sys.executable, "-c", "from mbs.cli import app; app()", *args]


def _chunks(out: Path) -> list[Path]:
    return list((out / "chunks").glob("*/*.npz"))


def _wait(cond, proc, limit_s=180.0):
    t0 = time.time()
    while not cond() and proc.poll() is None and time.time() - t0 < limit_s:
        time.sleep(0.02)
    return cond()


def _montecarlo(study: Path, out: Path, **kw):
    return subprocess.Popen(_gearbox("montecarlo", str(study), "--out", str(out), "--serial", "--no-figures"),
                            env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.slow
def test_second_montecarlo_on_one_out_is_refused_and_the_first_completes(tmp_path):
    study, out = tmp_path / "mc.toml", tmp_path / "mc"
    study.write_text(STUDY)
    a = _montecarlo(study, out)
    lock = out / ".gearbox-lock"
    assert _wait(lambda: lock.is_file() and f'"{a.pid}@' in lock.read_text(), a), a.communicate()
    b = subprocess.run(_gearbox("montecarlo", str(study), "--out", str(out), "--serial", "--no-figures"), env=_env(),
                       capture_output=True, text=True, timeout=120)
    out_a, err_a = a.communicate(timeout=300)
    assert b.returncode == 2 and b.stdout == "", (b.stdout, b.stderr)
    lines = b.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --out: gearbox montecarlo (pid@host {a.pid}@"), lines
    assert f"is running on {str(out)!r}" in lines[0]
    assert a.returncode == 0, err_a
    assert "resumed" not in err_a                       # the first computed everything itself, nothing mixed in
    with xr.open_dataset(out / "samples.nc") as ds:
        assert ds.sizes["sample"] == 12000 and ds.attrs["seed"] == 5
    assert json.loads((out / "summary.json").read_text())["samples"] == 12000
    assert not (out / "chunks").exists()                # its chunks dropped once the results were written


@pytest.mark.slow
def test_killed_montecarlo_resumes_to_a_byte_identical_result(tmp_path):
    study = tmp_path / "mc.toml"
    study.write_text(STUDY)
    ref = _montecarlo(study, tmp_path / "ref")
    _, err = ref.communicate(timeout=300)
    assert ref.returncode == 0, err
    run = tmp_path / "run"
    p = _montecarlo(study, run, start_new_session=True)
    assert _wait(lambda: len(_chunks(run)) >= 3, p), p.communicate()
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    kept = len(_chunks(run))
    assert 3 <= kept < 60 and not (run / "samples.nc").exists()
    again = _montecarlo(study, run)
    _, err = again.communicate(timeout=300)
    assert again.returncode == 0, err
    assert f"resumed: {kept} finished chunk(s) of an interrupted run reused" in err
    assert (run / "samples.nc").read_bytes() == (tmp_path / "ref" / "samples.nc").read_bytes()
    a, b = (json.loads((d / "summary.json").read_text()) for d in (tmp_path / "ref", run))
    assert a["outputs"] == b["outputs"] and a["convergence_95"] == b["convergence_95"]
    assert not (run / "chunks").exists()


OPTIMIZE = """
import json, os, sys, time
sys.path.insert(0, {tests!r})
from test_optimize import TOY, CountingExecutor, toy_record
from mbs.studies.optimize import optimizer
from mbs.studies.optimize.optimizer import Evaluations, run_generations
from mbs.studies.optimize.study import loads_study
from mbs.studies.sweep.store import ResultStore

def slow(job):                  # a design takes a while, so that two runs overlap
    time.sleep(0.15)
    return toy_record(job)

optimizer.evaluate_design = slow
study = loads_study(TOY.format(pop=8, gens=4, mass="true"))
if len(sys.argv) > 2:           # start together with the other run (a slow start must not leave it all the work)
    from pathlib import Path
    gate = Path(sys.argv[2])
    (gate / str(os.getpid())).touch()
    t0 = time.time()
    while len(list(gate.iterdir())) < 2 and time.time() - t0 < 120:
        time.sleep(0.01)
ex = CountingExecutor()
ev = Evaluations(study, ResultStore(sys.argv[1]), ex, {{}}, {{}}, 1.0)
hist = run_generations(study, ev)
print(json.dumps({{"jobs": ex.jobs, "computed": ev.computed, "reused": ev.reused, "order": ev.order,
                  "best": [h["best_feasible"] for h in hist]}}))
"""


@pytest.mark.slow
def test_two_optimisations_on_one_store_compute_each_design_once(tmp_path):
    script = tmp_path / "opt.py"
    script.write_text(OPTIMIZE.format(tests=str(TESTS)))
    store = tmp_path / "store"

    gate = tmp_path / "gate"
    gate.mkdir()

    def start(*args):
        return subprocess.Popen([sys.executable, str(script), *map(str, args)], env=_env(), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)

    alone = start(tmp_path / "alone")
    ref = json.loads(alone.communicate(timeout=300)[0])
    a, b = start(store, gate), start(store, gate)
    res = [json.loads(p.communicate(timeout=300)[0]) for p in (a, b)]
    assert a.returncode == 0 and b.returncode == 0
    records = list((store / "cases").glob("*.json"))
    assert res[0]["jobs"] + res[1]["jobs"] == len(records) == ref["jobs"]       # each design computed once
    assert res[0]["jobs"] > 0 and res[1]["jobs"] > 0                             # and the work was shared
    assert res[0]["order"] == res[1]["order"] == ref["order"]                    # the same designs, the same run
    assert res[0]["best"] == res[1]["best"] == ref["best"]
    assert not list((store / "cases").glob("*.claim"))


SWEEP = """
[config]
case.model = "rigid"
bearings.theory = "short"
solver.n_mesh_periods = 300
[parameters]
"operating.input_torque" = { start = "1 kN*m", stop = "3 kN*m", num = 6 }
"""


@pytest.mark.slow
def test_ctrl_c_in_a_sweep_writes_nothing_beyond_the_finished_cases(tmp_path):
    (tmp_path / "s.toml").write_text(SWEEP)
    code = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler); from mbs.cli import app; app()"
    p = subprocess.Popen([sys.executable, "-c", code, "sweep", "s.toml", "--out", "out", "--serial"], cwd=tmp_path,
                         env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    out = tmp_path / "out"
    assert _wait(lambda: list((out / "cases").glob("*.json")), p)
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    finished = list((out / "cases").glob("*.json"))
    assert 1 <= len(finished) < 6
    assert sorted(q.name for q in out.iterdir()) == ["cases", "manifest.json", "sweep.toml"]   # no sweep.nc, summary,
    assert not list((out / "cases").glob("*.claim"))                                         # figures or claims
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert errors == [f"error: interrupted; {len(finished)} finished case(s) kept in out, {6 - len(finished)} pending; "
                      "run the same command again to resume"]
