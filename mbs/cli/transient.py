"""``gearbox transient`` and ``gearbox compare`` (registered on the app of :mod:`mbs.cli.app`)."""
from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import typer

from .app import CONFIG, OUT, app, summary_text
from .io import check_out
from .io import guard as _guard
from .io import staged_output as _staged_output
from .parse import Spec, parse_choice, parse_count, parse_quantity
from ..model.config import load
from gearbox_base.units import ConfigError

PERIODS = typer.Option(None, "--periods", help="recorded window in differential mesh periods (default: [solver] n_mesh_periods)")
SETTLE = typer.Option("auto", "--settle", help="settling time before recording in seconds (or e.g. '50 ms'), "
                      "or 'auto' (steady-state detection)")
INITIAL = typer.Option("static", "--initial", help="initial state: static (X̄), fourier (the Fourier steady state) "
                       "or exact (the exact periodic steady state; costs one exact solve)")
PERIODS_SPEC = Spec("--periods", None, "", 1.0, 2, 10 ** 6, integer=True)
SETTLE_SPEC = Spec("--settle", "time", "s", 1.0, 0.0, 100.0)
RUNUP_SPEC = Spec("--runup", "time", "s", 1.0, 0.0, 100.0)
AGAINST = {"exact": ("exact",), "fourier": ("fourier",), "both": ("exact", "fourier")}


def _build(api, cfg):
    try:
        return api.build_system(cfg)
    except ImportError as e:   # the reduced-case pipeline is not installed / not written yet
        raise ConfigError(f"case.model = 'reduced' needs the reduced-case pipeline ({e}); "
                          "set [case] model = \"rigid\" or give case.file") from None


@contextmanager
def _progress():
    """Progress on simulated time: phase, fraction, ETA (a bar on a terminal, plain lines in a log)."""
    from gearbox_base.progress import Progress
    with Progress("transient") as p:
        def update(t, t_end, phase):
            p.update(t, total=max(t_end, t), phase=phase, info=f"t = {1e3 * t:.1f} ms")
        yield update


def _options(cfg, periods, settle, initial, contact_loss, runup):
    from ..solvers.transient import options_from_config
    parse_choice(initial, "--initial", ("static", "fourier", "exact"))
    if settle != "auto":
        settle = parse_quantity(settle, SETTLE_SPEC)
    periods = parse_count(periods, PERIODS_SPEC)
    runup = parse_quantity(str(runup), RUNUP_SPEC)
    return options_from_config(cfg, n_periods=periods, settle=settle, initial=initial, contact_loss=contact_loss,
                               runup_time=runup)


def _preflight(cfg, out, opts, solvers, figures: int):
    """Memory and disk of the window before anything is built (the train's DOFs as the lower bound); ``figures``:
    the PNGs the command writes."""
    from .budget import check_disk, check_memory
    for s in solvers:
        check_memory(cfg, s, 43, n_periods=opts.n_periods, window_field="--periods / [solver] n_mesh_periods",
                     settle_auto=opts.settle == "auto")
    check_disk(out, cfg, opts.n_periods, figures=figures)


def _check_window(cfg, system, opts, solvers):
    from .budget import check_memory
    total = sum(check_memory(cfg, s, system.n, n_periods=opts.n_periods, settle_auto=opts.settle == "auto",
                             window_field="--periods / [solver] n_mesh_periods") for s in solvers)
    return total


def _settled_note(meta) -> str | None:
    if meta.get("settled") is not False:          # True, or None: a fixed --settle time, not checked
        return None
    hist = [h for h in meta.get("settle_history", []) if "max_rel_change" in h]
    last = f" (last chunk changed by {hist[-1]['max_rel_change']:.1e})" if hist else ""
    return (f"the transient did not settle before recording{last}: the window may still carry the start "
            "transient; give --settle SECONDS, --initial exact or a longer settling (summary.json: settled false)")


