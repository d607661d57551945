"""Benchmark (run on demand, not a test): gearbox optimize (issue 20).

    python tests/benchmarks/bench_optimize.py [--study PATH] [--serial] [--no-replay]

1. Baseline measured in the same run: the sweep worker's time per case (``mbs.studies.sweep.worker.run_case``:
   iterated film loads, stability, Fourier steady state, summary) and the design evaluator's
   (``mbs.studies.optimize.evaluate.evaluate_design``: film loads of the study, damped modes, the same steady
   state and summary), medians over three cases of sweeps/paper_isolator_count.toml, and their ratio.
2. The example study (studies/optimize_isolators.toml: 6 generations x 16 designs, the 28 points of
   the paper's two sweeps as references, 3 design reports) from an empty store on the LocalCluster
   (or ``--serial``): wall and CPU time, designs computed, the median time per design, the load average.
3. The same command again on the complete store (every design from the store): the replay's wall time.

Target (issue 20): the example study <= 10 min on the 2-core machine.

Measured (2 vCPUs shared with another engineer's two processes, load average 3.4-5.8):
per case sweep worker 4.10 s, design evaluator 2.32 s (ratio 0.57: no film-load iteration and no
separate stability eigensolve; the modes are computed once, 0.6 s); the study from an empty store
661.6 s wall (11.0 min), 512 s CPU (this process, its workers and the per-case baseline), 123 designs
computed, median 9.7 s per design on a worker (2.3 s when run alone); replay on the complete store
53.4 s, 0 computed.  An earlier run of 7 generations: 12.6 min at load 5-7.  The CPU time puts the
study near 5-6 min on two free cores (two processes on these vCPUs run ~1.35x slower each).
Measured 2026-12-18 02:37 on the quiet machine (load 2.3-2.9, nothing else running), code of 6267e03:
per case sweep worker 2.92 s, design evaluator 1.70 s (ratio 0.58); the study from an empty store
184.6 s wall (3.1 min), 331 s CPU, 123 designs, median 2.56 s a design; best feasible foundation
dynamic RMS 41.9 N (4 isolators, 42.4 N/um, 2.85e4 N*s/m, even) against 110 N for the best reference:
lower than every reference; replay 18.2 s, 0 computed (ratio 0.099).  Target met.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def cpu_s() -> float:
    import resource
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def per_case(study):
    from mbs.studies.optimize.optimizer import Evaluations
    from mbs.studies.optimize.evaluate import evaluate_design
    from mbs.studies.optimize.runner import nominal
    from mbs.studies.sweep import generate_cases, load_spec
    from mbs.studies.sweep.store import ResultStore
    from mbs.studies.sweep.worker import run_case
    cases = generate_cases(load_spec(ROOT / "sweeps" / "paper_isolator_count.toml"))[::6][:3]
    run_case(cases[0].job())                                   # warm the caches (shells, imports)
    sweep = [run_case(c.job())[0]["elapsed_s"] for c in cases]
    loads, exc, speed = nominal(study)
    with tempfile.TemporaryDirectory() as d:
        ev = Evaluations(study, ResultStore(d), None, loads, exc, speed)
        design = [evaluate_design(ev.job({p: c.config["case"][p.split(".")[1]] for p in
                                          ("case.n_isolators", "case.isolator_stiffness", "case.isolator_damping",
                                           "case.seat_layout")}))[0]["elapsed_s"] for c in cases]
    return statistics.median(sweep), statistics.median(design)


def run_study(study_path: Path, out: Path, serial: bool):
    from mbs.studies.optimize.report import write
    from mbs.studies.optimize.runner import run_optimize
    from mbs.studies.optimize.study import load_study
    from mbs.studies.sweep.executors import make_executor
    st = load_study(study_path)
    t0, c0 = time.perf_counter(), cpu_s()
    ex = make_executor(serial=serial)
    try:
        res = run_optimize(st, out, ex)
    finally:
        ex.close()
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        doc = write(res, Path(tmp))
    return res, doc, time.perf_counter() - t0, cpu_s() - c0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=str(ROOT / "studies" / "optimize_isolators.toml"))
    ap.add_argument("--serial", action="store_true")
    ap.add_argument("--no-replay", action="store_true")
    a = ap.parse_args()
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)
    from mbs.studies.optimize.study import load_study
    print(f"load average before: {load()}")
    t_sweep, t_design = per_case(load_study(a.study))
    print(f"per case (medians of 3): sweep worker {t_sweep:.2f} s, design evaluator {t_design:.2f} s "
          f"(ratio {t_design / t_sweep:.2f})")
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "opt"
        res, doc, wall, cpu = run_study(Path(a.study), out, a.serial)
        times = [r["elapsed_s"] for r in res.records.values() if r.get("elapsed_s")]
        c = doc["comparison"]
        print(f"study from an empty store: {wall:.1f} s wall ({wall / 60:.1f} min), {cpu:.1f} s CPU, "
              f"{res.computed} designs computed, median {statistics.median(times):.2f} s per design on a worker; "
              f"load average after: {load()}")
        print("phases [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in res.timings.items()))
        print(f"best feasible foundation dynamic RMS {c['best_feasible']['foundation_rms_dynamic_N']:.4g} N "
              f"{c['best_feasible']['values']}; best reference {c['best_reference']['foundation_rms_dynamic_N']:.4g} N "
              f"({c['best_reference']['label']}); lower than every reference: {c['lower_than_every_reference']}")
        print(f"target <= 600 s: {'met' if wall <= 600 else 'NOT met'} ({wall:.1f} s)")
        if not a.no_replay:
            res2, _, wall2, _ = run_study(Path(a.study), out, a.serial)
            print(f"replay on the complete store: {wall2:.1f} s wall, {res2.computed} computed, {res2.reused} reused "
                  f"(ratio to the first run {wall2 / wall:.3f})")


if __name__ == "__main__":
    main()
