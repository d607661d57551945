"""Command-line work of ``gearbox reduce`` (the lead hooks :func:`reduce_command` into mbs.cli).

Also runnable on its own::

    python -m reduced_case.cli mesh --size 0.08 --out reduced_case/data/twin_layer_coarse.npz   # regenerate the default mesh
    python -m reduced_case.cli mesh --size 0.012 --out /tmp/paper.npz               # paper-scale (~0.8 M nodes), not committed
    python -m reduced_case.cli reduce [GEOMETRY.toml | STL.toml | MESH.msh|.inp|.npz] --out DIR [--vtk] [--mesh-size 0.05] [--cutoff 2917]

A TOML source is either a geometry (``[geometry]`` table, optional ``mesh_size``) or an STL
import (``[stl]`` table, see :func:`_stl_mesh`); both may give ``cutoff`` (Hz).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from mbs.units import ConfigError, to_si


def _progress_ui():
    """Bars on a terminal; plain progress lines every few seconds in a log (mbs.progress)."""
    from mbs.progress import PlainTasks, on_terminal
    if not on_terminal():
        return PlainTasks("reduce")
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.fields[info]}"),
                    TimeElapsedColumn(), transient=False)


def _si(value, kind: str, field: str) -> float:
    """Number or unit string -> SI; a plain number given as text (argparse) counts as SI."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    return to_si(value, kind, field)


def _read_toml(path: Path) -> dict:
    import tomllib

    from mbs.config import read_text_file

    text = read_text_file(path, "source")
    try:
        return tomllib.loads(text)
    except Exception as e:
        raise ConfigError(f"{path.name}: not valid TOML ({e})") from None


def _stl_mesh(d: dict, base: Path, mesh_size_m: float | None, progress=None):
    """Mesh of two watertight STL bodies from the ``[stl]`` table of a TOML::

        [stl]
        inner = "inner.stl"          # paths relative to the TOML file
        outer = "outer.stl"
        scale = 1e-3                 # file length unit -> m (default 1)
        mesh_size = "40 mm"          # or the top-level mesh_size / --mesh-size
        tol = "4 mm"                 # selection tolerance (default mesh_size / 10)
        [stl.groups.bore_in]         # one cylinder selector (m, after scale) per group ...
        centre = [-0.15, 0, 0]
        axis = [1, 0, 0]
        radius = 0.1
        half_length = 0.05
        [[stl.groups.bolt_holes]]    # ... or a list of them (their union)
        ...

    Groups needed: bore_in, bore_out, bore_m1..bore_m5, seat_inner (on ``inner``),
    seat_outer, bolt_holes (on ``outer``); see :func:`reduced_case.mesh_io.import_stl`."""
    from .mesh_io import import_stl

    t = d["stl"]
    if not isinstance(t, dict):
        raise ConfigError("stl: must be a table with inner, outer and groups")
    for k in ("inner", "outer", "groups"):
        if k not in t:
            raise ConfigError(f"stl.{k}: missing (need inner, outer, groups)")
    unknown = set(t) - {"inner", "outer", "groups", "scale", "mesh_size", "tol", "order"}
    if unknown:
        raise ConfigError(f"stl: unknown keys {sorted(unknown)}")
    h = mesh_size_m or (_si(t["mesh_size"], "length", "stl.mesh_size") if "mesh_size" in t else None)
    if h is None:
        raise ConfigError("stl.mesh_size: missing (or give --mesh-size)")
    if not h > 0:
        raise ConfigError(f"mesh_size: must be > 0 m, got {h!r}")
    try:
        scale, order = float(t.get("scale", 1.0)), int(t.get("order", 2))
    except (TypeError, ValueError):
        raise ConfigError(f"stl.scale / stl.order: numbers expected, got {t.get('scale')!r}, {t.get('order')!r}") from None
    if not scale > 0:
        raise ConfigError(f"stl.scale: must be > 0, got {scale!r}")
    if order not in (1, 2):
        raise ConfigError(f"stl.order: must be 1 (Tet4) or 2 (Tet10), got {order!r}")
    groups = {}
    for g, sel in t["groups"].items():
        sels = [sel] if isinstance(sel, dict) else list(sel)
        out = []
        for s in sels:
            s = dict(s)
            for k in ("radius", "half_length"):
                if k in s:
                    s[k] = _si(s[k], "length", f"stl.groups.{g}.{k}")
            out.append(s)
        groups[g] = out
    tol = _si(t["tol"], "length", "stl.tol") if "tol" in t else None
    return import_stl(base / t["inner"], base / t["outer"], groups, h, order=order, scale=scale, tol=tol), h


