"""The one law of every two-point element of the train: journal bearings and supports.

A :class:`Coupling` gives, from the states of its journal body and its housing (a body, the case
at the element's point, or the foundation), the carrier angle φ and its rate φ̇:

* the deflection ``u`` and its rate in the element's frame (:meth:`Coupling.deflection`),
* the force of the journal on its housing ``F = K u + C u̇`` (:meth:`Coupling.force`, and in the
  global frame :meth:`Coupling.force_global`),
* its generalised stiffness and damping ``K(φ), C(φ)`` and their harmonics in φ
  (:meth:`Coupling.matrices`, :meth:`Coupling.harmonics`).

The assembled system (:mod:`mbs.model.system`), every solver and the results read these and nothing
else, so the law is written once.

Frames.  ``Uj`` (2×n) gives the journal point's displacement in the journal body's frame, ``Uh``
the housing point's in the element's frame.  When both are the same frame the law is constant:
``u = Uj q − Uh q − offset``.  A fixed-frame element on a carrier-frame journal (the carrier's
journals, a case-referenced support of the differential ring) ``crosses`` the frames; its exact
law is ``u = R(φ)·Uj q − Uh q − offset``, ``u̇ = R(φ)(Uj q̇ + φ̇ J Uj q) − Uh q̇`` (periodic in φ:
harmonics 0, 1, 2), while the paper's Eq. 5 (``law = "paper"``) uses ``Uj q − Uh q`` as if the
frames coincided — exact at φ = 0 only, so a rigid translation of the whole gearbox loads it at
any other angle (the rigid-body checks of :mod:`mbs.analyses.checks` say so).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gearbox_base.frames import J2, rot, rotate_histories

N_PHI = 8          # carrier-angle samples: exact for the harmonics 0..2 of an exact crossing law
LAWS = ("exact", "paper")


@dataclass
class Coupling:
    """A linear two-point element (SI: K in N/m, C in N·s/m, offset in m); see the module docstring.

    ``reference``: ``"body"`` (housing is a gear-train body), ``"case"`` (the case's motion at
    ``housing_xyz``; rows on the case masters, or none for a rigid case) or ``"ground"``.
    ``housing_xyz`` (global X, Y, Z [m]) is where the housing rows read the case: the rigid-body
    checks move a rigid case there."""

    name: str
    kind: str                     # "bearing" | "support"
    Uj: np.ndarray
    Uh: np.ndarray
    K: np.ndarray
    C: np.ndarray
    frame: str
    journal_frame: str
    offset: np.ndarray = field(default_factory=lambda: np.zeros(2))
    law: str = "exact"
    report: bool = True
    info: dict = field(default_factory=dict)
    housing: str | None = None
    reference: str = "ground"
    housing_xyz: np.ndarray = field(default_factory=lambda: np.zeros(3))
    journal: str = ""             # the journal body's name

    def __post_init__(self):
        if self.law not in LAWS:
            raise ValueError(f"coupling {self.name}: law {self.law!r}; choose one of {', '.join(LAWS)}")

    # -- what kind of law ---------------------------------------------------------------------
    @property
    def crosses_frames(self) -> bool:
        """A fixed-frame element on carrier-frame journal coordinates."""
        return self.frame == "fixed" and self.journal_frame == "carrier"

    @property
    def periodic(self) -> bool:
        """Its generalised matrices depend on the carrier angle (the exact law of a crossing element)."""
        return self.crosses_frames and self.law == "exact"

    @property
    def U(self) -> np.ndarray:
        """(2, n) rows of the constant law ``u = U q − offset`` (the paper's form when crossing)."""
        return self.Uj - self.Uh

    # -- the law ------------------------------------------------------------------------------
    def B(self, phi: float) -> np.ndarray:
        """∂u/∂q at carrier angle φ."""
        return rot(phi) @ self.Uj - self.Uh if self.periodic else self.U

    def matrices(self, phi: float, Omega: float) -> tuple[np.ndarray, np.ndarray]:
        """Generalised stiffness and damping at carrier angle φ = Ωt.

        Exact crossing: u̇ = B q̇ + Ω R(φ) J Uj q, generalised force −Bᵀ(K u + C u̇), so
        K(φ) = BᵀKB + Ω BᵀC R J Uj and C(φ) = BᵀCB; otherwise the constant UᵀKU, UᵀCU."""
        if not self.periodic:
            return self.U.T @ self.K @ self.U, self.U.T @ self.C @ self.U
        R = rot(phi)
        B = R @ self.Uj - self.Uh
        return B.T @ self.K @ B + Omega * B.T @ self.C @ R @ J2 @ self.Uj, B.T @ self.C @ B

    def harmonics(self, Omega: float) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """[(h, K_h, C_h)] with K(φ) = Re Σ_h K_h e^{ihφ} (h = 0 real: the mean; h = 1, 2 complex)."""
        if not self.periodic:
            K0, C0 = self.matrices(0.0, Omega)
            return [(0, K0, C0)]
        cols = np.flatnonzero(np.any(self.Uj != 0, axis=0) | np.any(self.Uh != 0, axis=0))
        sub = Coupling(self.name, self.kind, self.Uj[:, cols], self.Uh[:, cols], self.K, self.C, self.frame,
                       self.journal_frame, law=self.law)
        phis = 2 * math.pi * np.arange(N_PHI) / N_PHI
        Ks, Cs = zip(*(sub.matrices(p, Omega) for p in phis))
        Ks, Cs = np.array(Ks), np.array(Cs)
        n, ix = self.Uj.shape[1], np.ix_(cols, cols)
        out = []
        for h in range(3):
            e = np.exp(-1j * h * phis)[:, None, None]
            scale = (1.0 if h == 0 else 2.0) / N_PHI
            A_K, A_C = np.zeros((n, n), complex), np.zeros((n, n), complex)
            A_K[ix], A_C[ix] = scale * (Ks * e).sum(axis=0), scale * (Cs * e).sum(axis=0)
            out.append((h, A_K.real, A_C.real) if h == 0 else (h, A_K, A_C))
        return out

    def offset_force_lines(self) -> list[tuple[int, np.ndarray]]:
        """Generalised force of the housing offset, ``Bᵀ K offset``, as [(h, amplitude)] in φ."""
        if not np.any(self.offset):
            return []
        Ko = self.K @ self.offset
        if not self.periodic:
            return [(0, self.U.T @ Ko)]
        # Uj R(φ)ᵀ K o = Uj Re((Ko − iJKo)... ) : R(−φ)v = Re((v + iJv) e^{iφ}) with v = K o
        return [(0, -self.Uh.T @ Ko), (1, self.Uj.T @ (Ko + 1j * (J2 @ Ko)))]

    def deflection(self, Pj, Ph, Vj, Vh, c=None, s=None, phidot=None):
        """(u, u̇) in the element frame from the row projections ``Pj = Uj q``, ``Ph = Uh q`` and their
        rates (each (2, T)); ``c, s`` = cos φ, sin φ and ``phidot`` = φ̇ over the same samples."""
        off = self.offset[:, None]
        if not self.periodic:
            return Pj - Ph - off, Vj - Vh
        vj = Vj + phidot * (J2 @ Pj)
        return rotate_histories(Pj, c, s) - Ph - off, rotate_histories(vj, c, s) - Vh

    def force(self, Pj, Ph, Vj, Vh, c=None, s=None, phidot=None) -> np.ndarray:
        """Force of the journal on its housing ``K u + C u̇`` (2, T) in the element's frame [N]."""
        u, ud = self.deflection(Pj, Ph, Vj, Vh, c, s, phidot)
        return self.K @ u + self.C @ ud

    def force_global(self, Pj, Ph, Vj, Vh, c, s, phidot) -> np.ndarray:
        """The same force in the global (Z, Y) = (H, V) frame [N]."""
        F = self.force(Pj, Ph, Vj, Vh, c, s, phidot)
        return rotate_histories(F, c, s) if self.frame == "carrier" else F


def rigid_transport_rows(master_xyz: np.ndarray, point_xyz: np.ndarray) -> np.ndarray:
    """(2, 6) rows giving the (Z, Y) = (H, V) displacement at ``point_xyz`` of a rigid body moving with a
    master's (X, Y, Z, RX, RY, RZ): u(p) = t + θ × (p − x_m)."""
    d = np.asarray(point_xyz, float) - np.asarray(master_xyz, float)
    # θ × d: Y = θz dx − θx dz, Z = θx dy − θy dx
    rows = np.zeros((2, 6))
    rows[0, 2], rows[0, 3], rows[0, 4] = 1.0, d[1], -d[0]          # H = global Z
    rows[1, 1], rows[1, 5], rows[1, 3] = 1.0, d[0], -d[2]          # V = global Y
    return rows
