"""The typer app of ``gearbox`` and what its command modules share: the ``--threads`` option, the
CONFIG argument and ``--out`` option, the summary table.  The command modules register on :data:`app`;
:mod:`mbs.cli` imports them all.
"""
from __future__ import annotations

from pathlib import Path

import typer
from threadpoolctl import threadpool_limits
from typer.core import TyperGroup

from .io import fail, one_line_usage_errors, print_warnings
from ..post.metrics import FORCE_METRICS

# help texts name config tables such as [stl] and [solver]: printed as written, not read as rich markup
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  cls=one_line_usage_errors(TyperGroup),
                  help="Dynamics of a compound planetary gear train in a marine twin-layer gearbox case.")


@app.callback()
def _threads(threads: int = typer.Option(1, "--threads", envvar="GEARBOX_THREADS",
                                          help="BLAS threads (the matrices are a few hundred DOFs: one thread is fastest "
                                               "and never oversubscribes a loaded machine)")):
    if threads < 1:
        fail(f"--threads: must be >= 1, got {threads}")
    print_warnings()
    check_environment()
    import scipy.linalg  # noqa: F401  (threadpoolctl limits loaded libraries only: scipy's LAPACK must be loaded now)
    threadpool_limits(threads)


def check_environment() -> None:
    """Every environment variable a command may read, checked before it starts (one line naming the variable)."""
    from gearbox_base.progress import interval_s
    from gearbox_base.units import ConfigError
    from reduced_case.environment import check_environment as reduction_environment
    from gearbox_base.env import memory_limit_bytes
    try:
        interval_s()
        memory_limit_bytes()
        reduction_environment()
    except ConfigError as e:
        fail(str(e).splitlines()[0])


CONFIG = typer.Argument(None, help="gearbox TOML (default: the paper's gearbox, embedded)", show_default=False)
OUT = typer.Option(Path("out"), "--out", "-o", help="output directory")
DASHBOARD = typer.Option(False, "--dashboard", help="serve dask's dashboard of the LocalCluster on a free loopback "
                         "port, printed at the start (needs bokeh); none by default")


def summary_text(s: dict) -> str:
    """The printed summary of one run: solver, window, characteristic frequencies, bearing-force table, LSC."""
    lines = [f"solver: {s['solver']}   window {s['window_s']:.3f} s"]
    f = s["frequencies_Hz"]
    lines.append("f1 = {:.2f} Hz, f2 = {:.2f} Hz, fH = {:.4f} Hz".format(f.get("f1", 0), f.get("f2", 0), f.get("fH", 0)))
    lines.append(f"{'bearing':15s} {'Z min':>10s} {'Z max':>10s} {'Y min':>10s} {'Y max':>10s} "
                 + "".join(f"{m.column:>10s} " for m in FORCE_METRICS) + " [N]")
    for name, b in s["bearing_force_N"].items():
        lines.append(f"{name:15s} {b['Z']['min']:10.0f} {b['Z']['max']:10.0f} {b['Y']['min']:10.0f} {b['Y']['max']:10.0f}"
                     + "".join(f" {b.get(m.name, float('nan')):10.0f}" for m in FORCE_METRICS))

    def rng(r):
        return "[" + ", ".join(f"{x:.4f}" for x in r) + "]" if r is not None else "-"

    for st, v in s["lsc"].items():
        lines.append(f"LSC {st}: B = {v['B']:.4f}  external {rng(v.get('external_range'))}  "
                     f"internal {rng(v.get('internal_range'))}")
    return "\n".join(lines)


