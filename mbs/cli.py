"""``gearbox`` command line: parse, call the library, write files.  Nothing more.

Errors in the input are reported as one line naming the field and the allowed
range (exit code 2) and nothing is written to ``--out``.
"""
from __future__ import annotations

import json
import shutil
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import typer

from .api import UnstableSystem
from .solvers.fourier import SingularSystemError
from .solvers.periodic import NotConverged
from .units import ConfigError

# help texts name config tables such as [stl] and [solver]: printed as written, not read as rich markup
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="Dynamics of a compound planetary gear train in a marine twin-layer gearbox case.")

@app.callback()
def _threads(threads: int = typer.Option(1, "--threads", envvar="GEARBOX_THREADS",
                                          help="BLAS threads (the matrices are a few hundred DOFs: one thread is fastest "
                                               "and never oversubscribes a loaded machine)")):
    from threadpoolctl import threadpool_limits
    threadpool_limits(max(1, threads))


CONFIG = typer.Argument(None, help="gearbox TOML (default: the paper's gearbox, embedded)", show_default=False)
OUT = typer.Option(Path("out"), "--out", "-o", help="output directory")


def _fail(msg: str, code: int = 2):
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


@contextmanager
def _guard():
    """Turn input errors into one-line messages (no traceback)."""
    try:
        yield
    except (ConfigError, UnstableSystem, NotConverged, SingularSystemError) as e:
        _fail(str(e).splitlines()[0])
    except FileNotFoundError as e:
        _fail(f"file not found: {e.filename}")
    except KeyboardInterrupt:
        _fail("interrupted; nothing was written", 130)


@contextmanager
def _staged_output(out: Path):
    """Yield a temporary directory; move its files into ``out`` only if the block succeeds."""
    out = Path(out)
    parent = out.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".gearbox-", dir=parent))
    try:
        yield tmp
        out.mkdir(parents=True, exist_ok=True)
        for f in tmp.iterdir():
            target = out / f.name
            if target.is_dir():
                shutil.rmtree(target)
            shutil.move(str(f), str(target))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _load(config: Optional[Path]):
    from .config import load
    return load(config)


@app.command()
def run(config: Optional[Path] = CONFIG, out: Path = OUT,
        solver: str = typer.Option("fourier", help="fourier (paper Eq. 27, LTI) | exact (periodic harmonic balance) | transient (Exudyn)"),
        figures: bool = typer.Option(True, help="write PNG figures")):
    """Steady-state dynamic response: bearing forces, mesh forces, LSC, spectra -> results.nc, summary.json, PNGs."""
    from . import api
    from .progress import status
    with _guard():
        cfg = _load(config)
        with status("building the coupled system"):
            system = api.build_system(cfg)
        with status(f"solving ({solver})"):
            res = api.run(cfg, solver=solver, system=system)
        with _staged_output(out) as tmp, status("writing results"):
            res.save(tmp, figures=figures)
        s = res.summary()
    typer.echo(_summary_text(s))
    typer.echo(f"wrote {out}/results.nc, {out}/summary.json" + (" and figures" if figures else ""))


@app.command()
def modes(config: Optional[Path] = CONFIG, out: Path = OUT,
          count: int = typer.Option(30, help="modes to print")):
    """Damped gyroscopic modal analysis -> modes.json (natural_frequencies_Hz ascending)."""
    from . import api
    from .solvers.modal import run_modal
    from .solvers.periodic import stability_report
    with _guard():
        cfg = _load(config)
        system = api.build_system(cfg)
        md = run_modal(system)
        data = md.to_json()
        data["stability"] = stability_report(system) if cfg.lumped_stage is None else None
        with _staged_output(out) as tmp:
            (tmp / "modes.json").write_text(json.dumps(data, indent=1))
    for k in range(min(count, len(md.natural_frequencies_Hz))):
        typer.echo(f"{k + 1:4d} {md.natural_frequencies_Hz[k]:12.3f} Hz  ζ={md.damping_ratios[k]:.4f}  "
                   f"{', '.join(md.dominant_dofs(k))}")
    for u in md.unstable:
        typer.echo(f"UNSTABLE mode {u['mode']}: Re λ = {u['eigenvalue_real_1_s']:.3g} 1/s at "
                   f"{u['frequency_Hz']:.2f} Hz ({', '.join(u['dominant_dofs'])})", err=True)
    st = data["stability"]
    if st:
        typer.echo(f"stability: LTI max Re λ = {st['lti_max_real_1_s']:.3g} 1/s; Floquet max |μ| "
                   + ", ".join(f"{k} {v:.4f}" for k, v in st["floquet_max_abs"].items() if v is not None))
    typer.echo(f"wrote {out}/modes.json")


