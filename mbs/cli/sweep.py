"""``gearbox sweep`` (registered on the app of :mod:`mbs.cli.app`).

    gearbox sweep SWEEP.toml --out DIR                 # LocalCluster sized to the machine
    gearbox sweep SWEEP.toml --out DIR --serial        # in this process (debugging)
    gearbox sweep SWEEP.toml --out DIR --scheduler tcp://HOST:PORT
    gearbox sweep --status DIR                         # done / failed / pending

A restarted sweep computes only the cases missing from DIR.  Input errors are one line
(exit 2) and nothing is written.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .app import DASHBOARD, app
from .io import check_out
from .io import fail as _fail
from .io import guard as _guard
from gearbox_base.units import ConfigError


@app.command("sweep")
def sweep(target: Path = typer.Argument(..., help="sweep TOML (with --status: a sweep output directory also works)",
                                        show_default=False),
          out: Optional[Path] = typer.Option(None, "--out", "-o", help="results store directory (default: out/<sweep file name>)"),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", help="address of an existing dask scheduler, tcp://HOST:PORT"),
          serial: bool = typer.Option(False, "--serial", help="run the cases here one after the other (no dask)"),
          dashboard: bool = DASHBOARD,
          workers: Optional[int] = typer.Option(None, "--workers", help="LocalCluster workers (default: one per core)"),
          status: bool = typer.Option(False, "--status", help="show done / failed / pending cases and exit"),
          retry_failed: bool = typer.Option(False, "--retry-failed", help="recompute cases recorded as failed"),
          figures: bool = typer.Option(True, help="write the Figs 9–14 style PNGs")):
    """Parametric sweep (any config field, any solver) on dask → resumable store, sweep.nc, summary.json, figures."""
    from ..studies.sweep import ResultStore, load_spec, make_executor, run_sweep
    from ..studies.sweep.cases import count_cases, generate_cases
    from ..studies.sweep.executors import check_options
    from ..studies.sweep.runner import pending_cases
    from .budget import check_sweep_disk
    with _guard():
        if status:
            _status(target, out)
            return
        if target.is_dir():
            raise ConfigError(f"sweep: {str(target)!r} is a directory; give a sweep TOML (or use --status)")
        spec = load_spec(target)
        n = count_cases(spec)           # in closed form: a runaway grid is refused before it is generated
        if n > 2000:
            typer.echo(f"sweep: {n} cases; resolving them", err=True)
        cases = generate_cases(spec)    # validate everything, once, before touching --out or starting a cluster
        out = check_out(out or Path("out") / target.stem, store=True, marker="manifest.json")
        check_options(serial=serial, scheduler=scheduler, n_workers=workers)
        _check_memory(spec, cases, 1 if serial else (workers or _cores()))
        check_sweep_disk(out, cases, spec.save_results, figures)
        store = ResultStore(out)
        store.remove_stale()
        todo = pending_cases(store, cases, retry_failed)
        others = store.claimed_by_others()
        if others:
            typer.echo(f"another sweep is running on {out} ({', '.join(sorted(set(others.values())))}, computing "
                       f"{len(others)} case(s)): this one computes only the cases nobody has claimed, each once",
                       err=True)
        executor = make_executor(serial=serial, scheduler=scheduler, n_workers=workers, dashboard=dashboard) if todo else None
        try:
            typer.echo(f"{len(todo)} case(s) to compute" + (f" on {executor.describe()}" if executor else "") + f" -> {out}",
                       err=True)
            rep = run_sweep(spec, out, executor=executor, progress=True, retry_failed=retry_failed, figures=figures,
                            cases=cases)
        except KeyboardInterrupt:
            _close_quietly(executor)
            executor = None
            st = ResultStore(out).status()
            _fail(f"interrupted; {len(st['done']) + len(st['failed'])} finished case(s) kept in {out}, "
                  f"{len(st['pending'])} pending; run the same command again to resume", 130)
        finally:
            _close_quietly(executor)
    typer.echo(rep.line())
    for f in ResultStore(out).status()["failed"][:10]:
        typer.echo(f"failed: {_values(f['values'])}: {f['error'].get('type', '')}: {f['error'].get('message', '')}")
    typer.echo(f"wrote {out}/sweep.nc, {out}/summary.json, {out}/cases/" + (f" and {len(rep.figures)} figures" if rep.figures else ""))


def _cores() -> int:
    from ..studies.sweep.executors import machine_cores
    return machine_cores()


def _check_memory(spec, cases, parallel: int) -> None:
    """The longest window of the sweep, ``parallel`` cases at once, must fit (see mbs.cli.budget)."""
    from .budget import check_memory
    from ..model.config import from_dict
    if not cases:
        return
    longest = max(cases, key=lambda c: c.config["solver"]["n_mesh_periods"] * c.config["solver"]["samples_per_period"])
    check_memory(from_dict(longest.config), spec.solver, 43, parallel=parallel, settle_auto=True,
                 window_field=f"case {longest.index}: [solver] n_mesh_periods")


def _close_quietly(executor) -> None:
    """Shut the cluster down without the log noise and tracebacks of workers torn down mid-task."""
    if executor is None:
        return
    import logging
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        executor.close()
    except (Exception, KeyboardInterrupt):  # noqa: BLE001  (closing after an interrupt: nothing left to save)
        pass


def _values(v: dict) -> str:
    return ", ".join(f"{k}={x:.6g}" if isinstance(x, float) else f"{k}={x}" for k, x in v.items())


def _status(target: Path, out: Optional[Path]):
    from ..studies.sweep import ResultStore, load_spec
    from ..studies.sweep.cases import generate_cases
    if target.is_dir():
        store = ResultStore(target)
        manifest = store.read_manifest()
        if manifest is None:
            raise ConfigError(f"--status: {str(target)!r} holds no sweep (no manifest.json)")
    else:
        spec = load_spec(target)
        store = ResultStore(out or Path("out") / target.stem)
        cases = generate_cases(spec)
        manifest = {"cases": [{"index": c.index, "key": c.key, "values": c.values, "position": list(c.position)}
                              for c in cases]}
    st = store.status(manifest)
    n = sum(len(v) for v in st.values())
    typer.echo(f"{store.root}: {n} cases: {len(st['done'])} done, {len(st['failed'])} failed, {len(st['pending'])} pending")
    for c in st["failed"]:
        typer.echo(f"  failed  #{c['index']:<4d} {_values(c['values'])}: {c['error'].get('type', '')}: {c['error'].get('message', '')}")
    for c in st["pending"][:20]:
        typer.echo(f"  pending #{c['index']:<4d} {_values(c['values'])}")
    if len(st["pending"]) > 20:
        typer.echo(f"  ... and {len(st['pending']) - 20} more pending")
