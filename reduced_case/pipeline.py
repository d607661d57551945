"""The reduction pipeline behind ``gearbox reduce``: a source -> mesh -> two-level reduction -> case file.

A source is a geometry TOML (``[geometry]`` table, optional ``mesh_size``), an STL-import TOML
(``[stl]`` table, see :func:`stl_mesh`), a mesh file (``.msh``, ``.inp``, ``.npz``, its groups named by the
convention of :mod:`.mesh_groups`), a mesh TOML (``[mesh]`` table: a mesh file and the map of its own group
names onto the convention) or nothing (the default case); a TOML may also give ``cutoff`` (Hz) and ``isolator_counts``.  The command
line (:mod:`mbs.cli.reduce`) checks the options and calls :func:`reduce_case`.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from gearbox_base.atomic import atomic_output
from gearbox_base.files import parse_toml, read_text_file
from gearbox_base.progress import PlainTasks, on_terminal
from gearbox_base.units import ConfigError, to_si

from .case_file import DEFAULT_MESH, DEFAULT_MESH_SIZE, default_geometry, shells_for_mesh
from .geometry import CaseGeometry
from .gmsh_case import build_mesh, estimate_nodes
from .mesh_check import InvertedElements
from .mesh_groups import mesh_source
from .mesh_io import import_stl, load_npz, read_mesh
from .reduction import expand
from .seats import (ALL_COUNTS, DEFAULT_C_RADIAL_NS_M, DEFAULT_K_RADIAL_N_M, DEFAULT_N_ISOLATORS, Isolators, Layout,
                    check_counts)
from .substructure import DEFAULT_CUTOFF_HZ, TwinLayerCase

#: bars of the reduction phases, in their order, and the progress phases each one shows
PHASES = ("assembly", "factorisation", "eigen solve", "static modes + projection")
PHASE_OF = {"assemble": "assembly", "factorise": "factorisation", "eigen": "eigen solve",
            "attachment_modes": "static modes + projection", "projection": "static modes + projection"}
_TOML_OPTIONS = ("mesh_size", "cutoff", "isolator_counts")


def progress_ui():
    """Bars on a terminal; plain progress lines every few seconds in a log."""
    if not on_terminal():
        return PlainTasks("reduce")
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn   # only on a terminal

    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.fields[info]}"),
                    TimeElapsedColumn(), transient=False)


def _read_toml(path: Path) -> dict:
    return parse_toml(read_text_file(path, "source"), path.name)


def _length(value, field: str) -> float:
    return to_si(value, "length", field)


def stl_mesh(d: dict, base: Path, mesh_size_m: float | None):
    """Mesh of two watertight STL bodies from the ``[stl]`` table of a TOML, and its mesh size [m]::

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
    t = d["stl"]
    if not isinstance(t, dict):
        raise ConfigError("stl: must be a table with inner, outer and groups")
    for k in ("inner", "outer", "groups"):
        if k not in t:
            raise ConfigError(f"stl.{k}: missing (need inner, outer, groups)")
    unknown = set(t) - {"inner", "outer", "groups", "scale", "mesh_size", "tol", "order"}
    if unknown:
        raise ConfigError(f"stl: unknown keys {sorted(unknown)}")
    h = mesh_size_m or (_length(t["mesh_size"], "stl.mesh_size") if "mesh_size" in t else None)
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
    tol = _length(t["tol"], "stl.tol") if "tol" in t else None
    return import_stl(base / t["inner"], base / t["outer"], _stl_groups(t["groups"]), h, order=order, scale=scale,
                      tol=tol), h


def _stl_groups(table: dict) -> dict:
    """Cylinder selectors per group, lengths in m."""
    groups = {}
    for g, sel in table.items():
        out = []
        for s in ([sel] if isinstance(sel, dict) else list(sel)):
            s = dict(s)
            for k in ("radius", "half_length"):
                if k in s:
                    s[k] = _length(s[k], f"stl.groups.{g}.{k}")
            out.append(s)
        groups[g] = out
    return groups


