"""Benchmark (run on demand, not a test): parametric sweeps of the isolators (issue 6).

    python tests/benchmarks/bench_sweep.py [--case reduced|rigid] [--coarse] [--repeat 3] [--no-sweeps]

1. Time per isolator case: the case change itself (``api.load_case``: the level-2 assembly and
   reduction of the twin-layer case for one isolator count/stiffness; target ≤ 0.1 s), the config
   resolution of one case, and a whole case (build + Fourier solve + summary).
2. The paper's two sweeps (sweeps/paper_isolator_count.toml, 16 cases, and
   sweeps/paper_isolator_stiffness.toml, 12 cases) from a cold start — a fresh process and an
   empty store each time — serial (``--serial``) vs the default LocalCluster; medians over
   ``--repeat`` runs and the ratio (target: both sweeps ≤ 2 min on the 2-core machine).

Measured here (2 cores, reduced case, 2026-12-12): case change median 62-67 ms (max 88 ms); whole case
median 2.7-3.0 s (was 4.2 s before the cached phasor tables); both paper sweeps cold: serial 80.0 s,
LocalCluster 70.2 s (ratio 1.14; before: 124.7 s / 103.2 s).  Two processes on this VM's 2 vCPUs run
~1.35x slower each than one alone, which bounds the cluster's gain.

``--case rigid`` runs the same sweeps on the rigid-case limit (bores fixed; the isolators then do
not act, but the cost of the gear-train side is the same) — use it while the reduced case is not
available.  ``--coarse`` uses 50 mesh periods and the short bearing theory.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SWEEPS = ("paper_isolator_count.toml", "paper_isolator_stiffness.toml")
COARSE = '\n[config.solver]\nn_mesh_periods = 50\n[config.bearings]\ntheory = "short"\n'


def sweep_text(name: str, case: str, coarse: bool) -> str:
    text = (ROOT / "sweeps" / name).read_text()
    if case == "rigid":
        text = text.replace('model = "reduced"', 'model = "rigid"')
    return text + (COARSE if coarse else "")


def median_s(fn, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def per_case(case: str, coarse: bool, repeat: int):
    from mbs import api
    from mbs.model.config import from_dict
    from mbs.studies.sweep import generate_cases, loads_spec
    specs = {n: loads_spec(sweep_text(n, case, coarse)) for n in SWEEPS}
    cases = [c for s in specs.values() for c in generate_cases(s)]
    t = time.perf_counter()
    for s in specs.values():
        generate_cases(s)
    print(f"config resolution + validation + hash: {1e3 * (time.perf_counter() - t) / len(cases):.2f} ms per case "
          f"({len(cases)} cases)")
    cfgs = [from_dict(c.config) for c in cases]
    t = time.perf_counter()
    api.load_case(cfgs[0])
    print(f"first case superelement (loads/builds the shells once): {time.perf_counter() - t:.3f} s")
    changes = [median_s(lambda c=c: api.load_case(c), repeat) for c in cfgs]
    tag = "level-2 isolator assembly + reduction" if case == "reduced" else "rigid case: nothing to assemble"
    print(f"case change (api.load_case, {tag}): median {1e3 * statistics.median(changes):.2f} ms, "
          f"max {1e3 * max(changes):.2f} ms over {len(cfgs)} isolator cases (target <= 100 ms)")
    from mbs.studies.sweep.worker import run_case
    whole = []
    for c in cases[:: max(1, len(cases) // 3)][:3]:
        t = time.perf_counter()
        rec, _ = run_case(c.job())
        whole.append(time.perf_counter() - t)
        assert rec["status"] == "done", rec.get("error")
        tm = rec["timings"]
        print(f"  whole case {c.values}: {whole[-1]:.2f} s (case {tm['case_s']:.3f}, build {tm['build_s']:.2f}, "
              f"solve+summary {tm['solve_s']:.2f})")
    print(f"whole case (build + solve + summary): median {statistics.median(whole):.2f} s")


def cold_sweeps(case: str, coarse: bool, repeat: int, workers: int | None):
    rows = {}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        files = []
        for n in SWEEPS:
            (tmp / n).write_text(sweep_text(n, case, coarse))
            files.append(tmp / n)
        for mode in ("serial", "cluster"):
            ts = []
            for r in range(repeat):
                t = time.perf_counter()
                for f in files:   # both paper sweeps, each a fresh process and an empty store
                    out = tmp / f"out-{mode}-{r}-{f.stem}"
                    cmd = [sys.executable, "-c", "from mbs.cli import app; app()", "sweep", str(f), "--out", str(out)]
                    cmd += ["--serial"] if mode == "serial" else (["--workers", str(workers)] if workers else [])
                    p = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp)
                    if p.returncode:
                        raise SystemExit(f"{' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
                    print(f"  {mode:7s} run {r + 1}: {p.stdout.strip().splitlines()[0]}")
                ts.append(time.perf_counter() - t)
            rows[mode] = statistics.median(ts)
            print(f"{mode}: both paper sweeps (28 cases, cold start incl. figures): median {rows[mode]:.1f} s "
                  f"over {repeat} run(s)")
    print(f"serial / LocalCluster = {rows['serial'] / rows['cluster']:.2f}  (target: both sweeps <= 120 s)")
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default=None, choices=("rigid", "reduced"),
                    help="default: reduced if reduced_case.default_case is available, else rigid")
    ap.add_argument("--coarse", action="store_true", help="50 mesh periods, short bearing theory")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--case-repeat", type=int, default=5)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--no-sweeps", action="store_true", help="only the per-case timings")
    a = ap.parse_args()
    case = a.case
    if case is None:
        try:
            from reduced_case import default_case  # noqa: F401
            case = "reduced"
        except ImportError:
            case = "rigid"
            print("reduced_case.default_case is not available: benchmarking the rigid-case limit")
    from mbs.studies.sweep.executors import machine_cores
    print(f"case model: {case}; settings: {'coarse (50 periods, short theory)' if a.coarse else 'default (paper)'}; "
          f"{machine_cores()} cores")
    per_case(case, a.coarse, a.case_repeat)
    if not a.no_sweeps:
        cold_sweeps(case, a.coarse, a.repeat, a.workers)


if __name__ == "__main__":
    main()