@app.command()
def info(config: Optional[Path] = CONFIG,
         derived: bool = typer.Option(True, help="list every derived quantity with its rule")):
    """Kinematics, characteristic frequencies and the derived model parameters with their rules."""
    from .kinematics import compound_kinematics
    with _guard():
        cfg = _load(config)
        if cfg.lumped_stage is not None:
            _fail("info: the lumped single stage has no compound kinematics")
        kin = compound_kinematics(cfg)
        typer.echo(f"ratio ω_s1/ω_H = {kin.ratio:.5f}")
        typer.echo("speeds [r/min]:")
        for k, v in kin.speeds_rpm().items():
            typer.echo(f"  {k:28s} {v:12.3f}")
        typer.echo("characteristic frequencies [Hz]:")
        for k, v in kin.frequencies_Hz.items():
            typer.echo(f"  {k:8s} {v:12.4f}")
        typer.echo(f"torques [N·m]: s1 {kin.torque_s1:.1f}, r1→s2 {kin.torque_r1:.1f}, r2→H {kin.torque_r2:.1f}, "
                   f"output {kin.torque_out:.1f}")
        if derived:
            from . import api
            system = api.build_system(cfg)     # bearing coefficients at the converged static loads
            tr = system.train
            typer.echo("derived parameters (override in [overrides] by name):")
            for key, val, unit, rule in tr.derivations:
                typer.echo(f"  {key:34s} {val:14.6g} {unit:9s} {rule}")
            typer.echo("journal bearings (coefficients in the stage frame H = Z, V = Y; loads from the static solution):")
            for b in tr.bearings:
                i = b.info
                extra = (f"D={i['D_m']*1e3:.1f} mm L={i['L_m']*1e3:.1f} mm c={i['c_m']*1e6:.1f} µm ε={i['eccentricity']:.3f}"
                         if "D_m" in i else i.get("source", ""))
                typer.echo(f"  {b.name:14s} kxx={b.K[0,0]:.3g} kxy={b.K[0,1]:.3g} kyx={b.K[1,0]:.3g} kyy={b.K[1,1]:.3g} N/m  {extra}")
            typer.echo(_coupling_text(system, cfg))


@app.command()
def check(config: Optional[Path] = CONFIG, out: Path = OUT):
    """Self-checks of the assembled model -> check.json: rigid-body invariance of the train's elements, statics,
    mass matrix.  Exit 1 when a check fails (the paper's forms, e.g. [coupling] support_reference = "ground",
    are named by the checks they fail)."""
    from . import api
    from .checks import run_checks, write_checks
    with _guard():
        cfg = _load(config)
        system = api.build_system(cfg)
        checks = run_checks(system)
        with _staged_output(out) as tmp:
            write_checks(checks, tmp / "check.json")
    typer.echo(f"{'check':34s} {'residual':>10s} {'tolerance':>10s}  result")
    for c in checks:
        typer.echo(f"{c.name:34s} {c.residual:10.2e} {c.tolerance:10.1e}  {'pass' if c.passed else 'FAIL'}"
                   + (f"   {c.detail}" if c.detail and not c.passed else ""))
    failed = [c.name for c in checks if not c.passed]
    typer.echo(f"wrote {out}/check.json: {len(checks) - len(failed)} of {len(checks)} checks pass"
               + (f"; failing: {', '.join(failed)}" if failed else ""))
    if failed:
        raise typer.Exit(1)


