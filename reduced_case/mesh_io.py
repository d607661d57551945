"""Meshes with named groups: read/write, split into bodies, external import.

A :class:`FEMesh` holds node coordinates (m), one tetrahedron array per named volume
(Tet4 or Tet10, VTK/meshio node order) and one triangle array per named surface group.

Group names the reduction needs (the "twin-layer convention"):

* volumes ``inner`` and ``outer``;
* surfaces ``bore_in``, ``bore_out``, ``bore_m1`` .. ``bore_m5`` (on ``inner``),
  ``bolt_holes`` (on ``outer``, fixed), ``seat_inner`` (outer face of ``inner``) and
  ``seat_outer`` (inner face of ``outer``) -- the surfaces the isolator seats lie on.

Sources: gmsh ``.msh`` (physical groups by name), Abaqus ``.inp`` (element sets for the
volumes, node or element sets for surfaces, via meshio), a compact ``.npz`` (the committed
default) and STL surfaces (one watertight STL per body, volume-meshed by gmsh; surface
groups then come from the geometric selection rule :func:`select_cylinder_faces`).  meshio,
trimesh and gmsh are imported where they are used, on purpose: they are slow to import and most
runs only load the committed ``.npz``.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gearbox_base.atomic import atomic_output
from gearbox_base.files import existing_file
from gearbox_base.units import ConfigError

from . import fe
from .gmsh_case import gmsh_model
from .mesh_check import InvertedElements, check_arrays, check_mesh_path, count_inverted, meshio_read, scan_inp
from .npz import read_npz

REQUIRED_VOLUMES = ("inner", "outer")


@dataclass
class FEMesh:
    """A finite-element mesh with named groups: nodes (n, 3) [m], tetrahedra per volume, triangles
    per surface, explicit node sets (node ids index ``nodes``)."""

    nodes: np.ndarray
    volumes: dict[str, np.ndarray]
    surfaces: dict[str, np.ndarray] = field(default_factory=dict)  # triangles (T3 or T6)
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)  # explicit node sets (e.g. .inp NSET)

    @property
    def order(self) -> int:
        nn = next(iter(self.volumes.values())).shape[1]
        return 2 if nn == 10 else 1

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    def group_nodes(self, name: str) -> np.ndarray:
        if name in self.node_sets:
            return np.unique(self.node_sets[name])
        if name in self.surfaces:
            return np.unique(self.surfaces[name])
        raise ConfigError(f"mesh: missing group {name!r}; the mesh has {sorted(set(self.surfaces) | set(self.node_sets))}")

    def content_hash(self) -> str:
        h = hashlib.sha256()
        h.update(np.ascontiguousarray(self.nodes, np.float64).tobytes())
        for d in (self.volumes, self.surfaces, self.node_sets):
            for k in sorted(d):
                h.update(k.encode())
                h.update(np.ascontiguousarray(d[k], np.int64).tobytes())
        return h.hexdigest()

    def body(self, name: str) -> tuple["FEMesh", np.ndarray]:
        """Sub-mesh of volume ``name`` with compact node numbering, and the old node ids."""
        if name not in self.volumes:
            raise ConfigError(f"mesh: missing volume group {name!r}; the mesh has {sorted(self.volumes)}")
        el = self.volumes[name]
        used = np.unique(el)
        new = -np.ones(self.n_nodes, np.int64)
        new[used] = np.arange(len(used))
        surfs = {}
        for k, f in self.surfaces.items():
            keep = np.all(new[f] >= 0, axis=1)
            if keep.any():
                surfs[k] = new[f[keep]]
        nsets = {}
        for k, s in self.node_sets.items():
            s = new[s]
            if (s >= 0).any():
                nsets[k] = s[s >= 0]
        return FEMesh(self.nodes[used], {name: new[el]}, surfs, nsets), used

    # ------------------------------------------------------------------ compact npz
    def save_npz(self, path: str | os.PathLike) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {"nodes": self.nodes}
        for k, v in self.volumes.items():
            arrays[f"vol:{k}"] = v.astype(np.int32)
        for k, v in self.surfaces.items():
            arrays[f"surf:{k}"] = v.astype(np.int32)
        for k, v in self.node_sets.items():
            arrays[f"nset:{k}"] = v.astype(np.int32)
        _atomic_savez(path, arrays)
        return path


def _atomic_savez(path: Path, arrays: dict) -> None:
    with atomic_output(path, ".tmp.npz") as tmp:
        np.savez_compressed(tmp, **arrays)


def load_npz(path) -> FEMesh:
    """A mesh written by :meth:`FEMesh.save_npz`; a broken or foreign file is a one-line ConfigError."""
    name = Path(path).name
    d = read_npz(path, "mesh", (), "a mesh .npz (arrays nodes, vol:inner, vol:outer, surf:...)")
    if "nodes" not in d:
        hint = ("it is a reduced-case file: give it as [case] file in a gearbox TOML" if "dof_names" in d
                else f"it has {', '.join(list(d)[:6]) or 'no arrays'}")
        raise ConfigError(f"mesh: {name} has no array 'nodes' ({hint})")
    try:
        vols = {k[4:]: d[k].astype(np.int64) for k in d if k.startswith("vol:")}
        surfs = {k[5:]: d[k].astype(np.int64) for k in d if k.startswith("surf:")}
        nsets = {k[5:]: d[k].astype(np.int64) for k in d if k.startswith("nset:")}
        nodes = d["nodes"].astype(float)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"mesh: {name}: an array is not numeric ({e})") from None
    check_arrays(nodes, vols, name)
    for k, el in vols.items():      # a degenerate element (two corners at one place) must not reach the assembly
        n_bad = count_inverted(nodes, el)
        if n_bad:
            raise InvertedElements(f"{name} volume {k!r}", n_bad, len(el), "zero or negative volume: non-positive "
                                   "Jacobian at a quadrature point")
    return FEMesh(nodes, vols, surfs, nsets)


_T10_FACES = np.array([[0, 1, 2, 4, 5, 6], [0, 1, 3, 4, 8, 7], [0, 2, 3, 6, 9, 7], [1, 2, 3, 5, 9, 8]])


def boundary_faces(elems: np.ndarray) -> np.ndarray:
    """Boundary triangles (T6 for Tet10, T3 for Tet4) of a tetrahedral mesh."""
    cols = _T10_FACES if elems.shape[1] == 10 else _T10_FACES[:, :3]
    f = elems[:, cols].reshape(-1, cols.shape[1])
    key = np.sort(f[:, :3], axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return f[cnt[inv.ravel()] == 1]


def surfaces_from_node_sets(mesh: "FEMesh") -> None:
    """Selection rule for meshes that name surfaces by node sets only (Abaqus NSET):
    a group's surface = boundary faces whose nodes all belong to the set."""
    allb = np.vstack([boundary_faces(e) for e in mesh.volumes.values()])
    for k, ids in mesh.node_sets.items():
        if k in mesh.surfaces:
            continue
        inset = np.zeros(mesh.n_nodes, bool)
        inset[ids] = True
        f = allb[np.all(inset[allb], axis=1)]
        if len(f):
            mesh.surfaces[k] = f


