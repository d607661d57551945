"""The optimisation loop: pymoo's mixed-variable genetic algorithm, every design through the sweep store.

pymoo (``MixedVariableGA`` with NSGA-II's rank-and-crowding survival: integers, log-scaled reals and
choices in one genome) proposes a generation; its designs are looked up in the content-addressed
store (:class:`mbs.studies.sweep.ResultStore`, keyed by a hash of the design's resolved config, the
evaluator and the film loads) and only the missing ones are computed, through the executor of
``gearbox sweep``.  The algorithm is seeded and the scores are pure functions of the records, so a
killed run started again replays the same generations from the store -- nothing lost, nothing
recomputed -- and goes on where it stopped.  Each design is claimed before it is computed (the claims of
:class:`~mbs.studies.sweep.store.ResultStore`), so two runs on one store compute each design once: a
design the other run has claimed is waited for and its record shared (a claim of a dead run is taken over).
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..sweep.executors import Executor
from ..sweep.store import ResultStore
from gearbox_base.ticker import Ticker
from .evaluate import EVALUATOR, assess, evaluate_design
from .study import DesignStudy
from ...model.config import from_dict
from ..sweep.cases import resolved_config
from ..sweep.spec import set_path

POLL_S = 0.5          # s between looks at the designs another run on the store is computing
BIG = 1e30            # objective of a design without a steady state (pymoo needs finite numbers)
SIGNIFICANT = 3       # stiffness and damping taken to 3 significant digits (an isolator catalogue's resolution)


def _round(x: float) -> float:
    return float(f"{x:.{SIGNIFICANT}g}")


def pymoo_variables(study: DesignStudy) -> dict:
    from pymoo.core.variable import Choice, Integer, Real
    out = {}
    for v in study.variables:
        if v.kind == "integer":
            out[v.path] = Integer(bounds=(int(v.low), int(v.high)))
        elif v.kind == "log":
            out[v.path] = Real(bounds=(math.log10(v.low), math.log10(v.high)))
        else:
            out[v.path] = Choice(options=list(v.choices))
    return out


def decode(study: DesignStudy, x: dict) -> dict:
    """Design variable values (SI; reals rounded to the catalogue resolution) of a pymoo genome."""
    out = {}
    for v in study.variables:
        g = x[v.path]
        out[v.path] = int(g) if v.kind == "integer" else _round(10 ** float(g)) if v.kind == "log" else str(g)
    return out


def design_config(study: DesignStudy, values: dict) -> dict:
    """Resolved config table of a design: the study's gearbox with the variable values."""
    t = copy.deepcopy(study.base)
    for path, x in values.items():
        set_path(t, path, x)
    return resolved_config(from_dict(t))


def design_key(config: dict, solver: str, loads: dict) -> str:
    text = json.dumps({"config": config, "solver": solver, "evaluator": EVALUATOR, "loads": loads},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:20]


