"""gearbox optimize (issue 20): the optimiser on toy designs with a known optimum, resume after a kill,
the scoring rules, validation; and a killed-and-resumed run of the command on the real model."""
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from mbs.cli import app
from mbs.model.config import from_dict, load
from mbs.studies.optimize import optimizer
from mbs.studies.optimize.evaluate import EVALUATOR, separation
from mbs.studies.optimize.optimizer import Evaluations, run_generations
from mbs.studies.optimize.pareto import nondominated, pareto_set
from mbs.studies.optimize.report import to_toml
from mbs.studies.optimize.study import Resonance, loads_study
from mbs.studies.sweep.executors import SerialExecutor
from mbs.studies.sweep.store import ResultStore
from gearbox_base.units import ConfigError

pytest.importorskip("pymoo")
ROOT = Path(__file__).resolve().parents[1]

TOY = """
[optimize]
population = {pop}
generations = {gens}
seed = 4
[variables]
"case.n_isolators" = {{ low = 3, high = 18 }}
"case.isolator_stiffness" = {{ low = "10 N/um", high = "800 N/um" }}
"case.isolator_damping" = {{ low = "1e4 N*s/m", high = "1e6 N*s/m" }}
"case.seat_layout" = ["even", "bottom"]
[objectives]
foundation = true
mass = {mass}
[constraints]
lsc = {{ encased = 1.05 }}
"""


def toy_record(job):
    """An analytic stand-in for a design's steady state: the foundation force is least at k = 10^7.5 N/m,
    n = 9, even seats and the lowest damping; B_encased = 1 + 0.1 (8.4 - log10 k)^+ keeps k >= 10^7.9."""
    v = job["values"]
    lk = math.log10(v["case.isolator_stiffness"])
    f = (lk - 7.5) ** 2 + 0.05 * (v["case.n_isolators"] - 9) ** 2 + (0.3 if v["case.seat_layout"] == "bottom" else 0) \
        + 0.1 * math.log10(v["case.isolator_damping"] / 1e4)
    rec = {"key": job["key"], "values": v, "config": job["config"], "solver": "toy", "evaluator": EVALUATOR,
           "status": "done", "design": {"stable": True, "peak_N": {}, "modes": {}},
           "summary": {"foundation_force_N": {"rms_dynamic": f}, "bearing_force_N": {},
                       "lsc": {"encased": {"B": 1 + 0.1 * max(0.0, 8.4 - lk)}}}}
    return rec, None


class CountingExecutor(SerialExecutor):
    """Serial, counts jobs, and 'dies' (KeyboardInterrupt) after ``kill_after`` of them."""

    def __init__(self, kill_after=None):
        self.jobs, self.kill_after = 0, kill_after

    def map_unordered(self, fn, jobs):
        for job in jobs:
            if self.kill_after is not None and self.jobs >= self.kill_after:
                raise KeyboardInterrupt
            self.jobs += 1
            yield job, fn(job), None


def toy_run(tmp, study, executor):
    ev = Evaluations(study, ResultStore(tmp), executor, {}, {}, 1.0)
    hist = run_generations(study, ev)
    return ev, hist


@pytest.fixture
def toy(monkeypatch):
    monkeypatch.setattr(optimizer, "evaluate_design", lambda job: toy_record(job))


def test_finds_the_constrained_optimum_of_a_mixed_problem(toy, tmp_path):
    study = loads_study(TOY.format(pop=20, gens=20, mass="false"))
    ev, _ = toy_run(tmp_path, study, CountingExecutor())
    scores = [ev.score(ev.records[k]) for k in ev.order]
    best = min((s for s in scores if s["feasible"]), key=lambda s: s["objectives"]["foundation"])
    v = best["values"]
    assert v["case.seat_layout"] == "even" and 8 <= v["case.n_isolators"] <= 10
    assert abs(math.log10(v["case.isolator_stiffness"]) - 7.9) < 0.06        # on the constraint, not at 10^7.5
    assert v["case.isolator_damping"] < 3e4                                     # damping term < 0.05 of 0.16
    assert best["objectives"]["foundation"] == pytest.approx(0.16, abs=0.06)
    assert any(not s["feasible"] for s in scores)                               # it did look across the limit