# ---------------------------------------------------------------------- meshio-based reading
def _from_meshio(m, source: str) -> FEMesh:
    nodes = np.asarray(m.points, float)
    if nodes.ndim != 2 or len(nodes) == 0:
        raise ConfigError(f"mesh: {source} has no nodes")
    nodes = nodes[:, :3]
    vols: dict[str, list] = {}
    surfs: dict[str, list] = {}
    nsets: dict[str, np.ndarray] = {}
    tet_types = {"tetra": 4, "tetra10": 10}
    tri_types = {"triangle": 3, "triangle6": 6}
    for name, per_block in m.cell_sets.items():
        if name.startswith("gmsh:"):
            continue
        for blk, ids in zip(m.cells, per_block):
            if ids is None or len(ids) == 0:
                continue
            data = blk.data[np.asarray(ids)]
            if blk.type in tet_types:
                vols.setdefault(name, []).append(data)
            elif blk.type in tri_types:
                surfs.setdefault(name, []).append(data)
    for name, ids in (m.point_sets or {}).items():
        nsets[name] = np.asarray(ids, np.int64)
    volumes = {k: np.vstack(v).astype(np.int64) for k, v in vols.items()}
    if not volumes:
        raise ConfigError(f"mesh: {source} has no named tetrahedron groups (need volumes {', '.join(REQUIRED_VOLUMES)})")
    check_arrays(nodes, volumes, source)
    for k in volumes:
        volumes[k] = fe.check_orientation(nodes, volumes[k])
        nodes, n_straightened = fe.straighten_invalid(nodes, volumes[k])
        if n_straightened or volumes[k].shape[1] == 4:   # straight edges usually mend a coarse curved mesh (and a
            # flat Tet4 is not flipped by the orientation check): say so when they do not
            n_bad = count_inverted(nodes, volumes[k])
            if n_bad:
                raise InvertedElements(source, n_bad, len(volumes[k]))
    mesh = FEMesh(nodes, volumes, {k: np.vstack(v).astype(np.int64) for k, v in surfs.items()}, nsets)
    surfaces_from_node_sets(mesh)
    return mesh


