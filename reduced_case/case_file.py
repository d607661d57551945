"""Default case, content-hash cache of the reduced shells, reduced-case files.

Cache key = SHA-256 of (mesh content hash, layout, cutoffs, material, code version); the
level-1 shells live in ``$MARINE_GEARBOX_CACHE`` (default ``~/.cache/marine-gearbox``) as
``shells-<hash16>.npz``.  Nothing is recomputed while the key is unchanged; a changed mesh,
geometry or parameter gives a new key.

The default case is installed with the package (``reduced_case/data/``): the coarse mesh and its
shells under the same key, so a first run on a fresh machine needs no reduction.  A change of the
key (mesh, layout, cutoff, ``CODE_VERSION``) makes the installed shells unused until they are
written again with :func:`package_default_shells` (a test says so).
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from gearbox_base.atomic import atomic_output
from gearbox_base.units import ConfigError

from . import fe
from .geometry import CaseGeometry
from .gmsh_case import build_mesh
from .level1 import DEFAULT_CUTOFF_HZ, LEVEL1_FACTOR
from .mesh_io import FEMesh, load_npz, read_mesh
from .seats import DEFAULT_C_RADIAL_NS_M, DEFAULT_K_RADIAL_N_M, DEFAULT_N_ISOLATORS, Layout
from .substructure import TwinLayerCase
from .superelement import CaseSuperelement

CODE_VERSION = "reduced_case-4"  # 4: margin-band modes converged to the superelement cutoff only; 3: foundation-force rows
DEFAULT_MESH_SIZE = 0.08  # m, coarse committed default (Tet10)
PACKAGE_DATA = Path(__file__).resolve().parent / "data"

_memo: dict[str, TwinLayerCase] = {}


def cache_dir(path=None) -> Path:
    """``path``, else ``$MARINE_GEARBOX_CACHE``, else ~/.cache/marine-gearbox (created; a file there is a
    one-line error naming the variable)."""
    from .environment import cache_path
    return cache_path(path)


def shells_key(mesh: FEMesh, layout: Layout, cutoff_Hz: float, level1_factor: float, material=fe.STEEL) -> str:
    d = dict(mesh=mesh.content_hash(), layout=layout.to_dict(), cutoff=cutoff_Hz, l1=level1_factor,
             material=[material.E, material.nu, material.rho], code=CODE_VERSION)
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def default_geometry() -> CaseGeometry:
    return CaseGeometry.from_gears()


def make_default_mesh(path: Path, mesh_size: float = DEFAULT_MESH_SIZE, order: int = 2,
                      geometry: CaseGeometry | None = None, progress=None) -> Path:
    """(Re)generate the default mesh as compact ``.npz`` (also usable for any size, ``mesh_size`` in m)."""
    g = geometry or default_geometry()
    with tempfile.TemporaryDirectory() as td:
        msh = build_mesh(g, mesh_size, Path(td) / "case.msh", order=order, progress=progress)
        mesh = read_mesh(msh)
    return mesh.save_npz(path)


def shells_for_mesh(mesh: FEMesh, layout: Layout, cutoff_Hz: float = DEFAULT_CUTOFF_HZ, level1_factor: float = LEVEL1_FACTOR,
                    cache: str | os.PathLike | None = None, progress=None, use_cache: bool = True,
                    provenance: dict | None = None, keep_basis: bool = False) -> TwinLayerCase:
    """Level-1 shells of ``mesh`` (memoised in-process and cached on disk by content hash).
    An interrupted reduction resumes after its last finished shell (``shells-<hash>.partial.<shell>.npz``).

    ``keep_basis`` (for mode-shape output): always reduce, and return the shells with their
    interior displacement bases (not cached: hundreds of MB at the default size); the cache and
    the memo still receive the shells without them."""
    key = shells_key(mesh, layout, cutoff_Hz, level1_factor)
    if key in _memo and not keep_basis:
        return _memo[key]
    f = cache_dir(cache) / f"shells-{key[:16]}.npz"
    if use_cache and not keep_basis:
        for g in (f, PACKAGE_DATA / f.name):     # the user's cache, then the shells installed with the package
            if not g.exists():
                continue
            try:
                case = TwinLayerCase.load(g)
                if case.content_hash == key and None not in (case.inner.mass_kg, case.outer.mass_kg):
                    _memo[key] = case
                    return case
            except Exception:
                pass  # unreadable cache entry: recompute and overwrite
    ckpt = str(f.with_suffix("")) + ".partial" if use_cache else None    # per-shell resume points
    case = TwinLayerCase.from_mesh(mesh, layout, cutoff_Hz, level1_factor, progress=progress, content_hash=key,
                                   provenance=provenance, keep_basis=keep_basis, checkpoint=ckpt)
    if use_cache:
        case.save(f)
        for b in ("inner", "outer"):
            Path(f"{ckpt}.{b}.npz").unlink(missing_ok=True)
    _memo[key] = case.without_bases() if keep_basis else case
    return case


def mesh_name(g: CaseGeometry) -> str:
    """File name of the default-size mesh of geometry ``g``, by the geometry's content."""
    key = hashlib.sha256(json.dumps(dict(g=g.to_dict(), size=DEFAULT_MESH_SIZE, code=CODE_VERSION),
                                    sort_keys=True).encode()).hexdigest()[:16]
    return f"twin_layer-{key}.npz"


