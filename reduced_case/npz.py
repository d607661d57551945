"""Reading ``.npz`` files that a user may hand over: every way they can be broken is one ConfigError.

Empty, truncated or corrupt archives, pickled (object) arrays, a missing or misshapen array, NaN in
a matrix: the message names the file, the array and what was expected, never a traceback.
"""
from __future__ import annotations

import zipfile
import zlib
from pathlib import Path
from typing import Callable

import numpy as np

from gearbox_base.files import existing_file
from gearbox_base.units import ConfigError


def array_headers(p, field: str, what: str) -> dict[str, tuple[tuple, np.dtype]]:
    """``{name: (shape, dtype)}`` of every array of the archive ``p``, read from the ``.npy`` headers only (a
    few hundred bytes each, however large the arrays are once decompressed)."""
    out = {}
    try:
        with zipfile.ZipFile(p) as z:
            for info in z.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                with z.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    read = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
                        np.lib.format.read_array_header_2_0
                    shape, _, dtype = read(f, max_header_size=100000)
                out[info.filename[:-4]] = (tuple(shape), dtype)
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError, RuntimeError) as e:
        why = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ConfigError(f"{field}: {Path(p).name} is not a readable .npz archive ({why}); it may be truncated or "
                          f"corrupt; give {what}") from None
    return out


def read_npz(path, field: str, required: tuple[str, ...], what: str,
             check_headers: Callable[[dict], None] | None = None) -> dict[str, np.ndarray]:
    """All arrays of ``path`` (``required`` ones checked present), loaded; ``what`` says what the
    file should be (e.g. "a reduced-case file written by gearbox reduce").  ``check_headers`` is given
    :func:`array_headers` before anything is loaded, to refuse shapes that would not fit or not match."""
    p = existing_file(path, field, what)
    with open(p, "rb") as f:
        magic = f.read(6)
    if magic.startswith(b"\x93NUMPY"):
        raise ConfigError(f"{field}: {p.name} holds a single .npy array, not an .npz archive; give {what}")
    if not magic.startswith(b"PK"):
        raise ConfigError(f"{field}: {p.name} is not an .npz archive (it is not a zip file); give {what}")
    if check_headers is not None:
        heads = array_headers(p, field, what)
        if all(k in heads for k in required):
            check_headers(heads)
    try:
        with np.load(p, allow_pickle=False) as d:
            missing = [k for k in required if k not in d.files]
            if missing:
                raise ConfigError(f"{field}: {p.name} has no array {missing[0]!r} (has {', '.join(d.files[:8]) or 'none'}"
                                  f"{', ...' if len(d.files) > 8 else ''}); give {what}")
            return {k: d[k] for k in d.files}
    except ConfigError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError, RuntimeError) as e:
        why = str(e).splitlines()[0] if str(e) else type(e).__name__
        if "pickle" in why.lower():
            why = "it holds Python objects (pickled arrays are not read)"
        raise ConfigError(f"{field}: {p.name} is not a readable .npz archive ({why}); it may be truncated or "
                          f"corrupt; give {what}") from None


def check_definite(a: np.ndarray, name: str, field: str, fname: str, strict: bool) -> None:
    """``a`` symmetric and positive definite (``strict``) or semi-definite, to round-off (1e-8 of its largest
    entry): a mass, stiffness or damping matrix that is not would make the case unstable by construction."""
    scale = float(np.abs(a).max()) if a.size else 0.0
    if scale == 0.0:
        if strict:
            raise ConfigError(f"{field}: {fname} matrix {name!r} is zero; a mass matrix must be positive definite")
        return
    if np.abs(a - a.T).max() > 1e-8 * scale:
        raise ConfigError(f"{field}: {fname} matrix {name!r} is not symmetric (largest |{name} - {name}ᵀ| "
                          f"{np.abs(a - a.T).max():.3g} of {scale:.3g}); give a case file written by gearbox reduce")
    lam = np.linalg.eigvalsh(0.5 * (a + a.T))
    low = lam[0] / max(abs(lam[-1]), abs(lam[0]))
    if (strict and lam[0] <= 0) or low < -1e-8:
        kind = "positive definite" if strict else "positive semi-definite"
        raise ConfigError(f"{field}: {fname} matrix {name!r} is not {kind} (eigenvalue {lam[0]:.3g} against the "
                          f"largest {lam[-1]:.3g}); a physical case needs it {kind}: give a case file written by "
                          "gearbox reduce")


def check_matrix(a: np.ndarray, name: str, shape: tuple, field: str, fname: str) -> np.ndarray:
    """``a`` as a float array of ``shape`` with finite entries."""
    if a.dtype.kind not in "fiu" or a.shape != shape:
        raise ConfigError(f"{field}: {fname} array {name!r} has shape {a.shape} and type {a.dtype}, "
                          f"expected real numbers of shape {shape}")
    if not np.isfinite(a).all():
        raise ConfigError(f"{field}: {fname} array {name!r} holds NaN or infinite entries")
    return a.astype(float, copy=False)
