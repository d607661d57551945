"""First run on a fresh machine: a new venv, ``pip install .``, then the README's main job with an
empty cache (``MARINE_GEARBOX_CACHE`` pointing at a new folder), timed.

    python3 tests/benchmarks/bench_first_run.py [--venv /tmp/v] [--reuse]

``--reuse`` skips the venv creation and install (an existing ``--venv``).  Prints the install time,
the wall and CPU time of ``gearbox run --out out`` and what the cache holds afterwards (nothing: the
default case's shells come with the package).

Measured on the 2-core VM shared with another session (load average 3.7-4.0 from its runs): venv +
pip install 46 s (wheels cached locally); ``gearbox run --out out`` 16.7 s wall / 14.2 s CPU
(``time``), 19.1 s / 18.2 s CPU in a second run through this script; the cache stays empty. Before
the default case was installed with the package, the same run first meshed and reduced the case
(97 s for the reduction alone at similar load).
Measured 2026-12-18 03:48 from a fresh clone of main (46d592b) on the quiet machine (load 0.9): venv +
pip install 47.6 s; ``gearbox run --out out`` 7.9 s wall, exit 0; the cache stays empty.  (The CPU figure
the script prints, 53.5 s, is RUSAGE_CHILDREN and includes the install's processes.)
"""
from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--venv", type=Path, default=Path(tempfile.gettempdir()) / "gearbox-first-run-venv")
    ap.add_argument("--reuse", action="store_true")
    a = ap.parse_args()
    if not a.reuse:
        shutil.rmtree(a.venv, ignore_errors=True)
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "venv", str(a.venv)], check=True)
        subprocess.run([str(a.venv / "bin" / "pip"), "install", "-q", str(ROOT)], check=True)
        print(f"venv + pip install: {time.perf_counter() - t:.1f} s")
    work = Path(tempfile.mkdtemp(prefix="gearbox-first-run-"))
    cache = work / "cache"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env.update(MARINE_GEARBOX_CACHE=str(cache), MPLBACKEND="Agg")
    load = os.getloadavg()[0]
    t = time.perf_counter()
    r = subprocess.run([str(a.venv / "bin" / "gearbox"), "run", "--out", "out"], cwd=work, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    print(r.stdout.strip().splitlines()[-1] if r.stdout.strip() else r.stderr[-2000:])
    print(f"gearbox run --out out: {wall:.1f} s wall, {ru.ru_utime + ru.ru_stime:.1f} s CPU, exit {r.returncode}, "
          f"load average before {load:.2f}")
    held = sorted(p.name for p in cache.iterdir()) if cache.is_dir() else []
    print(f"cache after the run: {held or 'empty'}")
    return r.returncode


if __name__ == "__main__":
    sys.exit(main())
