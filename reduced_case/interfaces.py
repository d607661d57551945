"""How a body's interfaces attach: RBE2 maps of the bore masters and RBE3-like seat functionals.

The seat functionals are RBE3-like: the seat displacement is the area-weighted mean of the
translations of the seat-patch nodes, so patches may overlap and add no stiffness.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import fe


def rbe2_map(slave_xyz: np.ndarray, master_xyz: np.ndarray) -> np.ndarray:
    """(3 n_slave, 6): slave translations from master translation + small rotation."""
    return fe.rigid_body_modes(slave_xyz, ref=master_xyz)


def surface_node_weights(nodes: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Consistent nodal weights of a uniform unit pressure over triangles (T3 or T6).

    T6 (straight sides): corners 0, mid-edges area/3; T3: area/3 each.  Returns (node ids, w).
    """
    X = nodes[faces[:, :3]]
    area = 0.5 * np.linalg.norm(np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]), axis=1)
    if faces.shape[1] == 6:
        ids = faces[:, 3:].ravel()
    else:
        ids = faces[:, :3].ravel()
    w = np.repeat(area / 3, 3)
    u, inv = np.unique(ids, return_inverse=True)
    return u, np.bincount(inv, w)


def seat_patch_faces(nodes, faces, centre_x, angle, radius, patch_radius) -> np.ndarray:
    """Faces of a cylindrical seat surface inside a disc of ``patch_radius`` (in unrolled
    (x, arc) coordinates) around the seat centre at (``centre_x``, ``angle``)."""
    c = nodes[faces[:, :3]].mean(axis=1)
    th = np.arctan2(c[:, 1], c[:, 2])
    dth = np.angle(np.exp(1j * (th - angle)))
    d = np.hypot(c[:, 0] - centre_x, radius * dth)
    sel = d <= patch_radius
    if sel.sum() < 3:  # mesh coarser than the seat: take the nearest faces
        sel = np.zeros(len(faces), bool)
        sel[np.argsort(d)[:3]] = True
    return faces[sel]


def seat_functionals(nodes, faces, seats, radius, patch_radius, n_dof) -> sp.csr_matrix:
    """(3 n_seat, n_dof): rows give the x, y, z mean translation of each seat patch.

    ``seats`` is a sequence of (x, angle)."""
    rows, cols, vals = [], [], []
    for s, (x, ang) in enumerate(seats):
        f = seat_patch_faces(nodes, faces, x, ang, radius, patch_radius)
        ids, w = surface_node_weights(nodes, f)
        keep = w > 0
        ids, w = ids[keep], w[keep] / w[keep].sum()
        for d in range(3):
            rows.append(np.full(len(ids), 3 * s + d))
            cols.append(3 * ids + d)
            vals.append(w)
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(3 * len(seats), n_dof))