def mesh_path_for(g: CaseGeometry, cache: str | os.PathLike | None = None) -> Path:
    """Where the mesh of geometry ``g`` lives: installed with the package (the default gearbox's), else
    in the cache; so any gearbox meshes once."""
    packaged = PACKAGE_DATA / mesh_name(g)
    return packaged if packaged.exists() else cache_dir(cache) / mesh_name(g)


DEFAULT_MESH = PACKAGE_DATA / mesh_name(default_geometry())


def geometry_shells(g: CaseGeometry | None = None, cache: str | os.PathLike | None = None,
                    progress=None) -> TwinLayerCase:
    """Level-1 shells of geometry ``g`` (default: :func:`default_geometry`, the paper's gearbox), meshed at
    the default size and reduced once, both cached by content (the default's are installed)."""
    g = g or default_geometry()
    mesh_path = mesh_path_for(g, cache)
    if not mesh_path.exists():
        make_default_mesh(mesh_path, geometry=g, progress=progress)
    prov = dict(source=mesh_path.name, geometry=g.to_dict(), mesh_size_m=DEFAULT_MESH_SIZE)
    return shells_for_mesh(load_npz(mesh_path), Layout.from_geometry(g), cache=cache, progress=progress, provenance=prov)


def default_shells(cache: str | os.PathLike | None = None, progress=None) -> TwinLayerCase:
    """Level-1 shells of the default geometry (installed with the package)."""
    return geometry_shells(default_geometry(), cache=cache, progress=progress)


def default_case(n_isolators: int = DEFAULT_N_ISOLATORS, k_radial_N_m=DEFAULT_K_RADIAL_N_M,
                 c_radial_Ns_m=DEFAULT_C_RADIAL_NS_M, k_tangential_N_m=None,
                 k_axial_N_m=None, c_tangential_Ns_m=None, c_axial_Ns_m=None, cutoff_Hz: float | None = None,
                 reduction: str = "craig-bampton", cache: str | os.PathLike | None = None,
                 seat_layout: str = "even") -> CaseSuperelement:
    """Superelement of the default twin-layer case with the given isolators.

    Stiffness/damping accept numbers (SI) or unit strings ("7.3e6 N/m", "73 N/um").
    ``None`` tangential/axial values equal the radial ones.  ``seat_layout``: the seat pattern
    (``seats.SEAT_PATTERNS``).  First call on a fresh clone reduces the committed coarse
    mesh (~1 min) and caches it; later calls take < 0.1 s.
    """
    return default_shells(cache=cache).with_isolators(n_isolators, k_radial_N_m, c_radial_Ns_m, k_tangential_N_m,
                                                      k_axial_N_m, c_tangential_Ns_m, c_axial_Ns_m, cutoff_Hz, reduction,
                                                      seat_layout=seat_layout)


def load_superelement(path) -> CaseSuperelement:
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"case file: {str(path)!r} does not exist")
    return CaseSuperelement.load(path)


def package_default_shells() -> Path:
    """Write the default case's mesh and shells into the package data (``reduced_case/data/``: the mesh
    ``twin_layer-<geometry key>.npz``, the shells ``shells-<key16>.npz``, compressed), removing older ones;
    run after a change of a key (see the module docstring)."""
    g = default_geometry()
    mesh = mesh_path_for(g)
    if mesh.parent != PACKAGE_DATA:
        target_mesh = PACKAGE_DATA / mesh.name
        make_default_mesh(target_mesh, geometry=g)
        for old in PACKAGE_DATA.glob("twin_layer*.npz"):
            if old != target_mesh:
                old.unlink()
    case = default_shells()
    target = PACKAGE_DATA / f"shells-{case.content_hash[:16]}.npz"
    tmp_plain = cache_dir() / f"shells-{case.content_hash[:16]}.npz"
    if not tmp_plain.exists():
        case.save(tmp_plain)
    with np.load(tmp_plain, allow_pickle=False) as d:
        arrays = {k: d[k] for k in d.files}
    with atomic_output(target, ".tmp.npz") as tmp:
        np.savez_compressed(tmp, **arrays)
    for old in PACKAGE_DATA.glob("shells-*.npz"):
        if old != target:
            old.unlink()
    return target

