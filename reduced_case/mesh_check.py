"""Checks of user mesh files before anything is computed on them (used by :mod:`.mesh_io`).

meshio reports a bad file in many ways (its own ReadError, IndexError on an empty file, even
``sys.exit`` after printing to stdout); here each becomes one ConfigError naming the file and
the problem.  Nothing in this module imports :mod:`.mesh_io`.  meshio is imported where a file is
read, on purpose: it is slow to import and most runs only load the committed ``.npz``.
"""
from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import numpy as np

from gearbox_base.files import existing_file
from gearbox_base.units import ConfigError

from . import fe

TET_TYPES = {"tetra": 4, "tetra10": 10}
_ELEMENT = re.compile(r"^\s*\*\s*element\s*,(?P<params>.*)$", re.IGNORECASE)


def check_mesh_path(path: Path, allowed: tuple[str, ...]) -> Path:
    return existing_file(path, "mesh", f"a mesh file ({', '.join(allowed)})")


def scan_inp(path: Path) -> None:
    """Element types of an Abaqus file, checked against those meshio reads (one line names the first
    unknown type and its line)."""
    from meshio.abaqus._abaqus import abaqus_to_meshio_type
    try:
        text = path.read_bytes().decode("utf-8", errors="replace")
    except OSError as e:
        raise ConfigError(f"mesh: cannot read {path.name} ({e.strerror})") from None
    if "*node" not in text.lower():
        raise ConfigError(f"mesh: {path.name} has no *NODE block; is it an Abaqus input file?")
    for no, line in enumerate(text.splitlines(), 1):
        m = _ELEMENT.match(line)
        if not m:
            continue
        params = dict(p.split("=", 1) if "=" in p else (p, "") for p in (s.strip() for s in m["params"].split(",")) if p)
        etype = {k.strip().upper(): v.strip() for k, v in params.items()}.get("TYPE", "")
        if etype.upper() not in abaqus_to_meshio_type:
            raise ConfigError(f"mesh: {path.name} line {no}: element type {etype!r} is unknown; the reduction takes "
                              "tetrahedra C3D4/C3D10 (surfaces as node sets or triangles S3/STRI65)")


def meshio_read(path: Path, file_format: str):
    """meshio's reader of ``file_format`` with its prints and exits turned into a ConfigError."""
    import meshio
    sink = io.StringIO()
    try:
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            return meshio.read(path, file_format=file_format)
    except (Exception, SystemExit) as e:  # noqa: BLE001  (meshio raises many kinds, and exits)
        msg = "" if isinstance(e, SystemExit) else (str(e).strip().splitlines() or [""])[0]
        if isinstance(e, KeyError):
            msg = f"it refers to node or set {e.args[0]!s} that it does not define"
        printed = sink.getvalue().strip().splitlines()
        why = msg or (printed[0] if printed else type(e).__name__)
        raise ConfigError(f"mesh: cannot read {path.name} as {file_format} ({why}); is it complete?") from None


def check_arrays(nodes: np.ndarray, volumes: dict, source: str) -> None:
    """Nodes (N, 3) finite; every volume a (E, 4|10) integer array indexing them."""
    if nodes.ndim != 2 or nodes.shape[0] == 0 or nodes.shape[1] != 3:
        raise ConfigError(f"mesh: {source} has no nodes (or not 3 coordinates per node: shape {nodes.shape})")
    if not np.isfinite(nodes).all():
        raise ConfigError(f"mesh: {source} has NaN or infinite node coordinates")
    for k, el in volumes.items():
        if el.ndim != 2 or el.shape[1] not in (4, 10) or el.shape[0] == 0:
            raise ConfigError(f"mesh: {source} volume {k!r} is not a list of Tet4/Tet10 elements (shape {el.shape})")
        if el.min() < 0 or el.max() >= len(nodes):
            raise ConfigError(f"mesh: {source} volume {k!r} refers to node {int(el.max())} of {len(nodes)}; "
                              "the file is truncated or inconsistent")


class InvertedElements(ConfigError):
    """Elements whose Jacobian stays non-positive after their mid-edge nodes are straightened."""

    def __init__(self, source: str, count: int, total: int, why: str = "non-positive Jacobian, also with straight edges"):
        self.source, self.count, self.total = source, count, total
        super().__init__(f"mesh: {source} has {count} inverted or degenerate elements of {total} ({why}); remesh it "
                         "finer or with another size")


def count_inverted(nodes: np.ndarray, elems: np.ndarray) -> int:
    """Elements with a non-positive Jacobian at a quadrature point of the stiffness rule (what the assembly
    refuses)."""
    nn = elems.shape[1]
    bad = np.zeros(len(elems), bool)
    for deg in ((2,) if nn == 10 else (1,)):
        xi, _ = fe.quadrature(deg)
        _, dN = fe.shape_functions(nn, xi)
        for s in range(0, len(elems), 50000):
            detJ = fe._det3(fe._jacobian(nodes[elems[s:s + 50000]], dN))
            bad[s:s + 50000] |= (detJ <= 0).any(axis=1)
    return int(bad.sum())