@app.command()
def transient(config: Optional[Path] = CONFIG, out: Path = OUT, periods: Optional[int] = PERIODS,
              settle: str = SETTLE, initial: str = INITIAL,
              contact_loss: bool = typer.Option(False, help="tooth separation: mesh force max(P, 0)"),
              runup: float = typer.Option(0.0, help="run-up ramp time [s] from standstill (0: constant speed)"),
              figures: bool = typer.Option(True, help="write PNG figures"),
              require_settled: bool = typer.Option(False, "--require-settled",
                                                   help="exit 1 when the transient did not settle (results are still written)")):
    """Exudyn transient in the inertial frame -> results.nc, summary.json, PNGs (same schema as `run`)."""
    from .. import api
    from gearbox_base.progress import status
    with _guard():
        check_out(out)
        cfg = load(config)
        opts = _options(cfg, periods, settle, initial, contact_loss, runup)
        _preflight(cfg, out, opts, ("transient",), 5 if figures else 0)
        with status("building the coupled system"):
            system = _build(api, cfg)
        _check_window(cfg, system, opts, ("transient",))
        with _progress() as upd:
            res = api.run(cfg, solver="transient", system=system, options=opts, progress=upd)
        with _staged_output(out) as tmp, status("writing results"):
            res.save(tmp, figures=figures)
        s = res.summary()
    typer.echo(summary_text(s))
    m = res.response.meta
    typer.echo(f"{m['steps']} steps of {m['step_s'] * 1e6:.3f} µs, {m['us_per_step']:.1f} µs/step, "
               f"settled: {'not checked (fixed --settle)' if m['settled'] is None else m['settled']} "
               f"(recording from {m['t_record_start_s']:.3f} s)")
    typer.echo(f"wrote {out}/results.nc, {out}/summary.json" + (" and figures" if figures else ""))
    note = _settled_note(m)
    if note:
        typer.echo(f"warning: {note}", err=True)
        if require_settled:
            typer.echo("error: --require-settled: the transient did not settle", err=True)
            raise typer.Exit(1)


@app.command()
def compare(config: Optional[Path] = CONFIG, out: Path = OUT, periods: Optional[int] = PERIODS,
            settle: str = SETTLE, initial: str = INITIAL,
            against: str = typer.Option("both", help="references: exact (periodic steady state, keeps ΔK·ΔX), "
                                        "fourier (the paper's method) or both"),
            figures: bool = typer.Option(True, help="write overlay PNGs")):
    """Transient vs the exact periodic steady state and the paper's Fourier method -> compare.json (a block per
    reference with rel_diff and a verdict), compare.md, overlay PNGs."""
    from .. import api
    from ..analyses.compare import run_compare, write_compare
    from gearbox_base.progress import status
    with _guard():
        check_out(out)
        parse_choice(against, "--against", tuple(AGAINST))
        refs = AGAINST[against]
        cfg = load(config)
        opts = _options(cfg, periods, settle, initial, False, 0.0)
        _preflight(cfg, out, opts, ("transient",) + refs, 6 if figures else 0)
        with status("building the coupled system"):
            system = _build(api, cfg)
        _check_window(cfg, system, opts, ("transient",) + refs)
        with _progress() as upd:
            tr, res, cmp = run_compare(cfg, system, opts, progress=upd, against=refs, status=status)
        with _staged_output(out) as tmp, status("writing comparison"):
            write_compare(tr, res, cmp, tmp, figures=figures)
    _print_compare(cmp)
    typer.echo(f"wrote {out}/compare.json, {out}/compare.md" + (" and overlay figures" if figures else ""))
    note = _settled_note(tr.response.meta)
    if note:
        typer.echo(f"warning: {note}", err=True)


def _print_compare(cmp: dict):
    from ..analyses.compare import LABEL
    refs = list(cmp)
    head = "".join(f"  {LABEL[r]:>14s} {'rel':>8s}" for r in refs)
    typer.echo(f"{'':15s} {'':8s} {'transient':>10s}{head}")
    first = cmp[refs[0]]
    for name in first["bearings"]:
        cols = "".join(f"  {cmp[r]['bearings'][name]['rms_resultant_N'][r]:14.1f} "
                       f"{100 * cmp[r]['bearings'][name]['rms_resultant_N']['rel_diff']:+7.2f}%" for r in refs)
        typer.echo(f"{name:15s} RMS |F|  {first['bearings'][name]['rms_resultant_N']['transient']:10.1f}{cols}")
    for st in first["lsc"]:
        cols = "".join(f"  {cmp[r]['lsc'][st]['B'][r]:14.4f} {100 * cmp[r]['lsc'][st]['B']['rel_diff']:+7.2f}%" for r in refs)
        typer.echo(f"LSC {st:11s} B        {first['lsc'][st]['B']['transient']:10.4f}{cols}")
    for r in refs:
        typer.echo(cmp[r]["verdict"]["text"])