def _coupling_text(system, cfg) -> str:
    """How every two-point element of the train is attached (its law, reference and station)."""
    c = cfg.coupling
    lines = ["coupling to the case ([coupling]; physical forms by default, the paper's as options):",
             f"  carrier_tilt = {str(c.carrier_tilt).lower()}   carrier_bearing_coupling = {c.carrier_bearing_coupling!r}   "
             f"support_reference = {c.support_reference!r}   encased_pins = {c.encased_pins!r}"]
    for e in system.couplings:
        law = ("exact fixed-frame law on carrier-frame coordinates (periodic, fH and 2fH)" if e.periodic else
               "Eq. 5: constant across the frames" if e.crosses_frames else f"{e.frame}-frame, constant")
        if e.reference == "case":
            masters = e.info.get("masters") or ([e.housing.split(":", 1)[1]] if e.housing else [])
            how = "mean rigid transport of" if len(masters) > 1 else "rigid transport of"
            ref = f"case at X={e.housing_xyz[0]:.3f} m" + (f" ({how} {', '.join(masters)})" if masters else " (rigid case)")
        elif e.reference == "ground":
            ref = "ground (foundation)"
        else:
            ref = f"body {e.housing}"
        lines.append(f"  {e.name:14s} {e.kind:8s} {ref}; {law}")
    return "\n".join(lines)


