"""The gear train in the INERTIAL frame, from the same data as the linear system (numpy only).

Coordinates ("Exudyn coordinates" ``qe``, the order of the Exudyn nodes):
every body with torsion and translation has ``(X, Y, φ)`` — global position of
its centre relative to the reference (its stage-frame centre at t = 0) and its
absolute rotation angle; torsion-only bodies ``(φ)``; translation-only
``(X, Y)``; then the case DOFs unchanged.  Nothing rotates the coordinates:
the carrier angle grows as Ωt + θ_c and the differential planets orbit.

The linear model's coordinates (:mod:`mbs.model.elements`) are recovered by
``q = A(s)·(qe − qe_nom(s))``: ``x = r_ref·(φ − ω_abs·s)`` and
``[H, V] = R(axis_angle + Ω_b·s)ᵀ·(d − d_nom)``, with ``Ω_b = Ω`` for
carrier-frame bodies (0 otherwise), ``d_nom = R(Ω_b s)c − c`` the nominal orbit
and ``s`` the kinematic time (``s = t`` at constant speed; ``ṡ`` = speed ratio
during a run-up).

Every element of the linear system (meshes ``w``, bearings ``U, K, C``,
supports, torsion springs, the case) is written in these coordinates by
``U_in(s) = R_e←b(s)·U·A(s)``, where ``R_e←b`` rotates the rows of carrier-frame
bodies into a fixed-frame element's frame.  For the carrier journals that is
the exact fixed-frame bearing that the paper's Eq. 5 approximates.  An element
whose inertial stiffness and damping are constant goes into the constant
matrices ``Ke, Ce`` (Exudyn handles them in C++); the rest (the differential
meshes and planet bearings, whose frames turn with the carrier) and every
time-varying term (Δk(t), errors) are evaluated by ONE vectorised function
(:meth:`InertialModel.force`) in the linear model's own coordinates and mapped
back with ``A(s)ᵀ``.  Gravity acts along global −Y and the loads are torques:
no centrifugal, Coriolis or rotating-gravity term is written here — they come
out of the inertial dynamics, which is what makes this an independent check
of ``G``, ``Kω`` and the rotating forces of the linear system.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...model.system import LinearSystem
from .batched import BatchedOperator
from .layout import CoordLayout


@dataclass
class InertialModel:
    """Constant matrices + one vectorised time-varying force, in Exudyn coordinates.

    Everything that depends on time only (the carrier angle, the nominal motion, k(t), ε(t))
    is expanded on precomputed bases and evaluated once per time instant; a call with new
    coordinates then costs a few matrix-vector products (:meth:`force`).
    """

    system: LinearSystem
    lay: CoordLayout
    Me: np.ndarray
    Ke: np.ndarray
    Ce: np.ndarray
    Fe: np.ndarray                 # constant force (gravity, loads, constant-group offsets)
    KR: np.ndarray                 # rotating group, linear coordinates
    CR: np.ndarray
    FR: np.ndarray
    W: np.ndarray                  # (n_mesh, n) coupling vectors
    k_const: np.ndarray            # mean mesh stiffness already in Ke (0 for rotating meshes)
    c_const: np.ndarray
    k_mean: np.ndarray
    c_mesh: np.ndarray
    kappa: np.ndarray              # (n_mesh, H) complex
    f_mesh: np.ndarray
    err_f: np.ndarray              # error lines, flattened
    err_a: np.ndarray
    err_j: np.ndarray
    omega: float
    contact_loss: bool = False
    split: dict = field(default_factory=dict)
    speed_ratio: object = None     # callable t -> (s, ṡ) for a run-up; None: s = t
    n_calls: int = 0

    def __post_init__(self):
        L, ne, nm = self.lay, self.lay.ne, len(self.k_mean)
        self._A0 = self._A_part(0.0, rotating=False)
        self._Ac = self._A_part(0.0, rotating=True)
        self._As = self._A_part(0.5 * math.pi, rotating=True)
        Qa, Qc, Qs = np.zeros(ne), np.zeros(ne), np.zeros(ne)
        Qa[L.phi_idx] = L.phi_w
        r = L.pair_rot
        Qc[L.pair_idx[:, 0]], Qc[L.pair_idx[:, 1]] = r * L.pair_c[:, 0], r * L.pair_c[:, 1]
        Qs[L.pair_idx[:, 0]], Qs[L.pair_idx[:, 1]] = -r * L.pair_c[:, 1], r * L.pair_c[:, 0]
        self._Q = np.array([Qa, Qc, Qs])
        self._Bcorr = np.column_stack([self.Ke @ Qa, self.Ke @ Qc, self.Ke @ Qs,
                                       self.Ce @ Qa, self.Ce @ Qc, self.Ce @ Qs])
        # every time-only scalar is a sum of lines: unique frequencies, real cos/sin basis
        H = self.kappa.shape[1]
        rows = []   # (row, freq, complex coefficient)
        for j in range(nm):
            for h in range(H):
                rows.append((j, self.f_mesh[j] * (h + 1), self.kappa[j, h]))
        for f, a, j in zip(self.err_f, self.err_a, self.err_j):
            rows.append((nm + j, f, a))
            rows.append((2 * nm + j, f, 2j * math.pi * f * a))
        F = np.unique(np.round([r[1] for r in rows], 9)) if rows else np.zeros(0)
        Z = np.zeros((3 * nm, len(F)), complex)
        for j, f, a in rows:
            Z[j, np.searchsorted(F, round(f, 9))] += a
        self._F = 2 * math.pi * F
        self._Zr = np.hstack([Z.real, -Z.imag])     # Re(Z e^{iωs}) = Zr·cos − Zi·sin
        # the block the Python force works on: every gear-train body coordinate (the case, whose
        # matrices are constant, stays entirely in C++); it is the leading slice of qe
        nu = ne - len(L.case_idx)
        cl = L.case_lin
        if len(cl) and (np.any(self.KR[:, cl]) or np.any(self.CR[:, cl]) or np.any(self.W[:, cl])
                        or np.any(self.FR[cl])):
            nu = ne      # a carrier-frame element reaches the case (Eq. 5 journals): whole vector
        self._nu = nu
        if len(L.case_idx) and nu < ne and (L.case_idx.min() != nu):
            raise AssertionError("case coordinates must follow the body coordinates")
        if np.abs(self._Bcorr[nu:]).max(initial=0.0) > 1e-9 * max(np.abs(self._Bcorr).max(initial=0.0), 1e-300):
            raise AssertionError("nominal-motion correction reaches the case coordinates")
        # Mbig(c, s, w) = [[KRin, CRin], [W_in, 0], [Ẇ_in, W_in]] is a polynomial in c = cos Ωs,
        # s = sin Ωs, w = Ωṡ with the 11 monomials below: fit its coefficients exactly from 11 points
        pts = np.random.default_rng(7).uniform(-1.0, 1.0, (11, 3))
        V = np.array([self._monomials(*p) for p in pts])
        vals = np.array([self._mbig_direct(*p).ravel() for p in pts])
        self._Mshape = (nu + 2 * nm, 2 * nu)
        self._Mflat = np.linalg.solve(V, vals)
        tiny = 1e-12 * np.abs(vals).max(initial=1.0)
        self._Mflat[np.abs(self._Mflat) < tiny] = 0.0
        # only the entries of the carrier-frame elements vary: keep the constant part, update those
        self._Mvar = np.flatnonzero(np.abs(self._Mflat[1:]).sum(axis=0) > 0)
        self._Mvar_coef = self._Mflat[1:, self._Mvar]
        self._Mconst = self._Mflat[0].copy()
        # x0 = nominal (q, q̇) on the block, g = Aᵀ·FR + Ke q_nom + Ce q̇_nom: both linear in
        # [s, c−1, sn, ṡ, −w·sn, w·c] (and [1, c, sn] for Aᵀ·FR)
        Qn = self._Q[:, :nu]
        Z3 = np.zeros((3, nu))
        self._X6 = np.vstack([np.hstack([Qn, Z3]), np.hstack([Z3, Qn])])
        self._G9 = np.vstack([self._Bcorr[:nu].T, self.FR @ self._A0[:, :nu], self.FR @ self._Ac[:, :nu],
                              self.FR @ self._As[:, :nu]])
        self._out = np.zeros(ne)
        self._ku0 = self.k_mean - self.k_const
        self._t = math.nan
        self._batched = None           # BatchedOperator, built on the first operator_values call

    @staticmethod
    def _monomials(c, s, w):
        return np.array([1.0, c, s, c * c, c * s, s * s, w * c, w * s, w * c * c, w * c * s, w * s * s])

    def _mbig_direct(self, c, s, w):
        """The per-instant operator from its definition (A = A0 + c·Ac + s·As, Ȧ = w(c·As − s·Ac))."""
        nu, nm = self._nu, len(self.k_mean)
        A = (self._A0 + c * self._Ac + s * self._As)[:, :nu]
        Ad = (w * (c * self._As - s * self._Ac))[:, :nu]
        M = np.zeros((nu + 2 * nm, 2 * nu))
        M[:nu, :nu] = A.T @ (self.KR @ A + self.CR @ Ad)
        M[:nu, nu:] = A.T @ self.CR @ A
        M[nu:nu + nm, :nu] = self.W @ A
        M[nu + nm:, :nu] = self.W @ Ad
        M[nu + nm:, nu:] = self.W @ A
        return M

    def _A_part(self, theta: float, rotating: bool) -> np.ndarray:
        L = self.lay
        A = np.zeros((self.system.n, L.ne))
        sel = L.pair_rot == (1.0 if rotating else 0.0)
        beta = L.pair_axis + theta * L.pair_rot
        c, sn = np.cos(beta)[sel], np.sin(beta)[sel]
        pl, pi = L.pair_lin[sel], L.pair_idx[sel]
        A[pl[:, 0], pi[:, 0]], A[pl[:, 0], pi[:, 1]] = c, sn
        A[pl[:, 1], pi[:, 0]], A[pl[:, 1], pi[:, 1]] = -sn, c
        if not rotating:
            A[L.phi_lin, L.phi_idx] = L.phi_r
            A[L.case_lin, L.case_idx] = 1.0
        return A

    # -- kinematic time, the map A(s), the nominal motion ----------------------------------------
    def kin(self, t: float) -> tuple[float, float]:
        if self.speed_ratio is None:
            return t, 1.0
        return self.speed_ratio(t)

    def A(self, s: float) -> np.ndarray:
        """(n, ne): linear DOFs from Exudyn displacement perturbations."""
        th = self.omega * s
        return self._A0 + math.cos(th) * self._Ac + math.sin(th) * self._As

    def Adot(self, s: float, sd: float) -> np.ndarray:
        th, w = self.omega * s, self.omega * sd
        return w * (-math.sin(th) * self._Ac + math.cos(th) * self._As)

    def nominal(self, s: float, sd: float) -> tuple[np.ndarray, np.ndarray]:
        """Nominal motion (qe_nom, q̇e_nom): spin of every member, orbit of the carrier-frame bodies."""
        th = self.omega * s
        c, sn = math.cos(th), math.sin(th)
        q = np.array([s, c - 1.0, sn]) @ self._Q
        v = np.array([sd, -self.omega * sd * sn, self.omega * sd * c]) @ self._Q
        return q, v

    def to_linear(self, t: np.ndarray, qe: np.ndarray, qe_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exudyn histories (ne, T) -> the linear model's (q, q̇) (n, T) in its frames."""
        n = self.system.n
        q = np.zeros((n, len(t)))
        qd = np.zeros((n, len(t)))
        for k, tk in enumerate(t):
            s, sd = self.kin(tk)
            q0, v0 = self.nominal(s, sd)
            A = self.A(s)
            d = qe[:, k] - q0
            q[:, k] = A @ d
            qd[:, k] = A @ (qe_t[:, k] - v0) + self.Adot(s, sd) @ d
        return q, qd

    def from_linear(self, t: float, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The linear model's state at time t -> Exudyn (qe, q̇e)."""
        s, sd = self.kin(t)
        A, Ad = self.A(s), self.Adot(s, sd)
        Ainv = np.linalg.pinv(A)
        d = Ainv @ q
        dd = Ainv @ (qd - Ad @ d)
        q0, v0 = self.nominal(s, sd)
        return q0 + d, v0 + dd

    # -- the time-varying part ----------------------------------------------------------------
    def _at(self, t: float):
        """Evaluate every time-only term once per time instant."""
        if t == self._t:
            return
        s, sd = self.kin(t)
        nm = len(self.k_mean)
        th = self.omega * s
        c, sn = math.cos(th), math.sin(th)
        w = self.omega * sd
        Mf = self._Mconst.copy()
        Mf[self._Mvar] += self._monomials(c, sn, w)[1:] @ self._Mvar_coef
        self._M = Mf.reshape(self._Mshape)
        b = np.array([s, c - 1.0, sn, sd, -w * sn, w * c, 1.0, c, sn])
        self._x0 = b[:6] @ self._X6
        self._g = b @ self._G9
        if self._F.size:
            a = self._F * s
            r = self._Zr @ np.concatenate((np.cos(a), np.sin(a)))
            k = self.k_mean + r[:nm]
            keps = k * r[nm:2 * nm] + self.c_mesh * (sd * r[2 * nm:])
        else:
            k, keps = self.k_mean.copy(), np.zeros(nm)
        self._k, self._keps = k, keps
        self._ku = k - self.k_const
        self._cu = self.c_mesh - self.c_const
        self._t = t

    def force(self, t: float, qe: np.ndarray, qe_t: np.ndarray) -> np.ndarray:
        """Generalised force on the Exudyn coordinates, in addition to ``Fe − Ke qe − Ce q̇e``."""
        self.n_calls += 1
        self._at(t)
        nu, nm = self._nu, len(self.k_mean)
        z = np.concatenate((qe[:nu], qe_t[:nu])) - self._x0
        r = self._M @ z
        d, dd = r[nu:nu + nm], r[nu + nm:]
        if self.contact_loss:
            P = np.maximum(self._k * d + self.c_mesh * dd + self._keps, 0.0)
            Pu = P - self.k_const * d - self.c_const * dd
        else:
            Pu = self._ku * d + self._cu * dd + self._keps
        out = self._out
        out[:nu] = self._g - r[:nu] - self._M[nu:nu + nm, :nu].T @ Pu
        return out

    def kin_array(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`kin` on an array of times."""
        t = np.asarray(t, float)
        if self.speed_ratio is None:
            return t, np.ones_like(t)
        s = np.array([self.speed_ratio(float(tk)) for tk in t]).reshape(-1, 2)
        return s[:, 0], s[:, 1]

    def operator_values(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The time-varying part as ``force(t_b, q, q̇)[:nu] = f[b] − L[b] @ [q[:nu]; q̇[:nu]]`` (no tooth
        separation; L = [K_u, D_u]) for many instants ``t`` [s] at once, on the sparsity pattern
        ``self._op_pattern`` (flat indices into (nu, 2nu)): (values (B, n_pattern), f (B, nu))."""
        if self._batched is None:
            self._batched = BatchedOperator(self)
            self._op_pattern = self._batched.pattern
        return self._batched.values(t)

    def mesh_force(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Mesh forces P (n_mesh,) on linear coordinates (tooth separation applied if modelled)."""
        self._at(t)
        P = self._k * (self.W @ q) + self.c_mesh * (self.W @ qd) + self._keps
        return np.maximum(P, 0.0) if self.contact_loss else P

    def jacobian(self, t: float, qe: np.ndarray, qe_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(−∂f/∂qe, −∂f/∂q̇e) of :meth:`force` (contact state at the given coordinates)."""
        self._at(t)
        nu, nm, ne = self._nu, len(self.k_mean), self.lay.ne
        M = self._M
        Win, Wdin = M[nu:nu + nm, :nu], M[nu + nm:, :nu]
        ku, cu = self._ku, self._cu
        if self.contact_loss:
            z = np.concatenate((qe[:nu], qe_t[:nu])) - self._x0
            r = M @ z
            on = (self._k * r[nu:nu + nm] + self.c_mesh * r[nu + nm:] + self._keps) > 0
            ku = np.where(on, self._k, 0.0) - self.k_const
            cu = np.where(on, self.c_mesh, 0.0) - self.c_const
        Jq, Jv = np.zeros((ne, ne)), np.zeros((ne, ne))
        Jq[:nu, :nu] = M[:nu, :nu] + Win.T @ (ku[:, None] * Win + cu[:, None] * Wdin)
        Jv[:nu, :nu] = M[:nu, nu:] + Win.T @ (cu[:, None] * Win)
        return Jq, Jv

    def total_force(self, t, qe, qe_t):
        """Everything but inertia: Fe − Ke qe − Ce q̇e + force (for scipy and checks)."""
        return self.Fe - self.Ke @ qe - self.Ce @ qe_t + self.force(t, qe, qe_t)
