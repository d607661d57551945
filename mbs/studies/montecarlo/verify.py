"""How good the linearisation is, measured: samples re-solved by the full ``gearbox run`` path.

The Monte Carlo superposes unit responses about the error-free gearbox with every film coefficient held
at its error-free static load (exact superposition: tests/test_montecarlo.py).  A full run of one
sample (``api.run``) iterates the films to that sample's own loads; the more heavily loaded planets'
films are stiffer there, which no fixed linearisation follows.  ``--verify N`` re-solves the first N
samples of the run that way (executor jobs) and states the largest differences, each relative to the
full run's value: B − 1 per stage and every planet's LSC − 1 (:func:`mbs.post.metrics.lsc_rel_diff`),
and the RMS (total, dynamic) and peak of every bearing force and of the foundation force.
"""
from __future__ import annotations

import numpy as np

from gearbox_base.ticker import Ticker
from ... import api
from ...model.config import from_dict
from ...post.metrics import lsc_rel_diff, rms_dynamic, rms_resultant
from ..sweep.executors import Executor
from ..sweep.threads import single_thread
from .variables import sample_table

RULE = ("(Monte Carlo − full run) / full run; load sharing as B − 1 and LSC − 1 (floor 1e-4); the full run "
        "iterates the films to the sample's own loads, the Monte Carlo holds them at the error-free ones")


def verify_job(job: dict) -> dict:
    """One sample's full run: its LSC per stage and the RMS and peak of every force (bearings, foundation)."""
    with single_thread():
        r = api.run(from_dict(job["config"]), solver=job["solver"])
    forces = {**r.bearing, **({"foundation": r.foundation} if r.foundation is not None else {})}
    return {"key": job["key"], "lsc": {st: r.lsc(st) for st in sorted({k[0] for k in r.lsc_periods})},
            "rms_total": {q: rms_resultant(F) for q, F in forces.items()},
            "rms_dynamic": {q: rms_dynamic(F) for q, F in forces.items()},
            "peak": {q: float(np.hypot(*F).max()) for q, F in forces.items()}}


def verify(res, n: int, executor: Executor, progress: bool = False) -> dict:
    """The largest differences of the Monte-Carlo outputs of the first ``n`` samples of ``res`` against
    their full runs (see the module docstring)."""
    jobs = [{"key": f"verify-{i}", "config": sample_table(res.meta["base"], res.variables, res.inputs[i]),
             "solver": res.study.solver} for i in range(n)]
    got = {}
    with Ticker(n, "verification (full runs)", enabled=progress) as tick:
        for job, out, exc in executor.map_unordered(verify_job, jobs):
            if exc is not None:
                raise RuntimeError(f"verification sample {job['key']}: {type(exc).__name__}: {exc}") from exc
            got[job["key"]] = out
            tick.advance()
    return differences(res, [got[f"verify-{i}"] for i in range(n)])


def differences(res, full: list[dict]) -> dict:
    """{"samples", "rule", "max_abs_rel_diff": {output: value}, "at": {output: where}} of ``full`` runs
    against the Monte-Carlo outputs of the same samples (in order)."""
    worst: dict[str, tuple[float, str]] = {}

    def note(key, value, where):
        if abs(value) >= abs(worst.get(key, (0.0, ""))[0]):
            worst[key] = (float(value), where)

    for i, f in enumerate(full):
        for st, lsc in f["lsc"].items():
            note(f"B.{st}", lsc_rel_diff(res.outputs[f"B.{st}"][i], lsc["B"]), f"sample {i}")
            for kind in ("external", "internal"):
                key = f"lsc.{st}.{kind}"
                if key in res.outputs:
                    for j, planet in enumerate(res.planets[key]):
                        note("lsc_per_planet", lsc_rel_diff(res.outputs[key][i, j], lsc[kind][j]),
                             f"sample {i}, {st} {kind} planet {planet}")
        for what in ("rms_total", "rms_dynamic", "peak"):
            for q, name in enumerate(res.quantities):
                ref = f[what].get(name)
                if ref:
                    note(what, (res.outputs[what][i, q] - ref) / ref, f"sample {i}, {name}")
    return {"samples": len(full), "rule": RULE,
            "max_abs_rel_diff": {k: abs(v) for k, (v, _) in worst.items()},
            "signed": {k: v for k, (v, _) in worst.items()}, "at": {k: w for k, (_, w) in worst.items()}}
