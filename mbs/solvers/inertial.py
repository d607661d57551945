"""The gear train in the INERTIAL frame, from the same data as the linear system (numpy only).

Coordinates ("Exudyn coordinates" ``qe``, the order of the Exudyn nodes):
every body with torsion and translation has ``(X, Y, φ)`` — global position of
its centre relative to the reference (its stage-frame centre at t = 0) and its
absolute rotation angle; torsion-only bodies ``(φ)``; translation-only
``(X, Y)``; then the case DOFs unchanged.  Nothing rotates the coordinates:
the carrier angle grows as Ωt + θ_c and the differential planets orbit.

The linear model's coordinates (:mod:`mbs.model`) are recovered by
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

from ..coupling import rot
from ..system import LinearSystem
from .inertial_layout import CoordLayout, Element, elements, layout, nominal_speeds  # noqa: F401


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
        L, n, ne, nm = self.lay, self.system.n, self.lay.ne, len(self.k_mean)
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
        nu, nm = self._nu, len(self.k_mean)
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

    def linear_operator(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K_u, D_u, f_u) on the body block with force(t, q, q̇)[:nu] = f_u − K_u q − D_u q̇ (no tooth
        separation): the same force as a time-varying linear element, for Exudyn's C++ residual."""
        self._at(t)
        nu, nm = self._nu, len(self.k_mean)
        M = self._M
        Win, Wd = M[nu:nu + nm, :nu], M[nu + nm:, :nu]
        K = M[:nu, :nu] + Win.T @ (self._ku[:, None] * Win + self._cu[:, None] * Wd)
        D = M[:nu, nu:] + Win.T @ (self._cu[:, None] * Win)
        f = self._g - Win.T @ self._keps + K @ self._x0[:nu] + D @ self._x0[nu:]
        return K, D, f

    def kin_array(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`kin` on an array of times."""
        t = np.asarray(t, float)
        if self.speed_ratio is None:
            return t, np.ones_like(t)
        s = np.array([self.speed_ratio(float(tk)) for tk in t]).reshape(-1, 2)
        return s[:, 0], s[:, 1]

    # -- the same operator, batched on its sparsity pattern (for the Exudyn force) ---------------
    def _pattern_setup(self):
        """Sparsity of L = [K_u, D_u] and the maps that assemble it.  Fixed-frame meshes (constant coupling
        vector, mean stiffness already in Ke) contribute Δk_j(t)·w_j w_jᵀ: a product with constant
        matrices; the carrier-frame meshes (coupling vectors turning with the carrier) are outer products
        of their few non-zero entries."""
        nu, nm = self._nu, len(self.k_mean)
        Mf = self._Mflat                       # (11, (nu + 2nm)·2nu): monomial coefficients
        R = self._Mshape[1]
        nz = np.abs(Mf).sum(axis=0) > 0
        top = np.flatnonzero(nz[:nu * R])      # entries of [KR_in, CR_in]: same place in L
        cols, fixed = [], []
        for j in range(nm):
            rw = (nu + j) * R + np.arange(nu)              # Win row j
            rd = (nu + nm + j) * R + np.arange(nu)         # Wd row j
            cols.append(np.flatnonzero(nz[rw] | nz[rd]))
            fixed.append(not np.any(Mf[1:, rw]) and not np.any(Mf[:, rd]) and self.c_mesh[j] == self.c_const[j])
        fixed = np.array(fixed, bool)
        rot = np.flatnonzero(~fixed)
        fix = np.flatnonzero(fixed)
        P = max((len(cols[j]) for j in rot), default=1)
        cidx = np.zeros((len(rot), P), int)
        cmask = np.zeros((len(rot), P), bool)
        for i, j in enumerate(rot):
            c = cols[j]
            cidx[i, :len(c)] = c
            cmask[i, :len(c)] = True
            cidx[i, len(c):] = c[0] if len(c) else 0
        win_flat = ((nu + rot)[:, None] * R + cidx).ravel()
        wd_flat = ((nu + nm + rot)[:, None] * R + cidx).ravel()
        cm = cmask.ravel()
        ra = np.repeat(cidx[:, :, None], P, axis=2).ravel()
        cb = np.repeat(cidx[:, None, :], P, axis=1).ravel()
        rot_row = np.concatenate([ra, ra])
        rot_col = np.concatenate([cb, nu + cb])
        # constant outer products of the fixed meshes
        Wfix = Mf[0].reshape(self._Mshape)[nu + fix, :nu]                 # (nf, nu)
        Ofix = Wfix[:, :, None] * Wfix[:, None, :]                         # (nf, nu, nu)
        fr, fa, fb = np.nonzero(Ofix)
        fix_pos = fa * (2 * nu) + fb
        pattern = np.unique(np.concatenate([top, fix_pos, rot_row * (2 * nu) + rot_col]))
        npat = len(pattern)
        where = lambda pos: np.searchsorted(pattern, pos)
        # linear features [1, mono (10), Δk of the fixed meshes] -> pattern values
        nF = 11 + len(fix)
        Cf = np.zeros((nF, npat))
        Cf[:11, where(top)] = Mf[:, top]
        np.add.at(Cf, (11 + fr, where(fix_pos)), Ofix[fr, fa, fb])
        prow, pcol = pattern // (2 * nu), pattern % (2 * nu)
        # L·x0 of the linear part, x0 = b6 @ X6: bilinear in (features, b6)
        Cx = np.zeros((nF, 6, nu))
        for k in range(6):
            np.add.at(Cx[:, k, :].T, prow, (Cf * self._X6[k, pcol]).T)
        self._op = dict(pattern=pattern, Cf=Cf, Cx=Cx.reshape(nF * 6, nu), fix=fix, rot=rot, P=P,
                        Wfix=Wfix, win_coef=(Mf[0, win_flat] * cm, np.ascontiguousarray(Mf[1:, win_flat] * cm)),
                        wd_coef=(Mf[0, wd_flat] * cm, np.ascontiguousarray(Mf[1:, wd_flat] * cm)),
                        rot_pat=where(rot_row * (2 * nu) + rot_col), rot_row=rot_row, rot_col=rot_col,
                        cidx=cidx.ravel())
        self._op_pattern = pattern

    def operator_values(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The time-varying part as ``force(t_b, q, q̇)[:nu] = f[b] − L[b] @ [q[:nu]; q̇[:nu]]`` (no tooth
        separation; L = [K_u, D_u] of :meth:`linear_operator`) for many instants at once, on the sparsity
        pattern ``self._op_pattern`` (flat indices into (nu, 2nu)): (values (B, n_pattern), f (B, nu))."""
        if not hasattr(self, "_op_pattern"):
            self._pattern_setup()
        op = self._op
        t = np.atleast_1d(np.asarray(t, float))
        B, nu, nm, P = len(t), self._nu, len(self.k_mean), op["P"]
        s, sd = self.kin_array(t)
        th = self.omega * s
        c, sn = np.cos(th), np.sin(th)
        w = self.omega * sd
        one = np.ones(B)
        mono = np.stack([one, c, sn, c * c, c * sn, sn * sn, w * c, w * sn, w * c * c, w * c * sn, w * sn * sn], axis=1)
        b = np.stack([s, c - 1.0, sn, sd, -w * sn, w * c, one, c, sn], axis=1)
        x0 = b[:, :6] @ self._X6
        g = b @ self._G9
        if self._F.size:
            a = np.outer(s, self._F)
            r = np.hstack([np.cos(a), np.sin(a)]) @ self._Zr.T
            k = self.k_mean + r[:, :nm]
            keps = k * r[:, nm:2 * nm] + self.c_mesh * (sd[:, None] * r[:, 2 * nm:])
        else:
            k, keps = np.broadcast_to(self.k_mean, (B, nm)), np.zeros((B, nm))
        ku = k - self.k_const
        fix, rot = op["fix"], op["rot"]
        F = np.hstack([mono, ku[:, fix]])
        vals = F @ op["Cf"]
        Lx0 = (F[:, :, None] * b[:, None, :6]).reshape(B, -1) @ op["Cx"]
        wk = keps[:, fix] @ op["Wfix"]
        if len(rot):
            c0, c1 = op["win_coef"]
            win = (c0 + mono[:, 1:] @ c1).reshape(B, len(rot), P)
            c0, c1 = op["wd_coef"]
            wd = (c0 + mono[:, 1:] @ c1).reshape(B, len(rot), P)
            kr = ku[:, rot][:, :, None]
            cr = (self.c_mesh - self.c_const)[rot][None, :, None]
            EK = win[:, :, :, None] * (kr * win + cr * wd)[:, :, None, :]
            ED = cr[..., None] * win[:, :, :, None] * win[:, :, None, :]
            src = np.hstack([EK.reshape(B, -1), ED.reshape(B, -1)])
            vals += _batched_bincount(op["rot_pat"], src, len(op["pattern"]))
            Lx0 += _batched_bincount(op["rot_row"], src * x0[:, op["rot_col"]], nu)
            wk += _batched_bincount(op["cidx"], (win * keps[:, rot][:, :, None]).reshape(B, -1), nu)
        return vals, g - wk + Lx0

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


def _batched_bincount(idx: np.ndarray, w: np.ndarray, n: int) -> np.ndarray:
    """out[b, k] = Σ_{i: idx[i] = k} w[b, i] for every row b (one bincount for the batch)."""
    B = w.shape[0]
    full = (idx[None, :] + n * np.arange(B)[:, None]).ravel()
    return np.bincount(full, weights=w.ravel(), minlength=B * n).reshape(B, n)


def _const_in_inertial(el: Element, model_A, frames: np.ndarray, omega: float) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray]:
    """(is constant, K_in, C_in, F_in) of one element in Exudyn coordinates (checked at three angles)."""
    def U_in(s):
        U = el.U.copy()
        if el.U.shape[0] == 2 and el.frame == "fixed":
            rows = U[:, frames == 1]
            U[:, frames == 1] = rot(omega * s) @ rows   # carrier-frame bodies seen from a fixed-frame element
        return U @ model_A(s)

    T = 2 * math.pi / omega if omega else 1.0
    mats = []
    for s in (0.0, 0.173 * T, 0.611 * T):
        h = 1e-6 * T
        Ui = U_in(s)
        Ud = (U_in(s + h) - U_in(s - h)) / (2 * h)
        mats.append((Ui.T @ el.K @ Ui + Ui.T @ el.C @ Ud, Ui.T @ el.C @ Ui, Ui.T @ el.K @ el.offset))
    ok = True
    for m in mats[1:]:
        for a, b in zip(m, mats[0]):
            scale = max(np.abs(b).max(), 1e-300)
            if np.abs(a - b).max() > 1e-7 * scale:
                ok = False
    return ok, mats[0][0], mats[0][1], mats[0][2]


