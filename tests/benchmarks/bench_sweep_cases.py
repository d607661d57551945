"""Benchmark (run on demand, not a test): generating the cases of a large sweep and ``gearbox sweep --status``.

    python tests/benchmarks/bench_sweep_cases.py [--n 100] [--repeat 3] [--records]

A product grid of two isolator fields, ``--n`` × ``--n`` cases (default 100 × 100 = 1e4), on the rigid case:

1. ``generate_cases`` (closed-form count, then a config section at a time, :mod:`mbs.studies.sweep.cases`),
   median over ``--repeat``; the baseline is the per-case path it replaced (a whole ``from_dict`` and
   ``resolved_config`` per case, checked by rebuilding: measured on 200 cases here and scaled);
2. ``gearbox sweep SWEEP --status --out DIR`` as a command (a fresh interpreter: imports included), on an empty
   store and, with ``--records``, on a store where every case has a record of the size a real one has (25 kB).

Measured here (2 cores shared with two other engineers' jobs, load 1.5-3, 2026-12-22): 1e4 cases generated
in 0.52 s (median of 5; 0.67 s at load 2.9), baseline 6.3-9.4 ms a case (63-94 s for 1e4; issue 24 measured
92-98 s for --status); ``gearbox sweep --status`` on 1e4 cases 2.2-2.3 s wall with an empty store and 2.15 s
with a 25 kB record per case (a done record's status read without parsing it), of which 1.1-1.5 s are the
interpreter and its imports (``import mbs.cli`` alone) and ~0.4 s reading the sweep file.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SWEEP = """[config.case]
model = "rigid"
[parameters]
"case.isolator_stiffness" = {{ start = "10 N/um", stop = "800 N/um", num = {n}, scale = "log" }}
"case.isolator_damping" = {{ start = "1e4 N*s/m", stop = "1e6 N*s/m", num = {n}, scale = "log" }}
"""


def baseline_per_case_s(spec, n: int = 200) -> float:
    """Seconds a case by the replaced path: the whole config built, resolved and rebuilt per case."""
    import copy

    from mbs.model.config import from_dict
    from mbs.studies.sweep.cases import _points, case_key, resolved_config
    from mbs.studies.sweep.spec import set_path
    pts = _points(spec)[:n]
    t = time.perf_counter()
    for point, _ in pts:
        table = copy.deepcopy(spec.base)
        for path, v in point.items():
            set_path(table, path, v)
        cfg = from_dict(table)
        conf = resolved_config(cfg)
        assert from_dict(conf) == cfg
        case_key(conf, spec.solver)
    return (time.perf_counter() - t) / len(pts)


def status_s(sweep: Path, out: Path) -> float:
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", "from mbs.cli import app; app()", "sweep", str(sweep), "--status",
                        "--out", str(out)], capture_output=True, text=True, cwd=ROOT)
    dt = time.perf_counter() - t
    assert p.returncode == 0, p.stderr
    print("   ", p.stdout.splitlines()[0])
    return dt


def fill_store(out: Path, cases) -> None:
    """A record per case, of a real record's size (25 kB: the resolved config and a summary)."""
    (out / "cases").mkdir(parents=True, exist_ok=True)
    pad = "x" * 20000
    for c in cases:
        rec = {"key": c.key, "values": c.values, "solver": c.solver, "config": c.config, "status": "done",
               "summary": {"pad": pad}}
        (out / "cases" / f"{c.key}.json").write_text(json.dumps(rec, indent=1))   # as ResultStore.write


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--records", action="store_true", help="also --status on a store with a record per case")
    a = ap.parse_args(argv)
    from mbs.studies.sweep import generate_cases, loads_spec
    spec = loads_spec(SWEEP.format(n=a.n))
    ts = []
    for _ in range(a.repeat):
        t = time.perf_counter()
        cases = generate_cases(spec)
        ts.append(time.perf_counter() - t)
    per = baseline_per_case_s(spec)
    print(f"generate_cases: {len(cases)} cases in {statistics.median(ts):.2f} s (median of {a.repeat}); "
          f"baseline (a whole config per case): {1e3 * per:.1f} ms a case, ~{per * len(cases):.0f} s")
    with tempfile.TemporaryDirectory() as td:
        sweep = Path(td) / "grid.toml"
        sweep.write_text(SWEEP.format(n=a.n))
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import mbs.cli"], check=True, cwd=ROOT)
        print(f"interpreter and imports alone: {time.perf_counter() - t0:.2f} s")
        print(f"gearbox sweep --status, empty store: {status_s(sweep, Path(td) / 'out'):.2f} s wall")
        if a.records:
            fill_store(Path(td) / "out", cases)
            print(f"gearbox sweep --status, a record per case: {status_s(sweep, Path(td) / 'out'):.2f} s wall")


if __name__ == "__main__":
    main()
