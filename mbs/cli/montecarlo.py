"""``gearbox montecarlo`` (registered on the app of :mod:`mbs.cli.app`).

    gearbox montecarlo STUDY.toml --out DIR [--samples N] [--seed S] [--scheduler tcp://HOST:PORT]

Input errors are one line (exit 2) and nothing is written; the files appear in DIR only once the
whole run has finished.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .app import DASHBOARD, app
from .io import fail as _fail
from .io import guard as _guard
from .io import staged_output as _staged_output
from gearbox_base.units import ConfigError


@app.command("montecarlo")
def montecarlo(study: Path = typer.Argument(..., help="Monte-Carlo study TOML (see studies/)", show_default=False),
               out: Path = typer.Option(Path("out/montecarlo"), "--out", "-o", help="output directory"),
               samples: Optional[int] = typer.Option(None, "--samples", help="number of samples (default: the study's)"),
               seed: Optional[int] = typer.Option(None, "--seed", help="random seed (default: the study's)"),
               scheduler: Optional[str] = typer.Option(None, "--scheduler", help="address of an existing dask scheduler, "
                                                       "tcp://HOST:PORT"),
               serial: bool = typer.Option(False, "--serial", help="run here, one job after the other (no dask)"),
               dashboard: bool = DASHBOARD,
               workers: Optional[int] = typer.Option(None, "--workers", help="LocalCluster workers (default: one per core)"),
               figures: bool = typer.Option(True, help="write histograms and the convergence plot")):
    """Manufacturing errors by ISO 1328 tolerances -> distributions of LSC, bearing and foundation forces
    (unit responses superposed: the steady state is linear in the errors) -> samples.nc, summary.json, PNGs."""
    from ..studies.montecarlo import load_study, run_montecarlo
    from ..studies.montecarlo.report import text, write
    from ..studies.montecarlo.variables import variables
    from ..studies.sweep.executors import check_options, make_executor
    from ..model.options import seed_value
    with _guard():
        if samples is not None and samples < 1:
            raise ConfigError(f"--samples: must be >= 1, got {samples}")
        if seed is not None:
            seed_value(seed, "--seed")
        st = load_study(study)
        check_options(serial=serial, scheduler=scheduler, n_workers=workers)
        if not any(v.units for v in variables(st)):
            raise ConfigError("errors: every distribution is zero; nothing to sample")
        executor = make_executor(serial=serial, scheduler=scheduler, n_workers=workers, dashboard=dashboard)
        try:
            typer.echo(f"Monte Carlo on {executor.describe()} -> {out}", err=True)
            res = run_montecarlo(st, executor, samples=samples, seed=seed, progress=True)
        except RuntimeError as e:           # a unit response or a chunk failed in a worker
            _fail(str(e).splitlines()[0], 1)
        finally:
            executor.close()
        with _staged_output(out) as tmp:
            s = write(res, tmp, figures=figures)
    typer.echo(text(s))
    typer.echo(f"wrote {out}/samples.nc, {out}/summary.json" + (f" and {len(s.get('figures', []))} figures"
                                                                  if figures else ""))
