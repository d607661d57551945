"""``gearbox optimize`` (registered on the app of :mod:`mbs.cli.app`).

    gearbox optimize STUDY.toml --out DIR [--scheduler tcp://HOST:PORT] [--serial] [--workers N]

Needs pymoo (``pip install 'marine-gearbox[optimize]'``).  Every evaluated design is kept in
DIR/cases/ the moment it finishes (the store of ``gearbox sweep``); a killed run started again
computes only what is missing, and a second run on DIR shares the designs (each computed once: claimed
before it is computed, waited for when the other run has claimed it).  Input errors are one line
(exit 2) and nothing is written.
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


def _need_pymoo():
    try:
        import pymoo  # noqa: F401
    except ImportError:
        raise ConfigError("optimize: needs the optimiser library pymoo; pip install 'marine-gearbox[optimize]' "
                          "(or pip install pymoo)") from None


@app.command("optimize")
def optimize(study: Path = typer.Argument(..., help="isolator-design study TOML (see studies/)", show_default=False),
             out: Path = typer.Option(Path("out/optimize"), "--out", "-o", help="output directory (also the store of "
                                      "evaluated designs: resumable)"),
             scheduler: Optional[str] = typer.Option(None, "--scheduler", help="address of an existing dask scheduler, "
                                                     "tcp://HOST:PORT"),
             serial: bool = typer.Option(False, "--serial", help="evaluate here, one design after the other (no dask)"),
             dashboard: bool = DASHBOARD,
             workers: Optional[int] = typer.Option(None, "--workers", help="LocalCluster workers (default: one per core)")):
    """Mixed-integer multi-objective isolator design (count, stiffness, damping, seat layout; pymoo) on the
    sweep executor and store -> pareto.json, pareto.png, history.png, report.md, designs/<name>/ (gearbox run)."""
    from ..studies.optimize.report import write
    from ..studies.optimize.runner import run_optimize
    from ..studies.optimize.study import load_study
    from ..studies.sweep.executors import check_options, make_executor
    from ..studies.sweep.store import ResultStore
    from .budget import check_optimize_disk
    from .io import check_out
    from gearbox_base.locks import exclusive_run
    with _guard():
        _need_pymoo()
        out = check_out(out)
        st = load_study(study)
        check_options(serial=serial, scheduler=scheduler, n_workers=workers)
        check_optimize_disk(out, st)
        store = ResultStore(out)
        store.remove_stale()
        others = store.claimed_by_others()
        if others:
            typer.echo(f"another optimisation is running on {out} ({', '.join(sorted(set(others.values())))}): this "
                       "one computes only the designs nobody has claimed and shares the others, each computed once",
                       err=True)
        executor = make_executor(serial=serial, scheduler=scheduler, n_workers=workers, dashboard=dashboard)
        try:
            typer.echo(f"optimising on {executor.describe()} -> {out} "
                       f"({len(store.keys())} design(s) already in the store)", err=True)
            res = run_optimize(st, out, executor, progress=True)
        except KeyboardInterrupt:
            _fail(f"interrupted; {len(ResultStore(out).keys())} evaluated design(s) kept in {out}/cases; "
                  "run the same command again to resume", 130)
        finally:
            executor.close()
        with exclusive_run(out, "optimize", wait=True), _staged_output(out) as tmp:   # one writer at a time
            (tmp / "study.toml").write_text(st.source_text)
            doc = write(res, tmp, progress=True)
    c = doc["comparison"]
    typer.echo(f"{doc['evaluations']['designs']} designs ({res.computed} computed, {res.reused} from the store), "
               f"{len(res.front)} on the Pareto set, {res.timings['total_s']:.0f} s")
    if c:
        bf = c["best_feasible"]
        typer.echo(f"best reference (foundation dynamic RMS): {c['best_reference']['foundation_rms_dynamic_N']:.4g} N "
                   f"({c['best_reference']['label']}); best feasible design: "
                   + (f"{bf['foundation_rms_dynamic_N']:.4g} N {bf['values']}" if bf else "none")
                   + ("" if c["lower_than_every_reference"] else f"; binding: {c.get('binding')}"))
    typer.echo(f"wrote {out}/pareto.json, pareto.png, history.png, report.md and {len(doc['chosen'])} design report(s)")