def _isolator_counts(counts, d: dict) -> tuple[int, ...]:
    """Validated isolator counts: the argument, else the TOML's, else all of 3..18; text as '3,6,9'."""
    if counts is None:
        counts = d.get("isolator_counts", ALL_COUNTS)
    if isinstance(counts, str):
        words = counts.replace(",", " ").split()
        try:
            counts = [int(c) if c.lstrip("+-").isdigit() else float(c) for c in words]   # (errors echo "2", not "2.0")
        except ValueError:
            raise ConfigError(f"isolator_counts: integers in 3..18 expected, got {words!r}") from None
    return check_counts(counts)


def _options(source, out: Path, mesh_size_m, cutoff_Hz, isolator_counts, n_isolators, k_radial, c_radial):
    """The checked options, before any meshing: (TOML dict, mesh size [m] or None, cutoff [Hz], counts)."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {str(out)!r} exists and is not a directory")
    if mesh_size_m is not None:
        mesh_size_m = _length(mesh_size_m, "mesh_size")
        if not mesh_size_m > 0:
            raise ConfigError(f"mesh_size: must be > 0 m, got {mesh_size_m!r}")
    d = {}
    if source is not None and Path(source).suffix.lower() == ".toml":
        if not Path(source).exists():
            raise ConfigError(f"{str(source)!r} does not exist")
        d = _read_toml(Path(source))
    if cutoff_Hz is None and "cutoff" in d:
        cutoff_Hz = d["cutoff"]
    cutoff_Hz = DEFAULT_CUTOFF_HZ if cutoff_Hz is None else to_si(cutoff_Hz, "frequency", "cutoff")
    if not cutoff_Hz > 0:
        raise ConfigError(f"cutoff: must be > 0 Hz, got {cutoff_Hz!r}")
    counts = _isolator_counts(isolator_counts, d)
    Isolators.make(n_isolators, k_radial, c_radial)      # bad values fail now, not after the reduction
    if n_isolators not in counts:
        raise ConfigError(f"n_isolators: {n_isolators} is not in isolator_counts {list(counts)}")
    return d, mesh_size_m, cutoff_Hz, counts


def _mesh_geometry(geometry: CaseGeometry, h: float, ui, task, check_memory=None):
    """Tet10 mesh of ``geometry`` at size ``h`` [m]; inverted elements are refused naming sizes to try, and a
    mesh whose estimated nodes (:func:`~.gmsh_case.estimate_nodes`) ``check_memory`` refuses before meshing."""
    def before(volume):
        if check_memory is not None:
            check_memory(int(estimate_nodes(geometry, h, volume)), mesh_size=h)

    with tempfile.TemporaryDirectory() as td:
        msh = build_mesh(geometry, h, Path(td) / "case.msh", progress=lambda s: ui.update(task, info=s),
                         before_meshing=before)
        try:
            return read_mesh(msh)
        except InvertedElements as e:
            raise ConfigError(f"mesh_size (--mesh-size): {h:g} m gives {e.count} inverted Tet10 elements of {e.total} "
                              f"(non-positive Jacobian even with straight edges); try a size a few per "
                              f"cent away, e.g. {0.95 * h:.3g} or {1.05 * h:.3g} m") from None


def _geometry_source(source, d: dict, mesh_size_m, ui, task, check_memory=None):
    """Mesh, layout and provenance of a geometry TOML or (``source`` None) the default case."""
    if source is None:
        geometry = default_geometry()
    else:
        geometry = CaseGeometry.from_toml_dict(d.get("geometry", {k: v for k, v in d.items() if k not in _TOML_OPTIONS}))
        mesh_size_m = mesh_size_m or (_length(d["mesh_size"], "mesh_size") if "mesh_size" in d else None)
    if source is None and mesh_size_m is None and DEFAULT_MESH.exists():
        mesh = load_npz(DEFAULT_MESH)
        ui.update(task, completed=1, info=f"committed {DEFAULT_MESH.name}: {mesh.n_nodes} nodes")
    else:
        h = mesh_size_m or DEFAULT_MESH_SIZE
        mesh = _mesh_geometry(geometry, h, ui, task, check_memory)
        ui.update(task, completed=1, info=f"h = {h * 1000:.0f} mm: {mesh.n_nodes} nodes")
    return mesh, Layout.from_geometry(geometry), dict(geometry=geometry.to_dict())


def _mesh_and_layout(source, d: dict, mesh_size_m, ui, check_memory=None):
    """The mesh of the source, its layout (masters, seat rows) and provenance, on a 'meshing' bar."""
    task = ui.add_task("meshing", total=1, info="")
    if "stl" in d:
        mesh, h = stl_mesh(d, Path(source).parent, mesh_size_m or (_length(d["mesh_size"], "mesh_size")
                                                                   if "mesh_size" in d else None))
        ui.update(task, completed=1, info=f"{Path(source).name} (STL): h = {h * 1000:.0f} mm, {mesh.n_nodes} nodes")
        return mesh, Layout.infer(mesh), dict(source=Path(source).name)
    if "mesh" in d or (source is not None and Path(source).suffix.lower() != ".toml"):
        src = mesh_source(source)              # a mesh file with the convention's names, or a mesh TOML mapping them
        mesh = src.load()
        ui.update(task, completed=1, info=f"{src.path.name}: {mesh.n_nodes} nodes")
        return mesh, src.layout(mesh), src.provenance()
    return _geometry_source(source, d, mesh_size_m, ui, task, check_memory)


class _PhaseBars:
    """The reduction's progress callback ``(phase, info)`` shown on one bar per phase (two shells each)."""

    def __init__(self, ui):
        self.ui = ui
        self.tasks = {ph: ui.add_task(ph, total=2, info="") for ph in PHASES}
        self.body_of = {}          # phase -> shell it is working on

    def __call__(self, ph: str, info: dict) -> None:
        ui, tasks = self.ui, self.tasks
        if ph == "factorised":      # the factor's size and where it lives, on the factorisation bar
            ui.update(tasks["factorisation"], info=f"{info.get('body', '')} factor {info['factor_GB']:.1f} GB"
                                                   f" {info.get('precision', '')}"
                                                   + (" (out of core)" if info.get("out_of_core") else ""))
            return
        if ph == "eigen_iteration":     # Krylov basis size, modes below the cutoff, last change
            ui.update(tasks["eigen solve"], info=f"{info.get('body', '')} basis {info['basis']}, "
                                                 f"{info['n_wanted']} modes, change {info['change']:.0e}")
            return
        name = PHASE_OF.get(ph)
        if name is None:
            return
        body = info.get("body", "")
        prev = self.body_of.get(name)
        if prev is not None and prev != body:
            ui.advance(tasks[name], 1)
        self.body_of[name] = body
        ui.update(tasks[name], info=f"{body} " + ", ".join(f"{k}={v:.0f}" if isinstance(v, float) else f"{k}={v}"
                                                            for k, v in info.items() if k != "body"))
        for p in PHASES[:PHASES.index(name)]:     # an earlier phase of this body is done
            if self.body_of.get(p) == body:
                ui.update(tasks[p], completed=min(2, ui.tasks[tasks[p]].completed + 1))
                self.body_of[p] = None

    def finish(self) -> None:
        for t in self.tasks.values():
            self.ui.update(t, completed=2)


