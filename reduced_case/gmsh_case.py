"""The twin-layer case of a :class:`~reduced_case.geometry.CaseGeometry` built and meshed with gmsh
(OpenCASCADE kernel, headless): :func:`build_mesh` writes a Tet10 ``.msh`` with the named groups.

gmsh is imported inside the functions on purpose: it is heavy, and only meshing needs it.
"""
from __future__ import annotations

import contextlib
import math
from pathlib import Path

import numpy as np

from gearbox_base.atomic import atomic_output
from gearbox_base.units import ConfigError

from .geometry import CaseGeometry


@contextlib.contextmanager
def gmsh_model(name: str):
    """A quiet gmsh model ``name``: initialises gmsh if needed, removes the model (and finalises
    gmsh if it started it) afterwards, whatever happens inside."""
    import gmsh

    started = not gmsh.isInitialized()
    if started:
        gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        yield gmsh
    finally:
        gmsh.model.remove()
        if started:
            gmsh.finalize()




def _occ_inner(occ, g: CaseGeometry):
    L, w, R = g.inner_length, g.wall, g.inner_radius
    Ro = R + w
    tube = occ.addCylinder(0, 0, 0, L, 0, 0, Ro)
    hole = occ.addCylinder(w, 0, 0, L - 2 * w, 0, 0, R)
    body = occ.cut([(3, tube)], [(3, hole)])[0]
    # bosses
    b1 = occ.addCylinder(-g.boss_height, 0, 0, g.boss_height + w / 2, 0, 0, g.boss_radius)
    b2 = occ.addCylinder(L - w / 2, 0, 0, g.boss_height + w / 2, 0, 0, g.boss_radius)
    # web with pin bores and central opening
    x0 = g.web_x - g.web_thickness / 2
    web = occ.addCylinder(x0, 0, 0, g.web_thickness, 0, 0, R + w / 2)
    body = occ.fuse(body, [(3, b1), (3, b2), (3, web)])[0]
    tools = [(3, occ.addCylinder(-g.boss_height - 0.01, 0, 0, L + 2 * g.boss_height + 0.02, 0, 0, g.journal_bore_diameter / 2))]
    # the journal-bore cylinder also removes the web centre; cut the web opening explicitly
    tools.append((3, occ.addCylinder(x0 - 0.001, 0, 0, g.web_thickness + 0.002, 0, 0, g.web_hole_radius)))
    for psi in g.pin_angles():
        y, z = g.pin_radius * math.sin(psi), g.pin_radius * math.cos(psi)
        tools.append((3, occ.addCylinder(x0 - 0.001, y, z, g.web_thickness + 0.002, 0, 0, g.pin_bore_diameter / 2)))
    body = occ.cut(body, tools)[0]
    return body


def _occ_outer(occ, g: CaseGeometry):
    x0, x1 = g.outer_x_range
    Ri, Ro, w = g.outer_tube_inner_radius, g.outer_tube_outer_radius, g.wall
    tube = occ.addCylinder(x0, 0, 0, x1 - x0, 0, 0, Ro)
    parts = []
    yb = -g.base_depth
    base = occ.addBox(x0, yb, -g.base_half_width, x1 - x0, g.base_thickness, 2 * g.base_half_width)
    parts.append((3, base))
    for zs in (-1, 1):
        zc = zs * g.web_z
        parts.append((3, occ.addBox(x0, yb + g.base_thickness / 2, zc - w / 2, x1 - x0, g.base_depth - Ri * 0.5, w)))
    # feet
    for xf in _foot_x(g):
        for zs in (-1, 1):
            z0 = g.base_half_width - 0.01 if zs > 0 else -g.base_half_width - g.foot_overhang + 0.01
            parts.append((3, occ.addBox(xf, yb, z0, g.foot_length, g.base_thickness, g.foot_overhang)))
    body = occ.fuse([(3, tube)], parts)[0]
    holes = [(3, occ.addCylinder(x0 + w, 0, 0, x1 - x0 - 2 * w, 0, 0, Ri))]
    holes.append((3, occ.addCylinder(x0 - 0.01, 0, 0, x1 - x0 + 0.02, 0, 0, g.outer_opening_radius)))
    for xc, zc in bolt_positions(g):
        holes.append((3, occ.addCylinder(xc, yb - 0.01, zc, 0, g.base_thickness + 0.02, 0, g.bolt_hole_diameter / 2)))
    body = occ.cut(body, holes)[0]
    return body


def _foot_x(g: CaseGeometry) -> np.ndarray:
    x0, x1 = g.outer_x_range
    return np.linspace(x0, x1 - g.foot_length, g.feet_per_side)


def bolt_positions(g: CaseGeometry) -> list[tuple[float, float]]:
    out = []
    for xf in _foot_x(g):
        for zs in (-1, 1):
            out.append((xf + g.foot_length / 2, zs * (g.base_half_width + g.foot_overhang / 2)))
    return out


