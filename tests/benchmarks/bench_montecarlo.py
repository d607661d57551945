"""Benchmark (run on demand, not a test): gearbox montecarlo (issue 20).

    python tests/benchmarks/bench_montecarlo.py [--samples 100000] [--direct 5] [--serial] [--study PATH]

Runs the example study (studies/montecarlo_grade5.toml: run-out of every gear, pin position of
every planet, 40 unit responses, 800-period window) with ``--samples`` samples through the
LocalCluster (or ``--serial``) and prints the time of each phase, the samples per second of the
nonlinear step and the CPU load of the machine.  Baseline measured in the same run: ``--direct``
samples of the same study solved directly (each its own linear system at the same film
coefficients, Fourier steady state, Results) -- the median time per direct solve, the ratio
direct / superposed per sample and for the whole study, and the largest relative difference of
B, peaks and RMS between the two.

Target (issue 20): 100,000 samples in <= 2 min on the 2-core machine.

Measured (2 vCPUs shared with another engineer's two processes, load average 5.3 -> 7.1): 100,000
samples in 277.6 s wall, 169.3 s CPU (this process, its two workers and the 5 direct solves); phases:
static build 13.3 s, unit responses 51.3 s (40 units), tables 11.0 s, samples 198.7 s (503 samples/s);
direct solve median 1.81 s a sample: 910x per sample, 651x for the whole study (50.2 h of direct
solves); superposed vs direct 2.1e-7 relative (single precision).  Target not met under that load.
The nonlinear step alone measured 1056 samples/s per core (CPU time, 512-row blocks x 256 samples;
895/s with 2048-row blocks, 777/s before the tables were factored and laid out for slab reductions).
Measured 2026-12-18 02:35 on the quiet machine (load 1.3 -> 2.9, nothing else running), code of 6267e03:
100,000 samples in 95.6 s wall (executor start included), 140.1 s CPU; phases: static build 0.8 s,
unit responses 10.8 s, tables 5.5 s, samples 77.4 s (1293 samples/s); direct solve median 0.74 s a
sample: 957x per sample, 774x for the whole study; superposed vs direct 2.1e-7 (single precision).
Target met.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover
        return "?"


def cpu_s() -> float:
    import resource
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def direct_baseline(study, n: int, seed: int):
    """Median seconds per direct solve and the outputs of n samples (chunk 0 of the seed's stream)."""
    from mbs.model.config import from_dict
    from mbs.studies.montecarlo.responses import build_at_loads, solve
    from mbs.studies.montecarlo.runner import prepare
    from mbs.studies.montecarlo.variables import draw, sample_table
    from mbs.post.results import Results
    prep = prepare(study)
    inputs = draw(prep["variables"], seed, 0, min(study.chunk, study.samples))[0][:n]   # the run's first samples
    times, rows = [], []
    for x in inputs:
        t = time.perf_counter()
        cfg = from_dict(sample_table(prep["base"], prep["variables"], x))
        res = Results.from_response(solve(build_at_loads(cfg, prep["loads"]), cfg, study.solver))
        s = res.summary()
        times.append(time.perf_counter() - t)
        rows.append({"B.differential": s["lsc"]["differential"]["B"], "B.encased": s["lsc"]["encased"]["B"],
                     "rms_dynamic.foundation": s["foundation_force_N"]["rms_dynamic"],
                     "peak.input": float(np.sqrt((res.bearing["input"] ** 2).sum(axis=0)).max())})
    return statistics.median(times), rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=str(ROOT / "studies" / "montecarlo_grade5.toml"))
    ap.add_argument("--samples", type=int, default=100000)
    ap.add_argument("--direct", type=int, default=5)
    ap.add_argument("--serial", action="store_true")
    a = ap.parse_args()
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)
    from mbs.studies.montecarlo import load_study, run_montecarlo
    from mbs.studies.montecarlo.report import series
    from mbs.studies.sweep.executors import make_executor
    study = load_study(a.study)
    print(f"load average before: {load()}")
    t_direct, rows = direct_baseline(study, a.direct, study.seed)
    print(f"direct solve: median {t_direct:.2f} s per sample over {a.direct} samples")
    t0, c0 = time.perf_counter(), cpu_s()
    ex = make_executor(serial=a.serial)
    try:
        t1 = time.perf_counter()
        res = run_montecarlo(study, ex, samples=a.samples, progress=False)
    finally:
        ex.close()
    wall, cpu = time.perf_counter() - t0, cpu_s() - c0
    tm = res.timings
    print(f"executor {res.meta['executor']} (started in {t1 - t0:.1f} s); load average after: {load()}")
    print("phases [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in tm.items()))
    print(f"{res.n} samples: {wall:.1f} s wall (executor start included), {cpu:.1f} s CPU of this process and its "
          f"workers; nonlinear step {res.n / tm['samples_s']:.0f} samples/s")
    per_sample = tm["samples_s"] / res.n
    print(f"ratio direct / superposed: per sample {t_direct / per_sample:.0f}x (nonlinear step only), "
          f"whole study {t_direct * res.n / wall:.0f}x ({t_direct * res.n / 3600:.1f} h of direct solves)")
    sr = series(res)
    worst = max(abs(sr[k][0][i] - r[k]) / abs(r[k]) for i, r in enumerate(rows) for k in r)
    print(f"largest relative difference superposed vs direct on {len(rows)} samples "
          f"({study.precision} precision): {worst:.1e}")
    print(f"target 100,000 samples <= 120 s: {'met' if wall <= 120 and res.n >= 100000 else 'NOT met'} ({wall:.1f} s)")


if __name__ == "__main__":
    main()