def read_mesh(path: str | os.PathLike) -> FEMesh:
    """Read ``.npz`` (own format), ``.msh`` (gmsh) or ``.inp`` (Abaqus) with named groups."""
    path = check_mesh_path(Path(path), (".npz", ".msh", ".inp", ".stl"))
    suf = path.suffix.lower()
    if suf == ".npz":
        return load_npz(path)
    if suf in (".msh", ".inp"):
        if suf == ".inp":
            scan_inp(path)
        return _from_meshio(meshio_read(path, "gmsh" if suf == ".msh" else "abaqus"), path.name)
    if suf == ".stl":
        raise ConfigError("mesh: an STL surface needs import_stl(inner=..., outer=...) (one watertight STL per body)")
    raise ConfigError(f"mesh: unknown file type {suf!r}; allowed .npz, .msh, .inp, .stl")


def write_inp(mesh: FEMesh, path) -> Path:
    """Abaqus ``.inp`` with element sets for volumes and node sets for surfaces (meshio)."""
    import meshio

    cells, csets = [], {}
    for i, (k, el) in enumerate(mesh.volumes.items()):
        cells.append(("tetra10" if el.shape[1] == 10 else "tetra", el))
    for i, k in enumerate(mesh.volumes):
        csets[k] = [np.arange(len(mesh.volumes[k])) if j == i else np.zeros(0, int) for j in range(len(cells))]
    psets = {k: np.unique(v) for k, v in mesh.surfaces.items()}
    psets.update(mesh.node_sets)
    m = meshio.Mesh(mesh.nodes, cells, cell_sets=csets, point_sets=psets)
    meshio.write(path, m, file_format="abaqus")
    return Path(path)