def _speed_list(text: str) -> list[float]:
    """'500:3500:13' (start:stop:count) or '1000,2000,3000' in r/min."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            import numpy as np
            return list(np.linspace(float(a), float(b), int(n)))
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise ConfigError(f"--speeds: cannot read {text!r}; write start:stop:count or a comma list in r/min") from None


@app.command()
def campbell(config: Optional[Path] = CONFIG, out: Path = OUT,
             speeds: str = typer.Option("300:3600:12", help="input speeds [r/min]: start:stop:count or a,b,c"),
             modes_count: int = typer.Option(40, "--modes", help="lowest modes to track"),
             theory: Optional[str] = typer.Option(None, help="journal-bearing theory for the sweep (default: config)")):
    """Campbell diagram: natural frequencies vs input speed (bearings recomputed) with mesh and rotation orders."""
    from .campbell import run_campbell
    with _guard():
        cfg = _load(config)
        if theory not in (None, "short", "finite"):
            raise ConfigError("--theory: choose short or finite")
        res = run_campbell(cfg, _speed_list(speeds), n_modes=modes_count, theory=theory, progress=True)
        with _staged_output(out) as tmp:
            res.to_json(tmp / "campbell.json")
            ax = res.plot()
            ax.figure.savefig(tmp / "campbell.png", dpi=110)
    for c in res.crossings[:40]:
        typer.echo(f"crossing: {c['order']:4s} with mode {c['mode']:3d} at {c['speed_rpm']:8.1f} r/min, {c['frequency_Hz']:9.2f} Hz")
    typer.echo(f"wrote {out}/campbell.json and campbell.png ({len(res.crossings)} crossings)")


@app.command("isolator-map")
def isolator_map(config: Optional[Path] = CONFIG, out: Path = OUT,
                 stiffness: str = typer.Option("10:800:12", help="isolator stiffness [N/um], log-spaced start:stop:count "
                                               "or a comma list"),
                 counts: str = typer.Option("3:18:16", help="isolator counts start:stop:count or a comma list")):
    """Natural frequencies vs isolator stiffness (at the config's count) and count (at its stiffness)."""
    import numpy as np
    from .isolator_map import run_isolator_map
    with _guard():
        cfg = _load(config)
        if cfg.case.model != "reduced":
            raise ConfigError("case.model: the isolator map needs the reduced twin-layer case (model = 'reduced')")
        if ":" in stiffness:
            a, b, n = stiffness.split(":")
            ks = np.geomspace(float(a), float(b), int(n)) * 1e6
        else:
            ks = np.array([float(x) for x in stiffness.split(",")]) * 1e6
        ns = np.array(_speed_list(counts)).round()
        maps = [run_isolator_map(cfg, "isolator_stiffness_N_m", ks, progress=True),
                run_isolator_map(cfg, "n_isolators", ns, progress=True)]
        with _staged_output(out) as tmp:
            for m, name in zip(maps, ("stiffness", "count")):
                m.to_json(tmp / f"isolator_map_{name}.json")
                m.plot().figure.savefig(tmp / f"isolator_map_{name}.png", dpi=110)
    typer.echo(f"wrote {out}/isolator_map_stiffness.json/.png and isolator_map_count.json/.png")


@app.command()
def reduce(source: Optional[Path] = typer.Argument(None, help="geometry TOML (or a TOML with an [stl] table "
                                                   "for STL surfaces) or mesh file (.msh, .inp, .npz); default: the twin-layer case"),
           out: Path = OUT, vtk: bool = typer.Option(False, help="write mode shapes as .vtu"),
           mesh_size: Optional[str] = typer.Option(None, help="mesh size, e.g. '25 mm' or 0.025 (m)"),
           cutoff: Optional[str] = typer.Option(None, help="superelement cutoff, e.g. '2917 Hz' (default 1.5 f1)"),
           isolator_counts: Optional[str] = typer.Option(None, help="isolator counts the shells get candidate seats "
                                                         "for, e.g. '3,6,9,12,15,18' (default 3..18)")):
    """Mesh → FE matrices → Craig-Bampton reduced case file (reduced_case/)."""
    with _guard():
        from reduced_case.cli import reduce_command
        from .units import to_si
        size = to_si(mesh_size, "length", "--mesh-size") if mesh_size else None
        if size is not None and size <= 0:
            raise ConfigError("--mesh-size: must be > 0")
        path = reduce_command(source, out, vtk=vtk, mesh_size_m=size, cutoff_Hz=cutoff, isolator_counts=isolator_counts)
    typer.echo(f"wrote {path}")


def _summary_text(s: dict) -> str:
    lines = [f"solver: {s['solver']}   window {s['window_s']:.3f} s"]
    f = s["frequencies_Hz"]
    lines.append("f1 = {:.2f} Hz, f2 = {:.2f} Hz, fH = {:.4f} Hz".format(f.get("f1", 0), f.get("f2", 0), f.get("fH", 0)))
    lines.append(f"{'bearing':15s} {'Z min':>10s} {'Z max':>10s} {'Y min':>10s} {'Y max':>10s} {'RMS |F|':>10s} "
                 f"{'RMS dyn':>10s}  [N]")
    for name, b in s["bearing_force_N"].items():
        dyn = b.get("rms_dynamic", float("nan"))
        lines.append(f"{name:15s} {b['Z']['min']:10.0f} {b['Z']['max']:10.0f} {b['Y']['min']:10.0f} "
                     f"{b['Y']['max']:10.0f} {b['rms_resultant']:10.0f} {dyn:10.0f}")
    def rng(r):
        return "[" + ", ".join(f"{x:.4f}" for x in r) + "]" if r is not None else "-"

    for st, v in s["lsc"].items():
        lines.append(f"LSC {st}: B = {v['B']:.4f}  external {rng(v.get('external_range'))}  "
                     f"internal {rng(v.get('internal_range'))}")
    return "\n".join(lines)


def main():  # pragma: no cover
    app()


from . import cli_sweep  # noqa: E402,F401  (registers gearbox sweep)
from . import cli_transient  # noqa: E402,F401  (registers gearbox transient, compare)
from . import cli_montecarlo  # noqa: E402,F401  (registers gearbox montecarlo)
from . import cli_optimize  # noqa: E402,F401  (registers gearbox optimize)

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
