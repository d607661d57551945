"""Plane rotations, written once for both packages: the (H, V) plane is the global (Z, Y) plane (X is
axial) and angles [rad] are measured from +H (+Z) towards +V (+Y).  A carrier-frame body turns with the
carrier angle φ, a planet's radial/tangential axes with its position angle ψ.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["J2", "rot", "e_r", "e_t", "rotate_histories", "rotation_hv"]

J2 = np.array([[0.0, -1.0], [1.0, 0.0]])    # rotation by +90°: d R(a)/da = R(a)·J2


def rot(a: float) -> np.ndarray:
    """2×2 rotation by ``a`` [rad] from H towards V."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def e_r(a: float) -> np.ndarray:
    """Radial unit vector at angle ``a`` [rad] (the first column of :func:`rot`)."""
    return rot(a)[:, 0]


def e_t(a: float) -> np.ndarray:
    """Tangential unit vector at angle ``a`` [rad] (the second column of :func:`rot`)."""
    return rot(a)[:, 1]


def rotate_histories(F: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """R(φ(t))·F for (2, T) histories with c = cos φ, s = sin φ."""
    return np.vstack([c * F[0] - s * F[1], s * F[0] + c * F[1]])


def rotation_hv(angle) -> np.ndarray:
    """:func:`rot` for an array of angles [rad]: (..., 2, 2).  Its columns are the radial and tangential
    unit vectors at ``angle`` in (H, V)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