# ---------------------------------------------------------------------- STL import
def select_cylinder_faces(nodes, faces, centre, axis, radius, half_length, tol) -> np.ndarray:
    """Selection rule for surface groups of imported meshes: faces whose nodes all lie at
    ``radius +- tol`` from the axis through ``centre`` along ``axis`` and within
    ``half_length + tol`` of ``centre`` along it."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    d = nodes[faces] - np.asarray(centre, float)
    s = d @ axis
    r = np.linalg.norm(d - s[..., None] * axis, axis=-1)
    ok = np.all((np.abs(r - radius) < tol) & (np.abs(s) < half_length + tol), axis=1)
    return faces[ok]


def check_stl(path) -> "trimesh.Trimesh":
    import trimesh

    path = Path(path)
    existing_file(path, "stl", "an STL file")
    try:
        tm = trimesh.load_mesh(path, force="mesh", process=True)
    except Exception as e:
        raise ConfigError(f"stl: cannot read {path.name}: {e}") from None
    if len(tm.faces) == 0:
        raise ConfigError(f"stl: {path.name} has no triangles")
    if not tm.is_watertight:
        raise ConfigError(f"stl: {path.name} is not watertight ({len(tm.faces)} faces, open edges); close the surface first")
    if not tm.is_winding_consistent:
        raise ConfigError(f"stl: {path.name} has inconsistent triangle orientation")
    if tm.volume <= 0:
        raise ConfigError(f"stl: {path.name} is inside out (negative volume {tm.volume:.3g} m^3); flip the normals")
    return tm


def stl_volume_mesh(path, mesh_size: float, order: int = 2, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Volume-mesh a checked watertight STL with gmsh keeping its triangles.

    Returns nodes, tetrahedra (VTK order) and boundary triangles.  ``scale`` converts the
    file's length unit to m (e.g. 1e-3 for mm).
    """
    import gmsh

    if not (mesh_size > 0):
        raise ConfigError(f"mesh_size: must be > 0 m, got {mesh_size!r}")
    tm = check_stl(path)
    with gmsh_model("stl"):
        with tempfile.TemporaryDirectory() as td:
            p = Path(td) / "s.stl"
            tm2 = tm.copy()
            tm2.apply_scale(scale)
            tm2.export(p)
            gmsh.merge(str(p))
        s = gmsh.model.getEntities(2)
        loop = gmsh.model.geo.addSurfaceLoop([t for _, t in s])
        gmsh.model.geo.addVolume([loop])
        gmsh.model.geo.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
        gmsh.option.setNumber("Mesh.Algorithm3D", 10)
        gmsh.model.mesh.generate(3)
        if order == 2:
            gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)  # keep STL facets flat
            gmsh.model.mesh.setOrder(2)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        nodes = xyz.reshape(-1, 3)
        inv = np.zeros(int(tags.max()) + 1, np.int64)
        inv[tags.astype(np.int64)] = np.arange(len(tags))
        et = 11 if order == 2 else 4
        _, ntags = gmsh.model.mesh.getElementsByType(et)
        tets = inv[ntags.astype(np.int64)].reshape(-1, 10 if order == 2 else 4)
        if order == 2:
            tets = tets[:, [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]]
        tt = 9 if order == 2 else 2
        _, ftags = gmsh.model.mesh.getElementsByType(tt)
        tris = inv[ftags.astype(np.int64)].reshape(-1, 6 if order == 2 else 3)
    if len(tets) == 0:
        raise ConfigError(f"stl: gmsh produced no tetrahedra for {Path(path).name}")
    return nodes, fe.check_orientation(nodes, tets), tris


def import_stl(inner, outer, groups: dict, mesh_size: float, order: int = 2, scale: float = 1.0, tol: float | None = None) -> FEMesh:
    """Two watertight STL bodies -> :class:`FEMesh` with the twin-layer groups.

    ``groups`` maps each surface group name to a cylinder selector
    ``{"centre": (x,y,z), "axis": (ax,ay,az), "radius": r, "half_length": h}`` (m, after
    ``scale``) or to a list of them (their union, e.g. one per bolt hole), applied to that
    body's boundary triangles with :func:`select_cylinder_faces` (tolerance ``tol``, default
    ``mesh_size/10``).  Bore groups and ``seat_inner`` are taken from ``inner``;
    ``bolt_holes`` and ``seat_outer`` from ``outer``.
    """
    tol = mesh_size / 10 if tol is None else tol
    parts = {}
    for name, p in (("inner", inner), ("outer", outer)):
        parts[name] = stl_volume_mesh(p, mesh_size, order, scale)
    n_in = len(parts["inner"][0])
    nodes = np.vstack([parts["inner"][0], parts["outer"][0]])
    vols = {"inner": parts["inner"][1], "outer": parts["outer"][1] + n_in}
    tris = {"inner": parts["inner"][2], "outer": parts["outer"][2] + n_in}
    surfs = {}
    for gname, sels in groups.items():
        body = "outer" if gname in ("bolt_holes", "seat_outer") else "inner"
        found = []
        for sel in ([sels] if isinstance(sels, dict) else list(sels)):
            try:
                found.append(select_cylinder_faces(nodes, tris[body], sel["centre"], sel["axis"], float(sel["radius"]),
                                                   float(sel.get("half_length", np.inf)), tol))
            except KeyError as e:
                raise ConfigError(f"groups.{gname}: missing key {e.args[0]!r} (need centre, axis, radius, half_length)") from None
            except (TypeError, ValueError) as e:
                raise ConfigError(f"groups.{gname}: bad selector {sel!r} ({e})") from None
        f = np.unique(np.vstack(found), axis=0) if found else np.zeros((0, tris[body].shape[1]), np.int64)
        if len(f) == 0:
            raise ConfigError(f"groups.{gname}: the selection rule found no boundary faces on body {body!r}")
        surfs[gname] = f
    return FEMesh(nodes, vols, surfs)