def reduce_command(source: Path | None, out: Path, vtk: bool = False, mesh_size_m: float | None = None,
                   n_isolators: int = 18, k_radial="7.3e6 N/m", c_radial="6.6e5 N*s/m",
                   cutoff_Hz: float | str | None = None, isolator_counts=None) -> Path:
    """Geometry TOML, STL-import TOML, mesh file or nothing (default case) -> reduced-case ``.npz``.

    Progress bars on meshing, assembly, factorisation and eigen solve.  Returns the file
    written (``out/case-<hash16>.npz``: a :class:`~reduced_case.superelement.CaseSuperelement`
    with the foundation-force rows).  With ``vtk`` also writes ``out/modes.vtu`` (mode shapes
    of the coupled case, for ParaView; the shells are then reduced once with their bases).
    ``cutoff_Hz`` (or ``cutoff`` in the TOML): superelement cutoff [Hz], default 2917 Hz.
    ``isolator_counts`` (or ``isolator_counts`` in the TOML): the isolator counts the shells get
    candidate seats for (default all of 3..18: 102 seats per row; e.g. [3, 6, 9, 12, 15, 18]: 36);
    ``n_isolators`` must be one of them.  Atomic writes: no partial files on error.
    """
    import tempfile

    from .case_file import DEFAULT_MESH, DEFAULT_MESH_SIZE, default_geometry, shells_for_mesh
    from .geometry import CaseGeometry, build_mesh
    from .mesh_check import InvertedElements
    from .mesh_io import load_npz, read_mesh
    from .substructure import ALL_COUNTS, DEFAULT_CUTOFF_HZ, Isolators, Layout, check_counts

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {str(out)!r} exists and is not a directory")
    if mesh_size_m is not None:
        mesh_size_m = _si(mesh_size_m, "length", "mesh_size")
        if not mesh_size_m > 0:
            raise ConfigError(f"mesh_size: must be > 0 m, got {mesh_size_m!r}")
    d = {}
    if source is not None and Path(source).suffix.lower() == ".toml":
        if not Path(source).exists():
            raise ConfigError(f"{str(source)!r} does not exist")
        d = _read_toml(Path(source))
    if cutoff_Hz is None and "cutoff" in d:
        cutoff_Hz = d["cutoff"]
    cutoff_Hz = DEFAULT_CUTOFF_HZ if cutoff_Hz is None else _si(cutoff_Hz, "frequency", "cutoff")
    if not cutoff_Hz > 0:
        raise ConfigError(f"cutoff: must be > 0 Hz, got {cutoff_Hz!r}")
    if isolator_counts is None:
        isolator_counts = d.get("isolator_counts", ALL_COUNTS)
    if isinstance(isolator_counts, str):
        isolator_counts = [c for c in isolator_counts.replace(",", " ").split()]
        try:
            isolator_counts = [int(c) if c.lstrip("+-").isdigit() else float(c) for c in isolator_counts]   # (errors echo "2", not "2.0")
        except ValueError:
            raise ConfigError(f"isolator_counts: integers in 3..18 expected, got {isolator_counts!r}") from None
    isolator_counts = check_counts(isolator_counts)
    Isolators.make(n_isolators, k_radial, c_radial)      # bad values fail now, not after the reduction
    if n_isolators not in isolator_counts:
        raise ConfigError(f"n_isolators: {n_isolators} is not in isolator_counts {list(isolator_counts)}")
    prov = {}
    with _progress_ui() as ui:
        tmesh = ui.add_task("meshing", total=1, info="")
        geometry = None
        if "stl" in d:
            mesh, h = _stl_mesh(d, Path(source).parent, mesh_size_m or (_si(d["mesh_size"], "length", "mesh_size")
                                                                         if "mesh_size" in d else None))
            layout = Layout.infer(mesh)
            ui.update(tmesh, completed=1, info=f"{Path(source).name} (STL): h = {h * 1000:.0f} mm, {mesh.n_nodes} nodes")
            prov["source"] = Path(source).name
        elif source is None or Path(source).suffix.lower() == ".toml":
            if source is None:
                geometry = default_geometry()
            else:
                geometry = CaseGeometry.from_toml_dict(d.get("geometry", {k: v for k, v in d.items() if k not in
                                                                     ("mesh_size", "cutoff", "isolator_counts")}))
                mesh_size_m = mesh_size_m or (_si(d["mesh_size"], "length", "mesh_size") if "mesh_size" in d else None)
            if source is None and mesh_size_m is None and DEFAULT_MESH.exists():
                mesh = load_npz(DEFAULT_MESH)
                ui.update(tmesh, completed=1, info=f"committed {DEFAULT_MESH.name}: {mesh.n_nodes} nodes")
            else:
                h = mesh_size_m or DEFAULT_MESH_SIZE
                with tempfile.TemporaryDirectory() as td:
                    msh = build_mesh(geometry, h, Path(td) / "case.msh",
                                     progress=lambda s: ui.update(tmesh, info=s))
                    try:
                        mesh = read_mesh(msh)
                    except InvertedElements as e:
                        raise ConfigError(f"mesh_size (--mesh-size): {h:g} m gives {e.count} inverted Tet10 elements of {e.total} "
                                          f"(non-positive Jacobian even with straight edges); try a size a few per "
                                          f"cent away, e.g. {0.95 * h:.3g} or {1.05 * h:.3g} m") from None
                ui.update(tmesh, completed=1, info=f"h = {h * 1000:.0f} mm: {mesh.n_nodes} nodes")
            layout = Layout.from_geometry(geometry)
            prov["geometry"] = geometry.to_dict()
        else:
            src = Path(source)
            mesh = read_mesh(src)
            layout = Layout.infer(mesh)
            ui.update(tmesh, completed=1, info=f"{src.name}: {mesh.n_nodes} nodes")
            prov["source"] = src.name
        layout = layout.with_counts(isolator_counts)
        from mbs.budget import check_reduction_memory
        check_reduction_memory(mesh.n_nodes)
        order = ["assembly", "factorisation", "eigen solve", "static modes + projection"]
        tasks = {ph: ui.add_task(ph, total=2, info="") for ph in order}
        phase_of = {"assemble": "assembly", "factorise": "factorisation", "eigen": "eigen solve",
                    "attachment_modes": "static modes + projection", "projection": "static modes + projection"}
        state = {}

        def progress(ph, info):
            if ph == "factorised":      # the factor's size and where it lives, on the factorisation bar
                ui.update(tasks["factorisation"], info=f"{info.get('body', '')} factor {info['factor_GB']:.1f} GB"
                                                       f" {info.get('precision', '')}"
                                                       + (" (out of core)" if info.get("out_of_core") else ""))
                return
            if ph == "eigen_iteration":     # Krylov basis size, modes below the cutoff, last change
                ui.update(tasks["eigen solve"], info=f"{info.get('body', '')} basis {info['basis']}, "
                                                     f"{info['n_wanted']} modes, change {info['change']:.0e}")
                return
            name = phase_of.get(ph)
            if name is None:
                return
            body = info.get("body", "")
            prev = state.get(name)
            if prev is not None:
                ui.advance(tasks[name], 1) if prev != body else None
            state[name] = body
            ui.update(tasks[name], info=f"{body} " + ", ".join(f"{k}={v:.0f}" if isinstance(v, float) else f"{k}={v}"
                                                                for k, v in info.items() if k != "body"))
            # an earlier phase of this body is done
            for p in order[:order.index(name)]:
                if state.get(p) == body:
                    ui.update(tasks[p], completed=min(2, ui.tasks[tasks[p]].completed + 1))
                    state[p] = None

        case = shells_for_mesh(mesh, layout, cutoff_Hz=cutoff_Hz, progress=progress, provenance=prov, use_cache=True,
                               keep_basis=vtk)
        for t in tasks.values():
            ui.update(t, completed=2)
    se = case.with_isolators(n_isolators, k_radial, c_radial)
    out.mkdir(parents=True, exist_ok=True)
    path = se.save(out / f"case-{se.content_hash[:16]}.npz")
    if vtk:
        write_mode_vtu(mesh, layout, out / "modes.vtu", n_isolators, k_radial, c_radial, case=case)
    return path