def build_inertial_model(system: LinearSystem, contact_loss: bool = False, speed_ratio=None,
                         carrier_bearings: str | None = None, all_in_user: bool = False) -> InertialModel:
    """``carrier_bearings`` (None: the system's own law) ``"paper"`` applies fixed-frame elements to
    carrier-frame coordinates as Eq. 5 does, ``"exact"`` with the exact law.
    ``all_in_user`` routes every element through the Python force (tests: C++ and Python paths agree)."""
    if carrier_bearings not in (None, "exact", "paper"):
        raise ValueError(f"carrier_bearings: {carrier_bearings!r}; choose exact or paper")
    tr = system.train
    if tr is None:
        raise ValueError("transient: the linear system carries no GearTrain (system.train is None)")
    lay = layout(system)
    n, ne, W_ = system.n, lay.ne, tr.carrier_speed
    probe = InertialModel.__new__(InertialModel)
    probe.system, probe.lay, probe.omega = system, lay, W_
    probe._A0, probe._Ac, probe._As = (probe._A_part(0.0, False), probe._A_part(0.0, True),
                                       probe._A_part(0.5 * math.pi, True))
    A_of = probe.A
    # frame flag of every linear DOF (1: carrier-frame body)
    frames = np.zeros(n)
    for b in tr.bodies:
        if b.frame == "carrier":
            for d in b.dofs:
                frames[system.index(f"{b.name}.{d}")] = 1.0
    Me = np.zeros((ne, ne))
    for b in tr.bodies:
        g = next(gr for gr in lay.groups if gr[0] == b.name)
        idx = g[2]
        if b.translation:
            Me[idx[0], idx[0]] = Me[idx[1], idx[1]] = b.mass
        if b.tilt:     # rigid3d: axial, tilt about H, tilt about V
            Me[idx[2], idx[2]] = b.mass
            Me[idx[3], idx[3]] = Me[idx[4], idx[4]] = b.inertia_transverse
        if b.torsion:
            Me[idx[-1], idx[-1]] = b.inertia
    Ke, Ce, Fe = np.zeros((ne, ne)), np.zeros((ne, ne)), np.zeros(ne)
    KR, CR, FR = np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
    if tr.case is not None:
        ci = lay.case_idx
        Me[np.ix_(ci, ci)] += tr.case.M
        Ke[np.ix_(ci, ci)] += tr.case.K
        Ce[np.ix_(ci, ci)] += tr.case.C
    # gravity along global −Y, load torques
    for b in tr.bodies:
        g = next(gr for gr in lay.groups if gr[0] == b.name)
        if b.translation:
            Fe[g[2][1]] -= b.mass * tr.gravity
    for ld in tr.loads:
        g = next(gr for gr in lay.groups if gr[0] == ld.body)
        Fe[g[2][-1]] += ld.torque
    if not tr.centrifugal:
        # the linear model leaves the centrifugal force out (literature form, mbs.lumped): the inertial
        # dynamics produce it, so cancel it here to integrate the same equations
        for b in tr.bodies:
            if b.frame == "carrier" and b.translation and np.any(b.center):
                h, v = system.index(f"{b.name}.H"), system.index(f"{b.name}.V")
                FR[[h, v]] -= rot(b.axis_angle).T @ (b.mass * W_ ** 2 * np.asarray(b.center, float))
    mesh_names = [m.name for m in system.meshes]
    k_const = np.zeros(len(mesh_names))
    c_const = np.zeros(len(mesh_names))
    split = {"constant": [], "rotating": []}
    for el in elements(system, carrier_bearings):
        ok, Kin, Cin, Fin = _const_in_inertial(el, A_of, frames, W_)
        mismatched = el.U.shape[0] == 2 and el.frame == "fixed" and np.any(el.U[:, frames == 1])
        if ok and not (all_in_user and not mismatched):
            Ke += Kin
            Ce += Cin
            Fe += Fin
            split["constant"].append(el.name)
            if el.name in mesh_names:
                j = mesh_names.index(el.name)
                k_const[j], c_const[j] = el.K[0, 0], el.C[0, 0]
            continue
        if el.name in mesh_names:   # the whole mesh force of a rotating mesh is in force()
            split["rotating"].append(el.name)
            continue
        if mismatched:
            raise NotImplementedError(f"transient: element {el.name!r} is a fixed-frame element on a carrier-frame "
                                      "body away from the centre; not supported")
        KR += el.U.T @ el.K @ el.U
        CR += el.U.T @ el.C @ el.U
        FR += el.U.T @ el.K @ el.offset
        split["rotating"].append(el.name)
    ms = system.meshes
    H = max((len(m.kappa) for m in ms), default=0)
    kappa = np.zeros((len(ms), H), complex)
    for j, m in enumerate(ms):
        kappa[j, :len(m.kappa)] = m.kappa
    ef, ea, ej = [], [], []
    for j, m in enumerate(ms):
        for f, a in zip(m.eps.freqs, m.eps.amps):
            ef.append(f)
            ea.append(a)
            ej.append(j)
    W = np.array([m.w for m in ms]).reshape(len(ms), n)
    return InertialModel(system, lay, Me, Ke, Ce, Fe, KR, CR, FR, W, k_const, c_const,
                         np.array([m.k_mean for m in ms]), np.array([m.c for m in ms]), kappa,
                         np.array([m.f_mesh for m in ms]), np.array(ef, float), np.array(ea, complex),
                         np.array(ej, int), W_, contact_loss, split, speed_ratio)