def test_front_of_two_objectives_is_nondominated_and_feasible(toy, tmp_path):
    study = loads_study(TOY.format(pop=20, gens=12, mass="true"))
    ev, _ = toy_run(tmp_path, study, CountingExecutor())
    scores = [ev.score(ev.records[k]) for k in ev.order]
    front = pareto_set(study, scores)
    assert len(front) >= 5 and all(s["feasible"] for s in front)
    # the true front: even seats, k on the constraint (both objectives want it low), the lowest damping,
    # n = 3 (light) ... 9: foundation 0.16 + 0.05 (n - 9)^2, mass 13.09 n kg
    def true(n):
        return 0.16 + 0.05 * (n - 9) ** 2, n * (5 + 10 * 10 ** 7.9 / 1e8 + 10 * 1e4 / 6.6e5)
    near = set()
    for s in front:
        n = s["values"]["case.n_isolators"]
        f, m = true(n)
        assert s["objectives"]["foundation"] >= f - 1e-9 and s["objectives"]["mass"] >= m - 0.1   # none beats it
        if s["objectives"]["foundation"] <= f + 0.1 and s["objectives"]["mass"] <= 1.1 * m:
            near.add(n)
    assert len(near) >= 4 and min(near) <= 5 and max(near) >= 8
    F = np.array([[s["objectives"][k] for k in study.objectives] for s in front])
    assert len(nondominated(F)) == len(F)
    feas = np.array([[s["objectives"][k] for k in study.objectives] for s in scores if s["feasible"]])
    for f in feas:                                                             # nothing feasible beats the front
        assert not np.any(np.all(F >= f, axis=1) & np.any(F > f, axis=1))


def test_killed_run_resumes_from_the_store_without_recomputing(toy, tmp_path):
    study = loads_study(TOY.format(pop=8, gens=4, mass="true"))
    ref_ev, ref_hist = toy_run(tmp_path / "ref", study, CountingExecutor())
    killed = CountingExecutor(kill_after=13)
    with pytest.raises(KeyboardInterrupt):
        toy_run(tmp_path / "run", study, killed)
    kept = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "run" / "cases").glob("*.json")}
    assert len(kept) == 13
    again = CountingExecutor()
    ev, hist = toy_run(tmp_path / "run", study, again)
    assert again.jobs == ref_ev.computed - 13 and ev.reused == 13               # nothing lost, nothing recomputed
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "run" / "cases").glob("*.json") if p.name in kept} == kept
    assert ev.order == ref_ev.order                                            # the same designs in the same order
    assert [h["best_feasible"] for h in hist] == [h["best_feasible"] for h in ref_hist]


def test_separation_from_the_excitation_bands():
    res = Resonance((0.9, 1.1), ("fs1",), 0.1, 400.0, 0.5, 2.5)
    modes = {"frequencies_Hz": [45.0, 70.0, 500.0, 30.0, 35.0], "damping_ratios": [0.05, 0.05, 0.01, 0.5, 0.05],
             "case_energy": [0.9, 0.9, 0.9, 0.9, 0.1]}
    sep, where = separation(modes, res, {"fs1": 50.0}, 1.0)       # band [45, 55] Hz
    assert sep == pytest.approx(0.0) and where["mode_Hz"] == 45.0  # on the band's edge
    modes["frequencies_Hz"][0] = 40.0
    sep, where = separation(modes, res, {"fs1": 50.0}, 1.0)
    assert sep == pytest.approx(1 - 40 / 45) and where["order"] == "fs1"
    # 500 Hz is above the limit, 30 Hz too well damped (AF 1 < 2.5), 35 Hz mostly in the train: not considered
    modes["frequencies_Hz"][0], modes["frequencies_Hz"][1] = 60.0, 70.0
    assert separation(modes, res, {"fs1": 50.0}, 1.0)[0] == pytest.approx(60 / 55 - 1)


def test_design_toml_round_trips_the_resolved_config(tmp_path):
    from mbs.studies.sweep.cases import resolved_config
    cfg = from_dict({**load().as_dict(), "overrides": {"mass.s1": 12.0}})
    cfg = cfg.with_changes(errors=cfg.errors.__class__(**{**vars(cfg.errors), "pin_errors_radial": {"m2": 2e-6}}))
    p = tmp_path / "design.toml"
    p.write_text(to_toml(resolved_config(cfg)))
    assert load(p) == cfg


