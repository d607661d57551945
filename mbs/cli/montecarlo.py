"""``gearbox montecarlo`` (registered on the app of :mod:`mbs.cli.app`).

    gearbox montecarlo STUDY.toml --out DIR [--samples N] [--seed S] [--scheduler tcp://HOST:PORT]

Input errors are one line (exit 2) and nothing is written; the files appear in DIR only once the
whole run has finished.  One run at a time on DIR (a second one is refused in one line); every finished
chunk of samples is kept in DIR/chunks until then, so a killed run started again resumes from them
(:mod:`mbs.studies.montecarlo.chunks`) and gives the same numbers as an uninterrupted one.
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
               figures: bool = typer.Option(True, help="write histograms and the convergence plot"),
               verify: int = typer.Option(0, "--verify", help="re-solve the first N samples by the full `gearbox run` "
                                          "path (films at each sample's own loads) and write the measured "
                                          "linearisation error into summary.json")):
    """Manufacturing errors by ISO 1328 tolerances -> distributions of LSC, bearing and foundation forces
    (unit responses superposed: the steady state is linear in the errors) -> samples.nc, summary.json, PNGs."""
    from ..studies.montecarlo import load_study, run_montecarlo
    from ..studies.montecarlo.report import text, write
    from ..studies.montecarlo.variables import variables
    from ..studies.sweep.executors import check_options, make_executor
    from ..model.options import seed_value
    from .budget import check_montecarlo
    from .io import check_out
    from gearbox_base.locks import exclusive_run
    with _guard():
        if samples is not None and samples < 1:
            raise ConfigError(f"--samples: must be >= 1, got {samples}")
        if seed is not None:
            seed_value(seed, "--seed")
        out = check_out(out)
        st = load_study(study)
        if not 0 <= verify <= (samples or st.samples):
            raise ConfigError(f"--verify: must be between 0 and the number of samples ({samples or st.samples}), "
                              f"got {verify}")
        check_options(serial=serial, scheduler=scheduler, n_workers=workers)
        vs = variables(st)
        if not any(v.units for v in vs):
            raise ConfigError("errors: every distribution is zero; nothing to sample")
        n = st.samples if samples is None else samples
        check_montecarlo(out, st.config(), n, sum(len(v.units) for v in vs), sum(len(v.inputs) for v in vs), figures)
        with exclusive_run(out, "montecarlo"):      # a second run on this --out is refused, not mixed in
            _replacing(out, st, n, st.seed if seed is None else seed)
            executor = make_executor(serial=serial, scheduler=scheduler, n_workers=workers, dashboard=dashboard)
            try:
                typer.echo(f"Monte Carlo on {executor.describe()} -> {out}", err=True)
                res = run_montecarlo(st, executor, samples=samples, seed=seed, progress=True, out=out)
                if verify:
                    from ..studies.montecarlo.verify import verify as verify_samples
                    res.meta["verification"] = verify_samples(res, verify, executor, progress=True)
            except RuntimeError as e:           # a unit response or a chunk failed in a worker
                _fail(str(e).splitlines()[0], 1)
            except KeyboardInterrupt:
                _fail(f"interrupted; the finished sample chunks are kept in {out}/chunks; run the same command "
                      "again to resume", 130)
            finally:
                executor.close()
            with _staged_output(out) as tmp:
                s = write(res, tmp, figures=figures)
            res.chunks.drop()
    typer.echo(text(s))
    if res.meta.get("chunks_reused"):
        typer.echo(f"resumed: {res.meta['chunks_reused']} finished chunk(s) of an interrupted run reused", err=True)
    typer.echo(f"wrote {out}/samples.nc, {out}/summary.json" + (f" and {len(s.get('figures', []))} figures"
                                                                  if figures else ""))


def _replacing(out: Path, st, n: int, seed: int) -> None:
    """Say so (one warning line) when --out holds the results of another run, which this one replaces."""
    import json
    import warnings

    from gearbox_base.units import InputWarning
    try:
        old = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return
    if (old.get("samples"), old.get("seed"), old.get("title")) != (n, seed, st.title):
        warnings.warn(f"--out: replacing the results of an earlier run in {str(out)!r} ({old.get('samples')} samples, "
                      f"seed {old.get('seed')}, {old.get('title')!r})", InputWarning)
