"""``gearbox reduce`` and ``gearbox cache`` (registered on the app of :mod:`mbs.cli`).

Every option of the reduction (:func:`reduced_case.pipeline.reduce_case`) is parsed and checked here
before meshing starts, and forwarded.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from reduced_case.seats import DEFAULT_C_RADIAL_NS_M, DEFAULT_K_RADIAL_N_M, DEFAULT_N_ISOLATORS, N_MAX, N_MIN

from .budget import check_reduction_memory
from .app import OUT, app
from .io import check_out, guard
from .parse import ISOLATOR_STIFFNESS, Spec, parse_count, parse_quantity, parse_values
from gearbox_base.files import existing_file
from gearbox_base.units import ConfigError

MESH_SIZE = Spec("--mesh-size", "length", "m", 1.0, 0.0, None, lo_open=True)
CUTOFF = Spec("--cutoff", "frequency", "Hz", 1.0, 0.0, 1e5, lo_open=True)
COUNTS = Spec("--isolator-counts", None, "", 1.0, N_MIN, N_MAX, integer=True)
N_ISOLATORS = Spec("--n-isolators", None, "", 1.0, N_MIN, N_MAX, integer=True)
# a bare isolator stiffness is N/µm in every option (as isolator-map --stiffness), not N/m
K_RADIAL = Spec("--k-radial", "stiffness", "N/µm", 1e6, 0.0, 1e6, lo_open=True, plausible=ISOLATOR_STIFFNESS.plausible)
C_RADIAL = Spec("--c-radial", "damping", "N*s/m", 1.0, 0.0, 1e10)
SOURCES = (".toml", ".msh", ".inp", ".npz")


def _check_source(source: Optional[Path]) -> None:
    if source is None:
        return
    existing_file(source, "source", f"a geometry TOML or a mesh file ({', '.join(SOURCES)})", empty_ok=True)
    if source.suffix.lower() not in SOURCES:
        raise ConfigError(f"source: {source.name} has the unknown type {source.suffix!r}; allowed {', '.join(SOURCES)}")


@app.command()
def reduce(source: Optional[Path] = typer.Argument(None, help="geometry TOML (or a TOML with an [stl] table "
                                                   "for STL surfaces) or mesh file (.msh, .inp, .npz); default: the twin-layer case"),
           out: Path = OUT, vtk: bool = typer.Option(False, help="write mode shapes as .vtu"),
           mesh_size: Optional[str] = typer.Option(None, help="mesh size, e.g. '25 mm' or 0.025 (m)"),
           cutoff: Optional[str] = typer.Option(None, help="superelement cutoff, e.g. '2917 Hz' (default 1.5 f1)"),
           isolator_counts: Optional[str] = typer.Option(None, help="isolator counts the shells get candidate seats "
                                                         "for, e.g. '3,6,9,12,15,18' (default 3..18)"),
           n_isolators: int = typer.Option(DEFAULT_N_ISOLATORS, help="isolators in the written superelement, one of "
                                           "the isolator counts"),
           k_radial: str = typer.Option(f"{DEFAULT_K_RADIAL_N_M / 1e6:g} N/um", help="radial isolator stiffness of the "
                                        "written superelement, e.g. '350 N/um' (a bare number is N/µm, as in "
                                        "isolator-map --stiffness)"),
           c_radial: str = typer.Option(f"{DEFAULT_C_RADIAL_NS_M:g} N*s/m", help="radial isolator damping of the written "
                                        "superelement (a bare number is N*s/m)")):
    """Mesh → FE matrices → Craig-Bampton reduced case file (reduced_case/)."""
    with guard():
        check_out(out)
        _check_source(source)
        size = parse_quantity(mesh_size, MESH_SIZE) if mesh_size is not None else None
        cut = parse_quantity(cutoff, CUTOFF) if cutoff is not None else None
        counts = [int(c) for c in parse_values(isolator_counts, COUNTS)] if isolator_counts is not None else None
        n = parse_count(n_isolators, N_ISOLATORS)
        if counts is not None and n not in counts:
            raise ConfigError(f"--n-isolators: {n} is not one of --isolator-counts {counts}")
        k = parse_quantity(k_radial, K_RADIAL)
        c = parse_quantity(c_radial, C_RADIAL)
        # deferred on purpose: importing the pipeline loads scipy.linalg's BLAS, which must not be
        # loaded before the --threads limit of every other command (their results depend on it)
        from reduced_case.pipeline import reduce_case
        path = reduce_case(source, out, vtk=vtk, mesh_size_m=size, cutoff_Hz=cut, isolator_counts=counts,
                           n_isolators=n, k_radial=k, c_radial=c, check_memory=check_reduction_memory)
    typer.echo(f"wrote {path}")


cache_app = typer.Typer(help="the reduced-case cache ($MARINE_GEARBOX_CACHE, default ~/.cache/marine-gearbox)",
                        no_args_is_help=True, rich_markup_mode=None)
app.add_typer(cache_app, name="cache")


@cache_app.command("list")
def cache_list():
    """List the cached reduced shells (and the shells installed with the package) with their sizes."""
    from .cache import entries, location
    with guard():
        rows = entries()
        typer.echo(f"cache: {location()}")
        for e in rows:
            typer.echo(f"  {e['name']:44s} {e['size_MB']:9.1f} MB  {e['modified']}  {e['what']}")
        total = sum(e["size_MB"] for e in rows if e["kind"] == "cache")
        typer.echo(f"{sum(e['kind'] == 'cache' for e in rows)} cached file(s), {total:.1f} MB")


@cache_app.command("clear")
def cache_clear(older_than_days: Optional[float] = typer.Option(None, "--older-than", help="only files not used for this many days"),
                dry_run: bool = typer.Option(False, "--dry-run", help="show what would be removed")):
    """Remove cached shells (the ones installed with the package stay)."""
    from .cache import clear
    with guard():
        if older_than_days is not None and not (math.isfinite(older_than_days) and older_than_days >= 0):
            raise ConfigError(f"--older-than: must be >= 0 days, got {older_than_days:g}")
        removed = clear(older_than_days, dry_run=dry_run)
    mb = sum(r["size_MB"] for r in removed)
    typer.echo(f"{'would remove' if dry_run else 'removed'} {len(removed)} file(s), {mb:.1f} MB")
