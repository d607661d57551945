"""What a worker does with one case: build its own model from the config dict, solve, summarise.

Nothing but plain data crosses the process boundary (Exudyn objects cannot be pickled): the job
is a dict with the resolved config, the answer is a JSON-native record (and, on request, the
case's results Dataset).  Any exception becomes a ``failed`` record; the sweep goes on.
"""
from __future__ import annotations

import json
import os
import socket
import time
import traceback

from .threads import single_thread
from ... import api
from ...model.config import from_dict


def run_case(job: dict):
    """``(record, dataset or None)`` for one job made by :meth:`mbs.studies.sweep.cases.Case.job`."""
    record = {"key": job["key"], "values": job["values"], "solver": job["solver"], "config": job["config"],
              "worker": f"{socket.gethostname()}:{os.getpid()}"}
    t0 = time.perf_counter()
    ds = None
    try:
        with single_thread():
            cfg = from_dict(job["config"])
            t = time.perf_counter()
            case = api.load_case(cfg)
            t_case = time.perf_counter() - t
            t = time.perf_counter()
            system = api.build_system(cfg, case=case)
            t_build = time.perf_counter() - t
            t = time.perf_counter()
            res = api.run(cfg, solver=job["solver"], system=system)
            summary = json.loads(json.dumps(res.summary()))
            t_solve = time.perf_counter() - t
            if job.get("save_results"):
                ds = res.to_dataset()
        record.update(status="done", summary=summary,
                      timings={"case_s": t_case, "build_s": t_build, "solve_s": t_solve})
    except Exception as e:  # recorded, never raised: one bad case must not stop the sweep
        msg = str(e).splitlines()[0] if str(e) else ""
        record.update(status="failed", error={"type": type(e).__name__, "message": msg,
                                              "traceback": traceback.format_exc(limit=20)})
    record["elapsed_s"] = time.perf_counter() - t0
    record["finished_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    return record, ds


def failure_record(job: dict, exc: BaseException) -> dict:
    """Record for a case whose worker died or whose task was lost (raised outside :func:`run_case`)."""
    return {"key": job["key"], "values": job["values"], "solver": job["solver"], "config": job["config"],
            "status": "failed", "error": {"type": type(exc).__name__, "message": (str(exc).splitlines() or [""])[0],
                                          "traceback": "".join(traceback.format_exception(exc, limit=5))},
            "elapsed_s": None, "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def warm_up(job: dict) -> float:
    """Build the case superelement of ``job`` once (fills the reduced-case caches); seconds taken."""
    t = time.perf_counter()
    try:
        with single_thread():
            api.load_case(from_dict(job["config"]))
    except Exception:
        pass
    return time.perf_counter() - t
