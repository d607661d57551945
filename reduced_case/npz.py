"""Reading ``.npz`` files that a user may hand over: every way they can be broken is one ConfigError.

Empty, truncated or corrupt archives, pickled (object) arrays, a missing or misshapen array, NaN in
a matrix: the message names the file, the array and what was expected, never a traceback.
"""
from __future__ import annotations

import zipfile
import zlib

import numpy as np

from gearbox_base.files import existing_file
from gearbox_base.units import ConfigError


def read_npz(path, field: str, required: tuple[str, ...], what: str) -> dict[str, np.ndarray]:
    """All arrays of ``path`` (``required`` ones checked present), loaded; ``what`` says what the
    file should be (e.g. "a reduced-case file written by gearbox reduce")."""
    p = existing_file(path, field, what)
    with open(p, "rb") as f:
        magic = f.read(6)
    if magic.startswith(b"\x93NUMPY"):
        raise ConfigError(f"{field}: {p.name} holds a single .npy array, not an .npz archive; give {what}")
    if not magic.startswith(b"PK"):
        raise ConfigError(f"{field}: {p.name} is not an .npz archive (it is not a zip file); give {what}")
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


def check_matrix(a: np.ndarray, name: str, shape: tuple, field: str, fname: str) -> np.ndarray:
    """``a`` as a float array of ``shape`` with finite entries."""
    if a.dtype.kind not in "fiu" or a.shape != shape:
        raise ConfigError(f"{field}: {fname} array {name!r} has shape {a.shape} and type {a.dtype}, "
                          f"expected real numbers of shape {shape}")
    if not np.isfinite(a).all():
        raise ConfigError(f"{field}: {fname} array {name!r} holds NaN or infinite entries")
    return a.astype(float, copy=False)
