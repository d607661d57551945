"""Run the missing cases of a sweep through an executor into a :class:`~.store.ResultStore`."""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .cases import Case, dimensions, generate_cases
from .executors import Executor, make_executor
from .spec import SweepSpec
from .store import ResultStore
from .worker import failure_record, run_case, warm_up
from gearbox_base.progress import status


@dataclass
class SweepReport:
    out: Path
    n_cases: int
    computed: int = 0            # cases run by this call
    failed_now: int = 0          # of which failed
    reused: int = 0              # already in the store
    done: int = 0                # totals in the store after the call
    failed: int = 0
    pending: int = 0
    elapsed_s: float = 0.0
    executor: str = ""
    figures: list = field(default_factory=list)
    case_times_s: list = field(default_factory=list)
    left_to_others: dict = field(default_factory=dict)   # key -> pid@host of the live process computing it

    def line(self) -> str:
        text = (f"{self.n_cases} cases: {self.computed} computed ({self.failed_now} failed), {self.reused} reused from the store; "
                f"store: {self.done} done, {self.failed} failed, {self.pending} pending; {self.elapsed_s:.1f} s on {self.executor}")
        if self.left_to_others:
            owners = sorted(set(self.left_to_others.values()))
            text += (f"; {len(self.left_to_others)} case(s) left to the sweep running as {', '.join(owners)} "
                     "(it writes the complete sweep.nc when it ends)")
        return text


def pending_cases(store: ResultStore, cases: list[Case], retry_failed: bool = False) -> list[Case]:
    todo = []
    for c in cases:
        rec = store.read(c.key)
        if rec is None or (retry_failed and rec.get("status") != "done"):
            todo.append(c)
    return todo


class _Bar:
    """Progress over cases: a rich bar on a terminal, plain lines every few seconds in a log."""

    def __init__(self, total: int, enabled: bool, description: str = "cases"):
        self.prog = None
        self.failed, self.done, self.total = 0, 0, total
        if enabled and total:
            from gearbox_base.progress import Progress
            self.prog = Progress(f"sweep {description}", total).__enter__()
            self.prog.update(0, info=f"0/{total}, failed 0")

    def advance(self, failed: bool):
        self.failed += failed
        self.done += 1
        if self.prog is not None:
            self.prog.update(self.done, info=f"{self.done}/{self.total}, failed {self.failed}")

    def close(self, complete: bool):
        """``complete``: every case was computed here or found done (or left to another live sweep)."""
        if self.prog is not None:
            if complete:
                self.prog.update(self.total)
            self.prog.__exit__(None, None, None)


def _claimed_jobs(store: ResultStore, todo: list[Case], save: bool, rep: "SweepReport", claimed: set,
                  retry_failed: bool = False):
    """The jobs of ``todo`` this process may compute, each claimed when it is taken; cases that another
    live process has claimed are left to it (and retried once at the end, in case it died)."""
    since = time.time()
    taken_first, taken_again = {}, {}
    yield from _claim_each(store, todo, save, rep, claimed, retry_failed, since, taken_first)
    yield from _claim_each(store, [c for c, _ in taken_first.values()], save, rep, claimed, retry_failed, since,
                           taken_again)
    rep.left_to_others.update({key: why for key, (_, why) in taken_again.items()})


def _claim_each(store, cases, save, rep, claimed, retry_failed, since, taken: dict):
    """Claim and yield the job of each case; a done case counts as reused, one that another live process
    has claimed goes to ``taken`` (key -> (case, its claim))."""
    for c in cases:
        why = store.claim(c.key, retry_failed, since)
        if why is None:
            claimed.add(c.key)
            yield c.job(save)
        elif why == "done":
            rep.reused += 1
        else:
            taken[c.key] = (c, why)


def run_sweep(spec: SweepSpec, out, executor: Executor | None = None, progress: bool = False,
              retry_failed: bool = False, figures: bool = True,
              on_record: Callable[[dict], None] | None = None, cases: list[Case] | None = None) -> SweepReport:
    """Compute every case of ``spec`` that ``out`` does not hold yet; write the combined view and figures.

    ``executor`` defaults to a LocalCluster sized to the machine (closed afterwards).  Each case
    is written to the store the moment it finishes; ``on_record`` is called after each write.
    ``cases``: :func:`generate_cases` of ``spec`` if the caller has them already.  An interruption
    (KeyboardInterrupt, a kill) loses only the running cases and writes nothing else: the combined view and
    the figures are written only by a call that ends normally.
    """
    t0 = time.perf_counter()
    cases = generate_cases(spec) if cases is None else cases    # all validation before anything is written
    store = ResultStore(out)
    store.remove_stale()
    manifest = store.write_manifest(spec, cases, dimensions(spec))
    todo = pending_cases(store, cases, retry_failed)
    rep = SweepReport(Path(out), len(cases), reused=len(cases) - len(todo))
    own = executor is None and bool(todo)
    if own:
        executor = make_executor()
    rep.executor = executor.describe() if executor is not None else "-"
    bar = _Bar(len(todo), progress)
    claimed: set = set()
    try:
        if todo:
            _prepare(executor, todo, progress)
            jobs = _claimed_jobs(store, todo, spec.save_results, rep, claimed, retry_failed)
            for job, result, exc in executor.map_unordered(run_case, jobs):
                record, ds = result if exc is None else (failure_record(job, exc), None)
                store.write(record, ds)
                store.release(job["key"])
                claimed.discard(job["key"])
                rep.computed += 1
                rep.failed_now += record["status"] != "done"
                if record.get("elapsed_s") is not None:
                    rep.case_times_s.append(record["elapsed_s"])
                bar.advance(record["status"] != "done")
                if on_record is not None:
                    on_record(record)
    finally:
        for key in claimed:           # interrupted: give the unfinished cases back
            store.release(key)
        bar.close(complete=sys.exc_info()[0] is None)
        if own:
            executor.close()
    st = store.status(manifest)       # not after an interruption: it keeps only the finished cases
    rep.done, rep.failed, rep.pending = len(st["done"]), len(st["failed"]), len(st["pending"])
    if st["done"] or st["failed"]:
        ds = store.write_combined(manifest)
        if figures and st["done"]:
            from .figures import sweep_figures
            rep.figures = sweep_figures(ds, store.root / "figures")
    rep.elapsed_s = time.perf_counter() - t0
    return rep


def _prepare(executor: Executor, todo: list[Case], progress: bool = False):
    """Reduced-case cases: build the level-1 case shells once here (reduced_case caches them on disk,
    keyed by content), then load them into every worker with one pinned task, so that the cases
    themselves only do the level-2 isolator assembly and no worker repeats the level-1 work."""
    reduced = [c for c in todo if c.config.get("case", {}).get("model") == "reduced"
               and not c.config.get("case", {}).get("file") and "lumped_stage" not in c.config]
    if not reduced:
        return
    from contextlib import nullcontext

    job = reduced[0].job()
    with status("reduced case shells (built once, then cached)") if progress else nullcontext():
        warm_up(job)
    if executor.name != "serial":
        try:
            with status(f"loading the shells into {executor.n_workers} worker(s)") if progress else nullcontext():
                executor.run_everywhere(warm_up, job)
        except Exception:  # warm-up is an optimisation only
            pass
