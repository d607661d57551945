"""``gearbox run``, ``modes``, ``info``, ``check``, ``campbell`` and ``isolator-map`` (registered on the app of
:mod:`mbs.cli.app`): parse, call the library, write files.  Nothing more.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from .app import CONFIG, OUT, app, summary_text
from .io import check_out
from .io import fail as _fail
from .io import guard as _guard
from .io import staged_output as _staged_output
from ..model.config import load
from gearbox_base.units import ConfigError


@app.command()
def run(config: Optional[Path] = CONFIG, out: Path = OUT,
        solver: str = typer.Option("fourier", help="fourier (paper Eq. 27, LTI) | exact (periodic harmonic balance) | transient (Exudyn)"),
        figures: bool = typer.Option(True, help="write PNG figures")):
    """Steady-state dynamic response: bearing forces, mesh forces, LSC, spectra -> results.nc, summary.json, PNGs."""
    from .. import api
    from .budget import RUN_FIGURES, check_disk, check_memory
    from .parse import parse_choice
    from gearbox_base.progress import status
    with _guard():
        check_out(out)
        parse_choice(solver, "--solver", api.SOLVERS)
        cfg = load(config)
        check_memory(cfg, solver, 43, settle_auto=True)     # the train's DOFs: a lower bound before the build
        check_disk(out, cfg, figures=RUN_FIGURES if figures else 0)
        with status("building the coupled system"):
            system = api.build_system(cfg)
        check_memory(cfg, solver, system.n, settle_auto=True)
        with status(f"solving ({solver})"):
            res = api.run(cfg, solver=solver, system=system)
        with _staged_output(out) as tmp, status("writing results"):
            res.save(tmp, figures=figures)
        s = res.summary()
    typer.echo(summary_text(s))
    typer.echo(f"wrote {out}/results.nc, {out}/summary.json" + (" and figures" if figures else ""))


@app.command()
def modes(config: Optional[Path] = CONFIG, out: Path = OUT,
          count: int = typer.Option(30, help="natural frequencies to print (and at most as many overdamped roots)"),
          stability: bool = typer.Option(True, help="also the Floquet multipliers of the periodic families "
                                         "(minutes on the reduced case)")):
    """Damped gyroscopic modal analysis -> modes.json (natural_frequencies_Hz ascending; oscillatory modes and
    overdamped roots listed apart)."""
    from .. import api
    from .parse import Spec, parse_count
    from gearbox_base.progress import status
    from ..solvers.modal import run_modal
    from ..solvers.exact import stability_report
    with _guard():
        check_out(out)
        parse_count(count, Spec("--count", None, "", 1.0, 1, 10 ** 5, integer=True))
        cfg = load(config)
        with status("building the coupled system"):
            system = api.build_system(cfg)
        with status("modal analysis"):
            md = run_modal(system)
        data = md.to_json()
        data["stability"] = None
        if stability and cfg.lumped_stage is None:
            with status("stability: Floquet multipliers of 3 periodic families"):
                data["stability"] = stability_report(system)
        with _staged_output(out) as tmp:
            (tmp / "modes.json").write_text(json.dumps(data, indent=1))
    typer.echo(_modes_text(md, count))
    for u in md.unstable:
        typer.echo(f"UNSTABLE mode {u['mode']}: Re λ = {u['eigenvalue_real_1_s']:.3g} 1/s at "
                   f"{u['frequency_Hz']:.2f} Hz ({', '.join(u['dominant_dofs'])}); growth means "
                   f"{md.growth_rule}", err=True)
    st = data["stability"]
    if st:
        typer.echo(f"stability: LTI max Re λ = {st['lti_max_real_1_s']:.3g} 1/s; Floquet max |μ| "
                   + ", ".join(f"{k} {v:.4f}" for k, v in st["floquet_max_abs"].items() if v is not None)
                   + f" ({'stable' if st['stable'] else 'UNSTABLE'}; {st['tolerance_rule']})")
    typer.echo(f"wrote {out}/modes.json")


def _modes_text(md, count: int) -> str:
    """Natural frequencies of the oscillatory modes, then the overdamped roots apart (decay rates)."""
    osc, od = md.oscillatory, md.overdamped
    lines = []
    if md.n_rigid:
        rb = md.rigid_body_modes()
        lines.append(f"rigid-body modes: {md.n_rigid} (zero roots |λ| ≤ {rb['zero_tolerance_1_s']:.2g}"
                     " 1/s and a null space of K; neither oscillatory nor unstable)")
        for m in rb["modes"]:
            lines.append(f"{m['mode']:4d}        0 Hz    moves {', '.join(m['moves'][:6])}"
                         + (f" and {len(m['moves']) - 6} more" if len(m["moves"]) > 6 else ""))
    lines.append(f"natural frequencies: {len(osc)} oscillatory modes (mode numbers as in modes.json)")
    for k in osc[:count]:
        lines.append(f"{k + 1:4d} {md.natural_frequencies_Hz[k]:12.3f} Hz  ζ={md.damping_ratios[k]:.4f}  "
                     f"{', '.join(md.dominant_dofs(k))}")
    if len(osc) > count:
        lines.append(f"     ... {len(osc) - count} more in modes.json")
    if len(od):
        lines.append(f"overdamped roots: {len(od)} real eigenvalues (no oscillation; decay rate −Re λ)")
        for k in od[:count]:
            lines.append(f"{k + 1:4d} {-md.eigenvalues[k].real:12.4g} 1/s  {', '.join(md.dominant_dofs(k))}")
        if len(od) > count:
            lines.append(f"     ... {len(od) - count} more in modes.json")
    return "\n".join(lines)


@app.command()
def info(config: Optional[Path] = CONFIG,
         derived: bool = typer.Option(True, help="list every derived quantity with its rule")):
    """Kinematics, characteristic frequencies and the derived model parameters with their rules."""
    from ..model.kinematics import compound_kinematics
    with _guard():
        cfg = load(config)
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
            from .. import api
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
            typer.echo(_weights_text(system))


@app.command()
def check(config: Optional[Path] = CONFIG, out: Path = OUT):
    """Self-checks of the assembled model -> check.json: rigid-body invariance of the train's elements, statics,
    mass matrix.  Exit 1 when a check fails (the paper's forms, e.g. [coupling] support_reference = "ground",
    are named by the checks they fail)."""
    from .. import api
    from ..analyses.checks import run_checks, write_checks
    with _guard():
        check_out(out)
        cfg = load(config)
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


def _weights_text(system) -> str:
    """The weight of every part and how it reaches the foundation (``gearbox check``: statics.foundation_weight)."""
    from ..analyses.checks import weight_table
    lines = [f"weights (g = {system.train.gravity:g} m/s²; the foundation carries the total):"]
    for part, m, w, note in weight_table(system):
        lines.append(f"  {part:14s} {m:10.4g} kg {w:12.6g} N  {note}")
    return "\n".join(lines)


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


@app.command()
def campbell(config: Optional[Path] = CONFIG, out: Path = OUT,
             speeds: str = typer.Option("300:3600:12", help="input speeds [r/min]: start:stop:count or a,b,c"),
             modes_count: int = typer.Option(40, "--modes", help="lowest modes to track"),
             theory: Optional[str] = typer.Option(None, help="journal-bearing theory for the sweep (default: config)")):
    """Campbell diagram: natural frequencies vs input speed (bearings recomputed) with mesh and rotation orders."""
    from ..bearings import THEORIES
    from ..analyses.campbell import run_campbell
    from .parse import SPEEDS, Spec, parse_choice, parse_count, parse_values
    with _guard():
        check_out(out)
        speeds_rpm = parse_values(speeds, SPEEDS) / SPEEDS.factor
        parse_count(modes_count, Spec("--modes", None, "", 1.0, 1, 2000, integer=True))
        parse_choice(theory, "--theory", tuple(THEORIES))
        cfg = load(config)
        res = run_campbell(cfg, speeds_rpm, n_modes=modes_count, theory=theory, progress=True)
        with _staged_output(out) as tmp:
            res.to_json(tmp / "campbell.json")
            ax = res.plot()
            ax.figure.savefig(tmp / "campbell.png", dpi=110)
    from ..analyses.campbell import LIGHT_DAMPING
    light = [c for c in res.crossings if c.get("damping_ratio", 0.0) < LIGHT_DAMPING]
    for c in light[:40]:
        typer.echo(f"crossing: {c['order']:4s} with mode {c['mode']:3d} at {c['speed_rpm']:8.1f} r/min, "
                   f"{c['frequency_Hz']:9.2f} Hz, ζ = {c['damping_ratio']:.3f}")
    if len(light) > 40:
        typer.echo(f"... {len(light) - 40} more crossings with lightly damped modes in campbell.json")
    typer.echo(f"wrote {out}/campbell.json and campbell.png ({len(light)} crossings with lightly damped modes, "
               f"ζ < {LIGHT_DAMPING:g}; {len(res.crossings) - len(light)} more with heavily damped ones)")


@app.command("isolator-map")
def isolator_map(config: Optional[Path] = CONFIG, out: Path = OUT,
                 stiffness: str = typer.Option("10:800:12", help="isolator stiffness [N/um], log-spaced start:stop:count "
                                               "or a comma list"),
                 counts: str = typer.Option("3:18:16", help="isolator counts start:stop:count or a comma list")):
    """Natural frequencies vs isolator stiffness (at the config's count) and count (at its stiffness)."""
    from .parse import ISOLATOR_COUNTS, ISOLATOR_STIFFNESS, parse_values
    from ..analyses.isolator_map import run_isolator_map
    with _guard():
        check_out(out)
        ks = parse_values(stiffness, ISOLATOR_STIFFNESS)
        ns = parse_values(counts, ISOLATOR_COUNTS)
        cfg = load(config)
        if cfg.case.model != "reduced":
            raise ConfigError("case.model: the isolator map needs the reduced twin-layer case (model = 'reduced')")
        maps = [run_isolator_map(cfg, "isolator_stiffness_N_m", ks, progress=True),
                run_isolator_map(cfg, "n_isolators", ns, progress=True)]
        with _staged_output(out) as tmp:
            for m, name in zip(maps, ("stiffness", "count")):
                m.to_json(tmp / f"isolator_map_{name}.json")
                m.plot().figure.savefig(tmp / f"isolator_map_{name}.png", dpi=110)
    typer.echo(f"wrote {out}/isolator_map_stiffness.json/.png and isolator_map_count.json/.png")
