"""``gearbox reproduce`` (registered on the app of :mod:`mbs.cli.app`).

    gearbox reproduce --out DIR                      # both solvers, sensitivity variants, LocalCluster
    gearbox reproduce --out DIR --solver fourier     # the paper's method only
    gearbox reproduce --out DIR --quick              # coarse window and grids (minutes -> a minute)

Resumable: the studies are sweeps stored under DIR/studies/.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .app import DASHBOARD, app
from .io import fail as _fail
from .io import guard as _guard
from gearbox_base.units import ConfigError

SOLVER_SETS = {"fourier": ("fourier",), "exact": ("exact",), "both": ("fourier", "exact")}


@app.command("reproduce")
def reproduce(out: Path = typer.Option(Path("out/reproduction"), "--out", "-o", help="output directory (resumable)"),
              solver: str = typer.Option("both", help="fourier | exact | both (the sensitivity variants use the first)"),
              quick: bool = typer.Option(False, help="coarse window (50 mesh periods) and grids: a smoke run"),
              sensitivity: bool = typer.Option(True, help="also run the sensitivity variants (damping, inner-shell "
                                                          "mass, support references, errors off, isolator rows)"),
              serial: bool = typer.Option(False, "--serial", help="run the cases here one after the other (no dask)"),
              dashboard: bool = DASHBOARD,
              scheduler: Optional[str] = typer.Option(None, "--scheduler", help="address of a dask scheduler")):
    """The paper's claims against ours -> reproduction.json, reproduction.md and figures, each claim with a verdict
    (reproduced / partly / not reproduced) and its measured cause."""
    from ..studies.reproduce import run_reproduction
    from .io import check_out
    from ..studies.sweep.executors import check_options, make_executor
    with _guard():
        if solver not in SOLVER_SETS:
            raise ConfigError(f"--solver: {solver!r}; choose fourier, exact or both")
        out = check_out(out)
        check_options(serial=serial, scheduler=scheduler)
        ex = make_executor(serial=serial, scheduler=scheduler, dashboard=dashboard)
        try:
            rep = run_reproduction(out, SOLVER_SETS[solver], quick=quick, sensitivity_studies=sensitivity,
                                   executor=ex, progress=True, log=lambda m: typer.echo(m, err=True))
        except KeyboardInterrupt:
            _fail(f"interrupted; finished cases are kept in {out}/studies; run the same command again to resume", 130)
        finally:
            ex.close()
    for s in SOLVER_SETS[solver]:
        counts = {}
        for r in rep["claims"]:
            if s in r["verdict"]:
                counts[r["verdict"][s]] = counts.get(r["verdict"][s], 0) + 1
        typer.echo(f"{s}: {sum(counts.values())} claims: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
    typer.echo(rep["answer"]["statement"])
    typer.echo(f"wrote {out}/reproduction.json, {out}/reproduction.md and {len(rep['meta']['figures'])} figures "
               f"({rep['meta']['elapsed_s']:.0f} s)")
