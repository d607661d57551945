"""Run an isolator-design study: static loads once, the reference designs, the generations, the Pareto set."""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from ..sweep.executors import Executor
from ..sweep.store import ResultStore
from gearbox_base.ticker import Ticker
from .optimizer import Evaluations, run_generations
from .pareto import pareto_set
from .study import VARIABLES, DesignStudy
from ... import api
from ...analyses.campbell import excitation
from ..montecarlo.responses import nominal_loads
from ..sweep import generate_cases, load_spec
from ..sweep.spec import get_path


@dataclass
class OptimizeResult:
    study: DesignStudy
    designs: list              # scores of the designs the algorithm proposed, first-seen order
    references: list           # (label, score) of the reference sweeps' isolator settings
    front: list                # feasible, non-dominated designs
    history: list              # per generation (see optimizer.run_generations)
    computed: int
    reused: int
    loads: dict
    records: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)


def nominal(study: DesignStudy) -> tuple[dict, dict, float]:
    """Static film loads of the study's gearbox (its own isolators), excitation frequencies [Hz] and speed."""
    cfg = study.config()
    system = api.build_system(cfg)
    return nominal_loads(system), excitation(cfg), cfg.operating.input_speed


def reference_designs(study: DesignStudy) -> list[tuple[str, dict]]:
    """(label, isolator settings) of every case of the study's reference sweeps, laid on the study's gearbox."""
    out = []
    for path in study.references:
        for c in generate_cases(load_spec(path)):
            out.append((f"{Path(path).name} #{c.index}", {p: get_path(c.config, p) for p in VARIABLES}))
    return out


def run_optimize(study: DesignStudy, out, executor: Executor, progress: bool = False) -> OptimizeResult:
    """Evaluate the references and every generation (store in ``out``/cases); the Pareto set."""
    t0 = time.perf_counter()
    refs = reference_designs(study)          # validate the reference sweeps before any work
    loads, exc, speed = nominal(study)
    t1 = time.perf_counter()
    ev = Evaluations(study, ResultStore(out), executor, loads, exc, speed)
    ref_scores = []
    if refs:
        with Ticker(len(refs), "reference designs", enabled=progress) as tick:
            ref_scores = list(zip([r[0] for r in refs], ev.run([r[1] for r in refs], tick)))
    ref_keys = {s["key"] for _, s in ref_scores}
    t2 = time.perf_counter()
    history = run_generations(study, ev, progress)
    t3 = time.perf_counter()
    designs = [ev.score(ev.records[k]) for k in ev.order if k not in ref_keys]
    proposed = {s["key"] for h in history for s in h["scores"]}
    designs += [ev.score(ev.records[k]) for k in ev.order if k in ref_keys and k in proposed]
    return OptimizeResult(study, designs, ref_scores, pareto_set(study, designs), history, ev.computed, ev.reused,
                          loads, dict(ev.records),
                          {"static_loads_s": t1 - t0, "references_s": t2 - t1, "generations_s": t3 - t2,
                           "total_s": time.perf_counter() - t0})
