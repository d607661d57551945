"""The plane frame both packages use: H = global Z, V = global Y (X is axial); angles [rad] are
measured from +H (+Z) toward +V (+Y)."""
from __future__ import annotations

import numpy as np

__all__ = ["rotation_hv"]


def rotation_hv(angle) -> np.ndarray:
    """Rotation by ``angle`` [rad] from H toward V: ``[[c, -s], [s, c]]``, (2, 2), or (..., 2, 2) for
    an array of angles.  Its columns are the radial and tangential unit vectors at ``angle`` in (H, V)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
