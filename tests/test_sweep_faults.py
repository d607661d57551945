"""Sweeps under faults: two processes on one store compute each case once; Ctrl-C is one clean line
(no worker tracebacks); a dead process's claims are taken over."""
import json
import os
import subprocess
import sys
import time

from mbs.atomic import owner_tag
from mbs.sweep import ResultStore, SerialExecutor, generate_cases, loads_spec, run_sweep

SWEEP = """
[config]
case.model = "rigid"
bearings.theory = "short"
solver.n_mesh_periods = {periods}
[parameters]
"operating.input_torque" = {{ start = "1 kN*m", stop = "3 kN*m", num = {n} }}
"""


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