def _classify_surfaces(g: CaseGeometry, inner_vol: int, outer_vol: int) -> dict[str, list[int]]:
    import gmsh

    groups: dict[str, list[int]] = {"seat_inner": [], "seat_outer": [], "bolt_holes": []}
    bores = g.bore_axes()
    for name in bores:
        groups[f"bore_{name}"] = []
    tol = 1e-4

    def is_cyl(tag, axis_pt, axis_dir, radius, xr=None):
        # sample the surface: every sampled point at distance `radius` from the axis
        lo, hi = gmsh.model.getParametrizationBounds(2, tag)
        uv = np.array([[lo[0] + (hi[0] - lo[0]) * a, lo[1] + (hi[1] - lo[1]) * b] for a in (0.1, 0.5, 0.9) for b in (0.2, 0.5, 0.8)])
        p = np.array(gmsh.model.getValue(2, tag, uv.ravel())).reshape(-1, 3)
        d = p - axis_pt
        d = d - np.outer(d @ axis_dir, axis_dir)
        r = np.linalg.norm(d, axis=1)
        ok = np.all(np.abs(r - radius) < tol)
        if ok and xr is not None:
            ok = np.all((p[:, 0] > xr[0] - tol) & (p[:, 0] < xr[1] + tol))
        return ok

    ex = np.array([1.0, 0, 0])
    for _, s in gmsh.model.getBoundary([(3, inner_vol)], oriented=False, combined=False):
        if is_cyl(s, np.zeros(3), ex, g.inner_outer_radius):
            groups["seat_inner"].append(s)
            continue
        for name, (c, r, hl) in bores.items():
            if is_cyl(s, c, ex, r, (c[0] - hl, c[0] + hl)):
                groups[f"bore_{name}"].append(s)
                break
    ey = np.array([0, 1.0, 0])
    for _, s in gmsh.model.getBoundary([(3, outer_vol)], oriented=False, combined=False):
        if is_cyl(s, np.zeros(3), ex, g.outer_tube_inner_radius):
            groups["seat_outer"].append(s)
            continue
        for xc, zc in bolt_positions(g):
            if is_cyl(s, np.array([xc, 0, zc]), ey, g.bolt_hole_diameter / 2):
                groups["bolt_holes"].append(s)
                break
    for k, v in groups.items():
        if not v:
            raise RuntimeError(f"geometry: surface group {k!r} not found after the boolean operations")
    return groups


# Tet10 nodes per m³ of solid: n ≈ NODES_PER_VOLUME · V / (h² · min(h, wall)) -- elements of size h, but no
# thicker than a wall.  9.5 is the value at h = 15 mm (853k nodes, V = 0.302 m³, walls 30 mm) and below the 21
# of the coarse 80 mm mesh, so the estimate is a lower bound: a refusal by it is never a mesh that would fit.
NODES_PER_VOLUME = 9.5


def estimate_nodes(g: CaseGeometry, mesh_size: float, volume_m3: float) -> float:
    """Tet10 nodes of ``g`` meshed at ``mesh_size`` [m] (solid volume ``volume_m3``), a lower bound."""
    return NODES_PER_VOLUME * volume_m3 / (mesh_size ** 2 * min(mesh_size, g.wall))


def build_mesh(g: CaseGeometry, mesh_size: float, path: str | Path, order: int = 2,
               threads: int = 1, progress=None, before_meshing=None) -> Path:
    """Build the OCC model, mesh it (Tet10 if ``order == 2``) and write a gmsh ``.msh``.

    ``before_meshing(volume_m3)``: called with the solid volume of both shells once the CAD model is built,
    before any meshing; it may raise to refuse a mesh that would not fit (:func:`estimate_nodes`).

    ``threads``: gmsh's threads.  One (default) makes the mesh reproducible -- the same geometry
    and size give the same nodes and elements, so the same content hash and cache key (HXT with
    two threads differs by ~0.1 % of the nodes from run to run).

    Physical groups: volumes ``inner``, ``outer``; surfaces ``bore_in``, ``bore_out``,
    ``bore_m1``.., ``seat_inner``, ``seat_outer``, ``bolt_holes``.  Written atomically.
    """
    import gmsh

    if not (mesh_size > 0):
        raise ConfigError(f"mesh_size: must be > 0 m, got {mesh_size!r}")
    if mesh_size > g.wall * 4:
        raise ConfigError(f"mesh_size: {mesh_size} m is coarser than 4 wall thicknesses ({4 * g.wall} m); allowed (0, {4 * g.wall}]")
    if order not in (1, 2):
        raise ConfigError(f"mesh order: must be 1 (Tet4) or 2 (Tet10), got {order}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with gmsh_model("twin_layer_case"):
        occ = gmsh.model.occ
        inner = _occ_inner(occ, g)
        outer = _occ_outer(occ, g)
        occ.synchronize()
        if len(inner) != 1 or len(outer) != 1:
            raise RuntimeError(f"geometry: boolean operations gave {len(inner)} inner and {len(outer)} outer volumes")
        iv, ov = inner[0][1], outer[0][1]
        if before_meshing is not None:
            before_meshing(occ.getMass(3, iv) + occ.getMass(3, ov))
        groups = _classify_surfaces(g, iv, ov)
        gmsh.model.addPhysicalGroup(3, [iv], name="inner")
        gmsh.model.addPhysicalGroup(3, [ov], name="outer")
        for k, v in groups.items():
            gmsh.model.addPhysicalGroup(2, v, name=k)
        gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", mesh_size / 4)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 12)
        gmsh.option.setNumber("Mesh.Algorithm3D", 10)  # HXT
        gmsh.option.setNumber("General.NumThreads", threads)
        gmsh.option.setNumber("Mesh.ElementOrder", order)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
        gmsh.option.setNumber("Mesh.Binary", 1)
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        if progress:
            progress("mesh 2D")
        gmsh.model.mesh.generate(2)
        if progress:
            progress("mesh 3D")
        gmsh.model.mesh.generate(3)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        with atomic_output(path, ".tmp.msh") as tmp:
            gmsh.write(tmp)
    return path