@dataclass
class Evaluations:
    """Evaluate designs through the store and the executor; counts what was computed and reused."""
    study: DesignStudy
    store: ResultStore
    executor: Executor | None
    loads: dict
    excitation_Hz: dict
    speed: float
    computed: int = 0
    reused: int = 0
    records: dict = field(default_factory=dict)      # key -> record
    order: list = field(default_factory=list)        # keys in first-seen order
    _mine: set = field(default_factory=set)          # designs claimed by this process, not written yet
    _listed: set = field(default_factory=set)        # keys in order

    def job(self, values: dict) -> dict:
        cfg = design_config(self.study, values)
        return {"key": design_key(cfg, self.study.solver, self.loads), "config": cfg, "loads": self.loads,
                "solver": self.study.solver, "values": values}

    def run(self, values: list[dict], tick: Ticker | None = None) -> list[dict]:
        """Scores (:func:`assess`) of the designs, computing those not in the store."""
        jobs = [self.job(v) for v in values]
        todo, seen = [], set()
        for j in jobs:
            rec = self.records.get(j["key"]) or self.store.read(j["key"])
            if rec is not None and rec.get("evaluator") == EVALUATOR:
                self._keep(rec, reused=True)
            elif j["key"] not in seen:
                seen.add(j["key"])
                todo.append(j)
        if tick is not None:
            tick.advance(len(jobs) - len(todo))
        while todo:         # claimed here: computed; claimed by another live run on the store: waited for
            theirs: list = []
            self._compute(self._claimed(todo, theirs, tick), tick)
            todo = theirs
            if todo:
                time.sleep(POLL_S)
        for j in jobs:      # first-seen order is proposal order, whoever computed a design and when
            if j["key"] not in self._listed:
                self._listed.add(j["key"])
                self.order.append(j["key"])
        return [self.score(self.records[j["key"]]) for j in jobs]

    def _claimed(self, todo: list[dict], theirs: list, tick):
        """The jobs of ``todo`` this process claims, each claimed as the executor takes it (so two runs share a
        generation); those another live process has claimed go to ``theirs``, records that have appeared
        meanwhile are kept as reused."""
        for j in todo:
            why = self.store.claim(j["key"])
            if why is None:
                self._mine.add(j["key"])
                yield j
            elif why == "done" and (rec := self.store.read(j["key"])) is not None:
                self._keep(rec, reused=True)
                if tick is not None:
                    tick.advance()
            else:
                theirs.append(j)

    def _compute(self, jobs, tick) -> None:
        if self.executor is None:
            raise RuntimeError("designs to compute but no executor")
        try:
            for job, res, exc in self.executor.map_unordered(evaluate_design, jobs):
                if exc is not None:
                    from ..sweep.worker import failure_record
                    rec = {**failure_record(job, exc), "evaluator": EVALUATOR}
                else:
                    rec = res[0]
                self.store.write(rec)
                self.store.release(rec["key"])
                self._mine.discard(rec["key"])
                self._keep(rec, reused=False)
                if tick is not None:
                    tick.advance()
        finally:
            for key in self._mine:  # interrupted: give the unfinished designs back
                self.store.release(key)
            self._mine.clear()

    def _keep(self, rec: dict, reused: bool):
        if rec["key"] not in self.records:
            self.records[rec["key"]] = rec
            self.reused += reused
            self.computed += not reused

    def score(self, rec: dict) -> dict:
        return {"key": rec["key"], **assess(rec, self.study, self.excitation_Hz, self.speed)}


def objective_matrix(study: DesignStudy, scores: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(F, G) for pymoo: objectives (inf -> BIG) and constraint values g (<= 0 met)."""
    F = np.array([[min(s["objectives"][k], BIG) for k in study.objectives] for s in scores], float)
    names = constraint_names(study)
    G = np.array([[s["constraints"][c]["g"] if c in s["constraints"] else 1.0 for c in names] for s in scores], float)
    return F, G


def constraint_names(study: DesignStudy) -> list[str]:
    return (["stable"] + [f"lsc.{k}" for k in study.lsc_limits] + [f"bearing_peak.{k}" for k in study.peak_limits]
            + (["resonance"] if study.resonance is not None else []))


def run_generations(study: DesignStudy, ev: Evaluations, progress: bool = False) -> list[dict]:
    """The genetic algorithm; per generation: its scores, the number computed and the best feasible."""
    from pymoo.algorithms.moo.nsga2 import RankAndCrowding
    from pymoo.core.evaluator import Evaluator
    from pymoo.core.mixed import MixedVariableGA
    from pymoo.core.problem import Problem

    class IsolatorProblem(Problem):
        def __init__(self):
            super().__init__(vars=pymoo_variables(study), n_obj=len(study.objectives),
                             n_ieq_constr=len(constraint_names(study)))
            self.last = []

        def _evaluate(self, X, out, *args, **kwargs):
            self.last = ev.run([decode(study, x) for x in X], tick)
            out["F"], out["G"] = objective_matrix(study, self.last)

    problem = IsolatorProblem()
    algorithm = MixedVariableGA(pop_size=study.population, survival=RankAndCrowding())
    algorithm.setup(problem, termination=("n_gen", study.generations), seed=study.seed, verbose=False)
    history = []
    with Ticker(study.population * study.generations, "designs", enabled=progress) as tick:
        for gen in range(1, study.generations + 1):
            before = ev.computed
            pop = algorithm.ask()
            Evaluator().eval(problem, pop)
            algorithm.tell(infills=pop)
            best = _best(study, [ev.score(ev.records[k]) for k in ev.order])
            history.append({"generation": gen, "designs": len(pop), "computed": ev.computed - before,
                            "scores": problem.last, "best_feasible": best})
            if progress:
                import sys
                print(f"generation {gen}/{study.generations}: {len(pop)} designs ({history[-1]['computed']} computed), "
                      f"{sum(s['feasible'] for s in problem.last)} feasible; best feasible so far: "
                      + (", ".join(f"{k} {v:.4g}" for k, v in best.items()) if best else "none"), file=sys.stderr,
                      flush=True)
    return history


def _best(study: DesignStudy, scores: list[dict]) -> dict:
    feas = [s for s in scores if s["feasible"]]
    return {k: min(s["objectives"][k] for s in feas) for k in study.objectives} if feas else {}
