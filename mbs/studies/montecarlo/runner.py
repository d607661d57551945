"""Run a Monte-Carlo study: unit responses once, then sample chunks, both through an executor.

1. the error-free gearbox of the study is built once (film coefficients iterated to its static loads);
2. one steady state per unit error (:mod:`.responses`), as executor jobs;
3. the evaluation tables (:mod:`.tables`) are shipped once to every worker;
4. chunks of samples are drawn and evaluated where they run (:mod:`.evaluate`): a chunk job carries
   only ``(seed, chunk index, size)``, so the samples do not depend on the executor.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..sweep.executors import Executor
from ..sweep.threads import single_thread
from gearbox_base.ticker import Ticker
from .study import MonteCarloStudy
from .variables import Variable, base_table, draw, unit_table, variables
from ... import api
from ...model.config import from_dict
from .evaluate import evaluate
from .responses import nominal_loads, unit_job
from .tables import build_tables
from .chunks import ChunkStore, fingerprint


@dataclass
class MonteCarloResult:
    study: MonteCarloStudy
    variables: list
    input_names: list          # sampled inputs (SI: m, rad)
    unit_names: list           # unit responses, in coefficient order after the error-free one
    quantities: list           # bearings, then "foundation"
    planets: dict              # "lsc.<stage>.<kind>" -> planet numbers
    inputs: np.ndarray         # (n, n_inputs)
    outputs: dict              # name -> (n,) or (n, k), see mbs.studies.montecarlo.evaluate
    seed: int
    timings: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    chunks: ChunkStore | None = None     # where the finished chunks are kept (dropped once the results are written)

    @property
    def n(self) -> int:
        return len(self.inputs)


def chunk_job(job: dict) -> dict:
    """Draw and evaluate one chunk: ``{"key", "tables", "variables", "seed", "chunk", "n"}``."""
    with single_thread():
        inputs, C = draw(job["variables"], job["seed"], job["chunk"], job["n"])
        return {"chunk": job["chunk"], "inputs": inputs, "outputs": evaluate(job["tables"], C)}


def prepare(study: MonteCarloStudy, progress: bool = False) -> dict:
    """The error-free config, its static loads and the unit jobs (validates everything first)."""
    cfg = study.config()
    vars_ = variables(study, cfg)
    base = base_table(study, cfg)
    base_cfg = from_dict(base)
    t = time.perf_counter()
    system = api.build_system(base_cfg)
    api.check_stability(system)
    loads = nominal_loads(system)
    units = [u for v in vars_ for u in v.units]
    jobs = [{"key": "error-free", "config": base, "loads": loads, "solver": study.solver, "loaded": True, "layout": True}]
    jobs += [{"key": u, "config": unit_table(base, u), "loads": loads, "solver": study.solver, "loaded": False}
             for u in units]
    return {"variables": vars_, "units": units, "jobs": jobs, "base": base, "loads": loads,
            "build_s": time.perf_counter() - t}


def unit_responses(prep: dict, executor: Executor, progress: bool = False) -> list[dict]:
    """Histories of the error-free response and every unit, in coefficient order."""
    got = {}
    with Ticker(len(prep["jobs"]), "unit responses", enabled=progress) as tick:
        for job, res, exc in executor.map_unordered(unit_job, prep["jobs"]):
            if exc is not None:
                raise RuntimeError(f"unit response {job['key']}: {type(exc).__name__}: {exc}") from exc
            got[job["key"]] = res
            tick.advance()
    return [got[j["key"]] for j in prep["jobs"]]


def _sample_chunks(jobs: list[dict], executor: Executor, store: ChunkStore | None, tick) -> tuple[dict, int]:
    """Every chunk's result by index, and how many were stored: those loaded, the others computed (and stored
    the moment each finishes)."""
    parts, todo = {}, []
    for job in jobs:
        got = store.load(job["chunk"], job["n"]) if store is not None else None
        if got is None:
            todo.append(job)
        else:
            parts[job["chunk"]] = got
            tick.advance(job["n"])
    for job, res, exc in executor.map_unordered(chunk_job, todo):
        if exc is not None:
            raise RuntimeError(f"sample chunk {job['chunk']}: {type(exc).__name__}: {exc}") from exc
        if store is not None:
            store.save(res, job["n"])
        parts[res["chunk"]] = res
        tick.advance(job["n"])
    return parts, len(jobs) - len(todo)


def run_montecarlo(study: MonteCarloStudy, executor: Executor, samples: int | None = None, seed: int | None = None,
                   progress: bool = False, out=None) -> MonteCarloResult:
    """Every sample of the study (``samples``, ``seed`` default to the study's).  ``out``: the run's folder, where
    every finished chunk is kept (:mod:`.chunks`) and from which a killed run's chunks are reused."""
    n = study.samples if samples is None else samples
    seed = study.seed if seed is None else seed
    t0 = time.perf_counter()
    prep = prepare(study, progress)
    t1 = time.perf_counter()
    units = unit_responses(prep, executor, progress)
    t2 = time.perf_counter()
    tables = build_tables(units, units[0]["layout"], study.precision)
    layout = units[0]["layout"]
    del units
    handle = executor.scatter(tables)
    t3 = time.perf_counter()
    sizes = [min(study.chunk, n - s) for s in range(0, n, study.chunk)]
    jobs = [{"key": f"mc-{seed}-{study.chunk}-{i}", "tables": handle, "variables": prep["variables"], "seed": seed,
             "chunk": i, "n": m} for i, m in enumerate(sizes)]
    store = ChunkStore(out, fingerprint(tables), prep["variables"], seed, study.chunk) if out is not None else None
    if store is not None:
        store.clean()
    with Ticker(n, "samples", enabled=progress) as tick:
        parts, reused = _sample_chunks(jobs, executor, store, tick)
    ordered = [parts[i] for i in range(len(sizes))]
    outputs = {k: np.concatenate([p["outputs"][k] for p in ordered]) for k in ordered[0]["outputs"]}
    inputs = np.concatenate([p["inputs"] for p in ordered])
    t4 = time.perf_counter()
    vars_: list[Variable] = prep["variables"]
    return MonteCarloResult(study, vars_, [f"{v.family}.{name}" for v in vars_ for name in v.inputs], prep["units"],
                            tables.quantities, {f"lsc.{g.stage}.{g.kind}": g.planets for g in tables.lsc}, inputs,
                            outputs, seed,
                            {"static_build_s": prep["build_s"], "prepare_s": t1 - t0, "unit_responses_s": t2 - t1,
                             "tables_s": t3 - t2, "samples_s": t4 - t3, "total_s": t4 - t0},
                            {"window_s": tables.meta["window_s"], "time_samples": tables.meta["n_samples_time"],
                             "n_units": len(prep["units"]), "loads_N": prep["loads"], "executor": executor.describe(),
                             "chunk": study.chunk, "meshes": layout["meshes"], "chunks_reused": reused,
                             "base": prep["base"]}, store)
