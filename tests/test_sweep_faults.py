"""Sweeps under faults: two processes on one store compute each case once; Ctrl-C is one clean line
(no worker tracebacks); a dead process's claims are taken over."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gearbox_base.atomic import owner_tag
from mbs.studies.sweep import ResultStore, SerialExecutor, generate_cases, loads_spec, run_sweep

ROOT = Path(__file__).resolve().parents[1]
SWEEP = """
[config]
case.model = "rigid"
bearings.theory = "short"
solver.n_mesh_periods = {periods}
[parameters]
"operating.input_torque" = {{ start = "1 kN*m", stop = "3 kN*m", num = {n} }}
"""


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg",
                GEARBOX_PROGRESS_INTERVAL="1")


def _sweep(tmp_path, out, *extra, stderr=subprocess.PIPE):
    return subprocess.Popen([sys.executable, "-c", "from mbs.cli import app; app()", "sweep", "s.toml", "--out", out,
                             "--no-figures", *extra], cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=stderr,
                            text=True)


def _records(out: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted((out / "cases").glob("*.json"))]


@pytest.mark.slow
def test_two_sweeps_on_one_store_compute_each_case_once(tmp_path):
    n = 10
    (tmp_path / "s.toml").write_text(SWEEP.format(periods=300, n=n))
    a = _sweep(tmp_path, "out", "--serial")
    t0 = time.time()
    while not list((tmp_path / "out" / "cases").glob("*.json")) and a.poll() is None and time.time() - t0 < 120:
        time.sleep(0.02)
    b = _sweep(tmp_path, "out", "--serial")
    _, err_b = b.communicate(timeout=300)
    _, err_a = a.communicate(timeout=300)
    assert a.returncode == 0 and b.returncode == 0, (err_a, err_b)
    recs = _records(tmp_path / "out")
    keys = {c.key for c in generate_cases(loads_spec(SWEEP.format(periods=300, n=n)))}
    assert {r["key"] for r in recs} == keys and len(recs) == n          # every case once
    workers = {r["worker"] for r in recs}
    assert len(workers) == 2, "both processes computed cases"
    assert "another sweep is running" in err_b and "computes only the cases nobody has claimed" in err_b
    assert not list((tmp_path / "out" / "cases").glob("*.claim"))      # claims released
    st = ResultStore(tmp_path / "out").status()
    assert len(st["done"]) == n and not st["pending"]


def test_claim_of_a_dead_process_is_taken_over(tmp_path):
    spec = loads_spec(SWEEP.format(periods=10, n=3))
    cases = generate_cases(spec)
    store = ResultStore(tmp_path)
    store.cases_dir.mkdir(parents=True)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    host = owner_tag().split("@")[1]
    store.claim_path(cases[0].key).write_text(json.dumps({"owner": f"{dead.pid}@{host}", "since": time.time()}))
    store.claim_path(cases[1].key).write_text(json.dumps({"owner": f"{os.getppid()}@{host}", "since": time.time()}))
    rep = run_sweep(spec, tmp_path, executor=SerialExecutor(), figures=False)
    # the dead one's case is computed here; the live owner's (the test runner's parent) is left to it
    assert rep.computed == 2 and set(rep.left_to_others) == {cases[1].key}
    assert "left to the sweep running as" in rep.line()
    assert not store.claim_path(cases[0].key).exists() and store.claim_path(cases[1].key).exists()


@pytest.mark.slow
def test_ctrl_c_in_a_dask_sweep_is_one_clean_line(tmp_path):
    (tmp_path / "s.toml").write_text(SWEEP.format(periods=3000, n=8))
    # a shell starts background jobs with SIGINT ignored, and Python keeps an inherited SIG_IGN: restore the
    # terminal's disposition, so the test does not depend on how the suite itself was started
    code = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler); from mbs.cli import app; app()"
    p = subprocess.Popen([sys.executable, "-c", code, "sweep", "s.toml", "--out", "out",
                          "--no-figures", "--workers", "2"], cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    t0 = time.time()
    while not list((tmp_path / "out" / "cases").glob("*.json")) and p.poll() is None and time.time() - t0 < 180:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGINT)        # what a terminal's Ctrl-C does: the whole process group
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (out, err)
    assert "Traceback" not in err and "Traceback" not in out, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and errors[0].startswith("error: interrupted;") and "run the same command again" in errors[0]
    assert not [ln for ln in err.splitlines() if "KeyboardInterrupt" in ln or "distributed" in ln.lower()], err
    assert not list((tmp_path / "out" / "cases").glob("*.claim"))


PORT_HOLDER = """
import socket, sys
held = socket.socket()
try:                                # hold dask's default HTTP port, as another cluster on the machine would
    held.bind(("", 8787)); held.listen()
except OSError:                     # someone else holds it already: the same situation
    pass
from mbs.studies.sweep.executors import DaskExecutor
if __name__ == "__main__":
    ex = DaskExecutor(n_workers=1)
    port = ex.client.run_on_scheduler(lambda dask_scheduler: [s.getsockname()[1] for s in
                                                              dask_scheduler.http_server._sockets.values()])
    print("http", port)
    ex.close()
"""


def test_a_cluster_takes_a_free_port_when_8787_is_held(tmp_path):
    """No fixed port: the scheduler's HTTP server (it starts even without a dashboard) listens on a free
    loopback port, so a second cluster on the machine neither warns nor collides."""
    (tmp_path / "holder.py").write_text(PORT_HOLDER)
    p = subprocess.run([sys.executable, "holder.py"], cwd=tmp_path, env=_env(), capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert "8787" not in p.stderr and "already in use" not in p.stderr, p.stderr
    port = int(p.stdout.split("http")[1].strip(" []\n"))
    assert port != 8787