@pytest.mark.parametrize("patch, message", [
    (('"case.seat_layout" = ["even", "bottom"]', '"case.seat_layout" = ["even", "ring"]'), "variables.case.seat_layout: give"),
    (('low = 3, high = 18', 'low = 2, high = 18'), "variables.case.n_isolators.low: expected an integer >= 3"),
    (('low = "10 N/um"', 'low = "10 kg"'), "variables.case.isolator_stiffness.low: '10 kg' has the wrong unit"),
    (("foundation = true", "foundation = false"), "objectives: choose at least one"),
    (("lsc = { encased = 1.05 }", "lsc = { encased = 0.9 }"), "constraints.lsc.encased: 0.9 is out of range"),
    (("lsc = { encased = 1.05 }", 'bearing_peak = { planet_x = "1 kN" }'), "constraints.bearing_peak.planet_x: matches none"),
    (("[constraints]", "[constraints.resonance]\nspeed_range = [\"3000 rpm\"]\n[constraints]"),
     "constraints.resonance.speed_range: give [low, high]"),
    (("seed = 4", "seed = 4\nreference = [\"nope.toml\"]"), "optimize.reference: file"),
    (("population = 8", "population = 1"), "optimize.population: expected an integer >= 2"),
])
def test_bad_studies_are_one_line_errors_and_write_nothing(tmp_path, patch, message):
    text = TOY.format(pop=8, gens=2, mass="false").replace(*patch)
    with pytest.raises(ConfigError) as e:
        loads_study(text, base_dir=tmp_path)
    assert str(e.value).startswith(message) and "\n" not in str(e.value)
    p = tmp_path / "study.toml"
    p.write_text(text)
    r = CliRunner().invoke(app, ["optimize", str(p), "--out", str(tmp_path / "opt")])
    assert r.exit_code == 2 and ("error: " + message) in r.output, r.output
    assert not (tmp_path / "opt").exists()


REAL = """
[optimize]
population = 2
generations = 2
seed = 2
report = 1
[config]
solver.n_mesh_periods = 40
bearings.theory = "short"
[variables]
"case.n_isolators" = { low = 3, high = 18 }
"case.isolator_stiffness" = { low = "10 N/um", high = "800 N/um" }
"case.seat_layout" = ["even", "bottom"]
[objectives]
foundation = true
mass = true
[constraints]
lsc = { encased = 1.1 }
bearing_peak = { input = "6 kN" }
[constraints.resonance]
speed_range = ["2700 rpm", "3300 rpm"]
orders = ["fp", "fs1"]
"""


@pytest.mark.slow
def test_command_killed_and_resumed_on_the_reduced_case(tmp_path):
    study, out = tmp_path / "study.toml", tmp_path / "opt"
    study.write_text(REAL)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-c", "from mbs.cli import app; app()", "optimize", str(study), "--out", str(out), "--serial"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    t0 = time.time()
    while len(list((out / "cases").glob("*.json"))) < 2 and proc.poll() is None and time.time() - t0 < 120:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")}
    assert len(kept) >= 2 and not (out / "pareto.json").exists()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    after = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")}
    assert {k: after[k] for k in kept} == kept                        # nothing recomputed, nothing lost
    doc = json.loads((out / "pareto.json").read_text())
    assert doc["evaluations"]["reused_from_store"] == len(kept)
    assert doc["evaluations"]["computed"] == len(after) - len(kept)
    assert doc["pareto"] and all(d["feasible"] for d in doc["designs"] if d["pareto"])
    best = doc["chosen"]["best_foundation"]
    summary = json.loads((out / "designs" / "best_foundation" / "summary.json").read_text())   # its gearbox run
    entry = next(d for d in doc["designs"] if d["key"] == best)
    assert summary["foundation_force_N"]["rms_dynamic"] == pytest.approx(entry["objectives"]["foundation"], rel=1e-3)
    assert {"pareto.png", "history.png", "report.md"} <= {p.name for p in out.iterdir()}
