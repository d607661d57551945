"""Coordinates and elements of the inertial-frame model (see :mod:`mbs.solvers.inertial`).

``layout``: where each body's Exudyn coordinates sit and how they map to the linear DOFs;
``elements``: every constant-coefficient element of the linear system (meshes' mean part,
bearings, torsion springs, supports) as rows ``U`` on the linear DOFs with its ``K, C``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...model.system import LinearSystem


def nominal_speeds(train) -> dict[str, float]:
    """Absolute nominal angular speed of every body [rad/s].

    Carrier-frame bodies: ``speed + Ω``; fixed: ``speed``.  Torsion-only members
    that declare no speed (the floating couplings g1, f1, g2, f2) turn with the
    body their torsion spring ties them to (a spring between members at
    different speeds would wind up).
    """
    W = train.carrier_speed
    om = {b.name: b.speed + (W if b.frame == "carrier" else 0.0) for b in train.bodies}
    known = {n for n, b in zip(om, train.bodies) if b.speed != 0.0 or b.frame == "carrier"}
    for _ in range(len(train.bodies)):
        changed = False
        for s in train.torsion_springs:
            if s.b is None:
                continue
            for a, b in ((s.a, s.b), (s.b, s.a)):
                if a in known and b not in known:
                    om[b] = om[a]
                    known.add(b)
                    changed = True
        if not changed:
            break
    for s in train.torsion_springs:
        if s.b is not None and s.a in known and s.b in known and not math.isclose(om[s.a], om[s.b], rel_tol=1e-9, abs_tol=1e-9):
            raise ValueError(f"torsion spring {s.name}: members turn at {om[s.a]:.6g} and {om[s.b]:.6g} rad/s")
    return om


@dataclass
class CoordLayout:
    """Where each body's Exudyn coordinates sit and how they map to the linear DOFs."""

    ne: int
    groups: list          # (body name or "case", kind, [exudyn idx], [linear idx])
    phi_idx: np.ndarray   # exudyn index of each torsion coordinate
    phi_lin: np.ndarray   # its linear DOF index
    phi_r: np.ndarray     # r_ref
    phi_w: np.ndarray     # absolute nominal speed
    pair_idx: np.ndarray  # (P, 2) exudyn indices (X, Y)
    pair_lin: np.ndarray  # (P, 2) linear indices (H, V)
    pair_axis: np.ndarray  # (P,) axis angle
    pair_rot: np.ndarray  # (P,) 1 for carrier-frame bodies, 0 fixed
    pair_c: np.ndarray    # (P, 2) nominal centre (stage frame)
    case_idx: np.ndarray
    case_lin: np.ndarray
    ref: np.ndarray       # exudyn reference coordinates (ne,)


def layout(system: LinearSystem) -> CoordLayout:
    tr = system.train
    om = nominal_speeds(tr)
    groups, ref = [], []
    phi_idx, phi_lin, phi_r, phi_w = [], [], [], []
    pair_idx, pair_lin, pair_axis, pair_rot, pair_c = [], [], [], [], []
    k = 0
    def pair(k, names, axis, rotating, centre):
        pair_idx.append([k, k + 1])
        pair_lin.append([system.index(f"{b.name}.{d}") for d in names])
        pair_axis.append(axis)
        pair_rot.append(1.0 if rotating else 0.0)
        pair_c.append(np.asarray(centre, float))
        return pair_lin[-1]

    for b in tr.bodies:
        if b.tilt and not (b.translation and b.torsion):
            raise ValueError(f"transient: body {b.name!r} tilts but lacks translation or torsion")
        idx, lin = [], []
        if b.translation:
            lin += pair(k, ("H", "V"), b.axis_angle, b.frame == "carrier", b.center)
            idx += [k, k + 1]
            ref += list(np.asarray(b.center, float))
            k += 2
        if b.tilt:
            # a 3D rigid body (Exudyn Rxyz: position X, Y, axial; fixed-frame tilts ψ0, ψ1 about H, V; spin ψ2 last):
            # the axial coordinate has no linear DOF, the tilts turn with the carrier frame like translations
            idx.append(k)
            ref.append(0.0)
            lin += pair(k + 1, ("rH", "rV"), b.axis_angle, b.frame == "carrier", np.zeros(2))
            idx += [k + 1, k + 2]
            ref += [0.0, 0.0]
            k += 3
        if b.torsion:
            phi_idx.append(k)
            phi_lin.append(system.index(f"{b.name}.x"))
            phi_r.append(b.r_ref)
            phi_w.append(om[b.name])
            idx.append(k)
            lin.append(phi_lin[-1])
            ref.append(0.0)
            k += 1
        kind = "rigid3d" if b.tilt else "rigid2d" if (b.translation and b.torsion) else "generic"
        groups.append((b.name, kind, idx, lin))
    case_idx, case_lin = [], []
    if tr.case is not None:
        names = [n for n in system.dof_names if n.startswith("case.")]
        case_lin = [system.index(n) for n in names]
        case_idx = list(range(k, k + len(names)))
        groups.append(("case", "generic", case_idx, case_lin))
        ref += [0.0] * len(names)
        k += len(names)
    a = lambda x, dt=float: np.asarray(x, dt)
    return CoordLayout(k, groups, a(phi_idx, int), a(phi_lin, int), a(phi_r), a(phi_w),
                       a(pair_idx, int).reshape(-1, 2), a(pair_lin, int).reshape(-1, 2), a(pair_axis), a(pair_rot),
                       a(pair_c).reshape(-1, 2), a(case_idx, int), a(case_lin, int), a(ref))


@dataclass
class Element:
    name: str
    U: np.ndarray         # (m, n) rows on linear DOFs
    K: np.ndarray         # (m, m)
    C: np.ndarray
    offset: np.ndarray    # (m,)
    frame: str            # frame of the element's rows ("carrier"/"fixed")


def elements(system: LinearSystem, law: str | None = None) -> list[Element]:
    """Every constant-coefficient element of the linear system, from its own coupling data (a bearing or
    support's rows are journal minus housing; with the paper's law a crossing element acts in the carrier
    frame, Eq. 5)."""
    tr, n = system.train, system.n
    out = []
    for m in system.meshes:
        frame = tr.body(next(mm for mm in tr.meshes if mm.name == m.name).a).frame
        out.append(Element(m.name, m.w[None, :], np.array([[m.k_mean]]), np.array([[m.c]]), np.zeros(1), frame))
    for c in system.couplings:
        frame = "carrier" if (c.crosses_frames and (law or c.law) == "paper") else c.frame
        out.append(Element(c.name, c.U, c.K, c.C, c.offset, frame))
    idx = {nm: i for i, nm in enumerate(system.dof_names)}
    for s in tr.torsion_springs:
        w = np.zeros(n)
        w[idx[f"{s.a}.x"]] += 1.0 / tr.body(s.a).r_ref
        if s.b:
            w[idx[f"{s.b}.x"]] -= 1.0 / tr.body(s.b).r_ref
        out.append(Element(s.name, w[None, :], np.array([[s.k]]), np.array([[s.c]]), np.zeros(1), "fixed"))
    return out