def write_mode_vtu(mesh, layout, path: Path, n_isolators=18, k_radial=7.3e6, c_radial=6.6e5, n_modes: int = 12,
                   case=None) -> Path:
    """Mode shapes of the coupled case (level-2 system, masters free, feet fixed) as point data
    ``mode_NN_<f>Hz`` (3-vectors, scaled to a largest component of 1).  ``case``: shells reduced
    with ``keep_basis`` (reduced here if not given)."""
    import meshio
    import numpy as np
    import scipy.linalg as sla

    from mbs.atomic import atomic_output

    from .reduction import expand
    from .substructure import Isolators, TwinLayerCase

    if case is None or case.inner.basis is None or case.outer.basis is None:
        case = TwinLayerCase.from_mesh(mesh, layout, keep_basis=True)
    iso = Isolators.make(n_isolators, k_radial, c_radial)
    M2, K2, _ = case.coupled_matrices(iso)
    w2, Q = sla.eigh(K2, M2, subset_by_index=(0, min(n_modes, K2.shape[0]) - 1))
    idx = case.layout.seat_index(iso.n)
    point_data = {}
    nodes_all = np.zeros((mesh.n_nodes, 3, len(w2)))
    ni = case.inner.n_master_dof + case.inner.n_modes
    col_i = np.concatenate([np.arange(ni), ni + (3 * idx[:, None] + np.arange(3)).ravel()])
    no = case.outer.n_modes
    col_o = np.concatenate([np.arange(no), no + (3 * idx[:, None] + np.arange(3)).ravel()])
    for b, rb, cols, off in (("inner", case.inner, col_i, 0), ("outer", case.outer, col_o, len(col_i))):
        sub, ids = mesh.body(b)
        for j in range(len(w2)):
            q = np.zeros(rb.M.shape[0])
            q[cols] = Q[off:off + len(cols), j]
            nodes_all[ids, :, j] = expand(rb, q, 3 * sub.n_nodes).reshape(-1, 3)
    for j in range(len(w2)):
        f = np.sqrt(abs(w2[j])) / (2 * np.pi)
        point_data[f"mode_{j + 1:02d}_{f:.1f}Hz"] = nodes_all[:, :, j] / np.abs(nodes_all[:, :, j]).max()
    cells = [("tetra10" if v.shape[1] == 10 else "tetra", v) for v in mesh.volumes.values()]
    with atomic_output(path, ".tmp.vtu") as tmp:
        meshio.write(tmp, meshio.Mesh(mesh.nodes, cells, point_data=point_data), file_format="vtu")
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reduced_case.cli")
    sub = ap.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("mesh", help="generate the parametric twin-layer mesh (.npz or .msh)")
    m.add_argument("--size", default="0.08", help="mesh size, m or unit string ('30 mm')")
    m.add_argument("--out", type=Path, required=True)
    m.add_argument("--order", type=int, default=2)
    m.add_argument("--geometry", type=Path, default=None, help="TOML with a [geometry] table")
    r = sub.add_parser("reduce")
    r.add_argument("source", nargs="?", type=Path, default=None)
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("--vtk", action="store_true")
    r.add_argument("--mesh-size", default=None)
    r.add_argument("--cutoff", default=None, help="superelement cutoff, Hz or unit string (default 2917 Hz)")
    r.add_argument("--isolator-counts", default=None,
                   help="isolator counts to give candidate seats, e.g. '3,6,9,12,15,18' (default 3..18)")
    r.add_argument("--n-isolators", type=int, default=18,
                   help="isolators in the written superelement, one of the isolator counts (default 18)")
    r.add_argument("--k-radial", default="7.3e6 N/m", help="isolator radial stiffness, N/m or unit string (default 7.3e6 N/m)")
    r.add_argument("--c-radial", default="6.6e5 N*s/m", help="isolator radial damping, N*s/m or unit string (default 6.6e5 N*s/m)")
    a = ap.parse_args(argv)
    try:
        if a.cmd == "mesh":
            from .case_file import make_default_mesh
            from .geometry import CaseGeometry, build_mesh

            h = _si(a.size, "length", "--size")
            g = None
            if a.geometry:
                d = _read_toml(a.geometry)
                g = CaseGeometry.from_toml_dict(d.get("geometry", d))
            t = time.perf_counter()
            if a.out.suffix == ".msh":
                build_mesh(g or CaseGeometry.from_gears(), h, a.out, order=a.order)
            else:
                make_default_mesh(a.out, h, a.order, geometry=g)
            print(f"wrote {a.out} in {time.perf_counter() - t:.1f} s")
        else:
            p = reduce_command(a.source, a.out, a.vtk, a.mesh_size, n_isolators=a.n_isolators, k_radial=a.k_radial,
                               c_radial=a.c_radial, cutoff_Hz=a.cutoff, isolator_counts=a.isolator_counts)
            print(f"wrote {p}")
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