def reduce_case(source: Path | None, out: Path, vtk: bool = False, mesh_size_m: float | str | None = None,
                n_isolators: int = DEFAULT_N_ISOLATORS, k_radial=DEFAULT_K_RADIAL_N_M, c_radial=DEFAULT_C_RADIAL_NS_M,
                cutoff_Hz: float | str | None = None, isolator_counts=None, check_memory=None) -> Path:
    """Geometry TOML, STL-import TOML, mesh file or nothing (default case) -> reduced-case ``.npz``.

    Parameters
    ----------
    source : Path or None
        The source (module docstring); None: the default case (the committed mesh unless ``mesh_size_m``).
    out : Path
        Folder for ``case-<hash16>.npz`` (a :class:`~reduced_case.superelement.CaseSuperelement`
        with the foundation-force rows) and, with ``vtk``, ``modes.vtu`` (mode shapes of the
        coupled case, for ParaView; the shells are then reduced once with their bases).
    mesh_size_m : float or str, m, optional
        Tet10 mesh size of a geometry (or STL) source.
    n_isolators, k_radial, c_radial : int; float or str, N/m; float or str, N*s/m
        The isolators of the written superelement; ``n_isolators`` must be one of the isolator counts.
    cutoff_Hz : float or str, Hz, optional
        Superelement cutoff (or ``cutoff`` in the TOML), default 2917 Hz.
    isolator_counts : sequence of int or str, optional
        The isolator counts the shells get candidate seats for (or ``isolator_counts`` in the TOML;
        default all of 3..18: 102 seats per row; e.g. [3, 6, 9, 12, 15, 18]: 36).
    check_memory : callable(n_nodes, mesh_size=None), optional
        Called with the estimated node count of a geometry before it is meshed (with its ``mesh_size``) and
        with the mesh's node count before the reduction; raises to refuse either.

    Returns
    -------
    Path
        The case file written.  Progress bars on meshing, assembly, factorisation and eigen solve;
        atomic writes: no partial files on error.
    """
    out = Path(out)
    d, mesh_size_m, cutoff_Hz, counts = _options(source, out, mesh_size_m, cutoff_Hz, isolator_counts, n_isolators,
                                                 k_radial, c_radial)
    with progress_ui() as ui:
        mesh, layout, prov = _mesh_and_layout(source, d, mesh_size_m, ui, check_memory)
        layout = layout.with_counts(counts)
        if check_memory is not None:
            check_memory(mesh.n_nodes)
        bars = _PhaseBars(ui)
        case = shells_for_mesh(mesh, layout, cutoff_Hz=cutoff_Hz, progress=bars, provenance=prov, use_cache=True,
                               keep_basis=vtk)
        bars.finish()
    se = case.with_isolators(n_isolators, k_radial, c_radial)
    out.mkdir(parents=True, exist_ok=True)
    path = se.save(out / f"case-{se.content_hash[:16]}.npz")
    if vtk:
        write_mode_vtu(mesh, layout, out / "modes.vtu", n_isolators, k_radial, c_radial, case=case)
    return path


def write_mode_vtu(mesh, layout, path: Path, n_isolators=DEFAULT_N_ISOLATORS, k_radial=DEFAULT_K_RADIAL_N_M,
                   c_radial=DEFAULT_C_RADIAL_NS_M, n_modes: int = 12, case=None) -> Path:
    """Mode shapes of the coupled case (level-2 system, masters free, feet fixed) as point data
    ``mode_NN_<f>Hz`` (3-vectors, scaled to a largest component of 1).  ``case``: shells reduced
    with ``keep_basis`` (reduced here if not given)."""
    import meshio                    # deferred on purpose: only for --vtk
    import scipy.linalg as sla

    if case is None or case.inner.basis is None or case.outer.basis is None:
        case = TwinLayerCase.from_mesh(mesh, layout, keep_basis=True)
    iso = Isolators.make(n_isolators, k_radial, c_radial)
    M2, K2, _ = case.coupled_matrices(iso)
    w2, Q = sla.eigh(K2, M2, subset_by_index=(0, min(n_modes, K2.shape[0]) - 1))
    idx = case.layout.seat_index(iso.n)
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
    point_data = {}
    for j in range(len(w2)):
        f = np.sqrt(abs(w2[j])) / (2 * np.pi)
        point_data[f"mode_{j + 1:02d}_{f:.1f}Hz"] = nodes_all[:, :, j] / np.abs(nodes_all[:, :, j]).max()
    cells = [("tetra10" if v.shape[1] == 10 else "tetra", v) for v in mesh.volumes.values()]
    with atomic_output(path, ".tmp.vtu") as tmp:
        meshio.write(tmp, meshio.Mesh(mesh.nodes, cells, point_data=point_data), file_format="vtu")
    return path
