"""The case condensed exactly inside Exudyn's generalized-α step (see :class:`CaseCondensation`).

Why: Exudyn evaluates ``ObjectGenericODE2`` matrices as triplets (≈ 4–8 ns per non-zero and
residual, the mass matrix included) and its sparse LU fills the dense case block; the coarse
default case (dense C from the isolator dashpots, arrow-shaped M, 382 DOFs) spent 95 % of the run
there, and no exact change of basis makes it sparse (the 54 isolator damping directions and the 14
bore DOFs couple to every mode through M or C).  The case is linear and only its 14 bore Y/Z DOFs
touch the gear train, so its other DOFs are advanced here with the SAME generalized-α formulas
(numpy, in their own modal basis, the damping as Rayleigh + rank 54 through the Woodbury
identity), and their reaction on the bores is the exact Schur complement of the step equations:
the discrete solution is the one of the full model to the Newton tolerance
(``tests/test_transient_full.py``).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..inertial import InertialModel


def ga_constants(rho_inf: float) -> dict:
    """Exudyn's generalized-α parameters (Arnold–Brüls form) from the spectral radius."""
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    g = 0.5 + af - am
    return {"alpha_m": am, "alpha_f": af, "gamma": g, "beta": 0.25 * (g + 0.5) ** 2}


class CaseCondensation:
    """The case DOFs that no element couples to the gear train (``w``), integrated exactly inside
    Exudyn's generalized-α step; Exudyn keeps the coupled DOFs (``u``, the bore Y/Z masters).

    Within one step Exudyn's iterate is q = q_p + δ, q̇ = q̇_p + γ'δ, q̈ = β'δ (predictor q_p, q̇_p;
    β' = (1−α_m)/(h²β(1−α_f)), γ' = γ/(hβ)).  The case is linear, so its w-rows
    M a + C v + K q − F = 0 give δ_w = −S_ww⁻¹(r_w + S_wu δ_u) with S = β'M + γ'C + K and r_w the
    w-residual at the predictor, and the w-columns of the u-rows become the affine force
    ``f_u = g + H (u − u_p)``, H = S_uw S_ww⁻¹ S_wu, g = −(C_uw v_pw + K_uw q_pw) + S_uw S_ww⁻¹ r_w:
    the Schur complement of the step equations, exact for any δ_u.  After each step the w-state is
    updated with Exudyn's own formulas (algorithmic accelerations included), so the discrete
    solution equals that of the full model to the Newton tolerance.  Per step, g is one product
    with constant matrices (R = S_uw S_ww⁻¹ folded in at build), and S_ww⁻¹ is applied once, when
    the step is closed: δ_w = −S_ww⁻¹ r_w(converged u) (:meth:`_finalize`).

    The w-DOFs are carried in their own modal coordinates (q_w = Φ η, ΦᵀM_wwΦ = I, ΦᵀK_wwΦ = Λ);
    when the case damping is Rayleigh plus a low-rank part (the isolator dashpots: rank 3 per
    isolator), C_ww = αI + βΛ + U D Uᵀ and S_ww⁻¹ is applied by the Woodbury identity, so a step
    costs O(n_w·rank) instead of two dense n_w² products (which are memory-bound at n_w ≈ 370).
    Otherwise the dense form is used.  Nothing is dropped in either form.

    Call protocol (Exudyn calls the force at the predictor first in every step, with the step's end
    time): a call with a new time starts a step (its u, u̇ are the predictor); the last call of a
    step carries the converged u.  ``begin_chunk`` before every ``SolveDynamic`` (Exudyn then
    computes initial accelerations: the force is the physical one, −(M_uw a_w + C_uw v_w + K_uw q_w)),
    ``end_chunk`` after it (closes the last step).

    Linear protocol (``case_force="linear"``, the default with ``mode="prestep"``): the affine force
    is a linear ``ObjectGenericODE2`` on the bore node with the constant stiffness −H (so that
    f = f_c − (−H) u = f_c + H u) and the force vector f_c = g − H u_p set ONCE per step by the
    prestep function, so the Newton iterations run in C++.  That needs Exudyn's u-predictor before
    the step: :meth:`prestep_linear` replicates it from the u-state X_u = [u, u̇, ü, a_alg] (Exudyn's
    coordinates, without reference values) with the same Cp, kf as the w-state; X_u is taken from
    Exudyn at the first step of a chunk (u, u̇ and the initial accelerations Exudyn just computed,
    a_alg = ü as Exudyn restarts) and afterwards advanced from δ_u = u_converged − u_p, u_converged
    read from ``systemData`` at the next prestep (which also finalises the w-state).
    """

    def __init__(self, model: InertialModel, h: float, rho_inf: float, u_idx, w_idx, qe0, ve0, ae0):
        """``h`` the fixed step [s], ``rho_inf`` the spectral radius; ``u_idx``, ``w_idx`` the coupled and
        condensed case DOFs (model indices); ``qe0``, ``ve0``, ``ae0`` the initial state in Exudyn
        coordinates (m, rad; per s; per s²)."""
        ga = ga_constants(rho_inf)
        self.h, self.rho_inf = h, rho_inf
        am, af, g, b = ga["alpha_m"], ga["alpha_f"], ga["gamma"], ga["beta"]
        self.bp = bp = (1.0 - am) / (h * h * b * (1.0 - af))
        self.gp = gp = g / (h * b)
        self.u_idx, self.w_idx = np.asarray(u_idx, int), np.asarray(w_idx, int)
        u, w = self.u_idx, self.w_idx
        M, K, C = model.Me, model.Ke, model.Ce
        lam, Phi = sla.eigh(K[np.ix_(w, w)], M[np.ix_(w, w)])
        self.Phi = Phi
        self.PhiTM = Phi.T @ M[np.ix_(w, w)]          # η = ΦᵀM_ww q_w
        Cww = Phi.T @ C[np.ix_(w, w)] @ Phi
        Xwu = {k: Phi.T @ A[np.ix_(w, u)] for k, A in (("M", M), ("C", C), ("K", K))}
        Xuw = {k: A[np.ix_(u, w)] @ Phi for k, A in (("M", M), ("C", C), ("K", K))}
        self.lam = lam
        self.Suw = np.ascontiguousarray(bp * Xuw["M"] + gp * Xuw["C"] + Xuw["K"])
        V, ev = self._set_ww_solver(model, Cww, bp * Xwu["M"] + gp * Xwu["C"] + Xwu["K"])
        self.H = self.Suw @ self.Q
        self._set_step_force(model, Xwu, Xuw, V, ev)
        # the w-rows at the converged u: M_wu ü + C_wu u̇ + K_wu u (ü = β'δ_u, u̇ = u̇_p + γ'δ_u)
        self.Awu3 = np.ascontiguousarray(np.hstack([Xwu["M"], Xwu["C"], Xwu["K"]]))
        self.Muw = Xuw["M"]
        self.Au_qv = np.ascontiguousarray(np.hstack([Xuw["K"], Xuw["C"]]))         # on [q_pw, v_pw]
        self._set_predictor(ga)
        n = len(w)
        self.X = np.vstack([self.PhiTM @ qe0[w], self.PhiTM @ ve0[w], self.PhiTM @ ae0[w], self.PhiTM @ ae0[w]])
        self.base = np.zeros((4, n))
        self.t_step = None
        self.pending = False
        self.initial_mode = False
        self.u_last = None
        self.Xu = None                 # linear protocol: u-state [u, u̇, ü, a_alg] (4 × n_u) at a chunk start
        self.record_t, self.record_x = [], []

    def _set_ww_solver(self, model: InertialModel, Cww: np.ndarray, Sw_wu: np.ndarray):
        """S_ww⁻¹ (:meth:`_solve`) and Q = S_ww⁻¹ S_wu: by the Woodbury identity when the modal damping
        is diag(α + βλ) plus a low rank (at most n_w/3), densely otherwise; returns that low-rank part
        (V (n_w, r), ev (r,))."""
        bp, gp, lam = self.bp, self.gp, self.lam
        n = len(lam)
        r, ab, ev, V = _damping_split(model, Cww, lam)
        self.low_rank = None
        if r <= n // 3:
            c_diag = ab[0] + ab[1] * lam
            s = bp + gp * c_diag + lam                     # S_ww = diag(s) + γ' V diag(ev) Vᵀ
            Us = V / s[:, None]
            cap = np.diag(1.0 / (gp * ev)) + V.T @ Us if r else np.zeros((0, 0))
            cap_inv = np.linalg.inv(cap) if r else cap
            # step form (see _finalize): a − cap⁻¹(Usᵀr + UsᵀV a) = M3 [Vᵀv_p; Vᵀ(s⁻¹∘r)], a = ev∘(Vᵀv_p)
            M3 = np.hstack([np.diag(ev) - cap_inv @ (Us.T @ V) @ np.diag(ev), -cap_inv]) if r else None
            self.low_rank = dict(c=c_diag, V=np.ascontiguousarray(V), ev=ev, s_inv=1.0 / s,
                                 Us=np.ascontiguousarray(Us), cap_inv=cap_inv, M3=M3, Bt=np.zeros((2, n)))
            self.Q = self._solve(Sw_wu)
        else:
            Sww = bp * np.eye(n) + gp * Cww + np.diag(lam)
            self.Sinv = np.linalg.inv(Sww)
            self.Cww = Cww
            self.Q = self.Sinv @ Sw_wu
        return V, ev

    def _set_step_force(self, model: InertialModel, Xwu: dict, Xuw: dict, V: np.ndarray, ev: np.ndarray):
        """The step's force at the predictor, g = R r_p − (K_uw q_pw + C_uw v_pw) with R = S_uw S_ww⁻¹ and
        r_p = Λ q_pw + C_ww v_pw + C_wu v_pu + K_wu u_p − F_w, folded into constant matrices once:
        g = G [q_pw; v_pw] + G_u [v_pu; u_p] + g_0 (one 14 × 2n product per step; the S_ww⁻¹ solve
        of the w-update is done once, at the end of the step, with the converged u: _finalize)."""
        lam, lr = self.lam, self.low_rank
        if lr is not None:   # S_ww = diag(s) + γ' V diag(ev) Vᵀ is symmetric
            R = self._solve(np.ascontiguousarray(self.Suw.T)).T
            RC = R * lr["c"] + ((R @ V) * ev) @ V.T
        else:
            R = self.Suw @ self.Sinv
            RC = R @ self.Cww
        Awu = np.hstack([Xwu["C"], Xwu["K"]])
        self.G = np.ascontiguousarray(np.hstack([R * lam - Xuw["K"], RC - Xuw["C"]]))   # on [q_pw, v_pw]
        self.Gu = R @ Awu                                                                # on [v_pu, u_p]
        self.Fw = self.Phi.T @ model.Fe[self.w_idx]
        self.g0 = -R @ self.Fw

    def _set_predictor(self, ga: dict):
        """Exudyn's predictor as matrices on the state X = [q, v, a, a_alg]."""
        h, bp, gp = self.h, self.bp, self.gp
        am, af, g, b = ga["alpha_m"], ga["alpha_f"], ga["gamma"], ga["beta"]
        self.cf = (1.0 - af) / (1.0 - am)
        # predictor rows [q_p, v_p, a_alg*] = Cp @ X, X = [q, v, a, a_alg] (modal w-state)
        k1, k2 = af / (1.0 - am), -am / (1.0 - am)
        self.Cp = np.array([[1.0, h, h * h * b * k1, h * h * (0.5 - b) + h * h * b * k2],
                            [0.0, 1.0, h * g * k1, h * (1.0 - g) + h * g * k2],
                            [0.0, 0.0, k1, k2]])
        self.kf = np.array([1.0, gp, bp, self.cf * bp])     # X_{n+1} = [q_p, v_p, 0, a_alg*] + kf ⊗ δ_w
        # next predictor from the last one: Cp [P_0, P_1, 0, P_2] + (Cp kf) ⊗ δ
        self.Cp3 = np.ascontiguousarray(self.Cp[:, [0, 1, 3]])
        self.cpk = self.Cp @ self.kf

    def _solve(self, r):
        """S_ww⁻¹ r (vector or matrix) in the modal basis."""
        lr = self.low_rank
        if lr is None:
            return self.Sinv @ r
        x = lr["s_inv"] * r if r.ndim == 1 else lr["s_inv"][:, None] * r
        if len(lr["ev"]):
            x = x - lr["Us"] @ (lr["cap_inv"] @ (lr["Us"].T @ r))
        return x

    # -- Exudyn side -------------------------------------------------------------------------
    def force(self, t: float, qu, vu) -> np.ndarray:
        qu = np.asarray(qu, float)
        if self.initial_mode:
            if t == self.t_step:
                X = self.X
                return -(self.Muw @ X[2] + self.Au_qv @ X[:2].ravel())
            self.initial_mode = False
        if t != self.t_step:
            if self.pending:
                self._finalize()
            self._predict(t, qu, np.asarray(vu, float))
        self.u_last = qu
        return self.g + self.H @ (qu - self.up)

    def begin_chunk(self, t0: float):
        if self.pending:
            self._finalize()
        self.t_step = t0
        self.initial_mode = True
        self.X[3] = self.X[2]          # Exudyn restarts with algorithmic = initial accelerations
        self._record(t0)

    def end_chunk(self, u_converged=None):
        if self.pending:
            if u_converged is not None:
                self.u_last = np.asarray(u_converged, float)
            self._finalize()
        self.Xu = None

    # -- linear protocol (constant stiffness −H, force vector per step) ----------------------
    def initial_force_vector(self, u0) -> np.ndarray:
        """f_c for Exudyn's initial accelerations at a chunk start: f_c + H u0 = the physical force
        −(M_uw a_w + C_uw v_w + K_uw q_w) of the w-state."""
        X = self.X
        return -(self.Muw @ X[2] + self.Au_qv @ X[:2].ravel()) - self.H @ np.asarray(u0, float)

    def prestep_linear(self, t: float, qu, vu, au) -> np.ndarray:
        """At the start of the step ending at ``t``; qu (and at a chunk's first step vu, au) is
        Exudyn's converged state of the last step.  Closes the last step (w-state from the converged
        u, u-state from δ_u), predicts the new one and returns its force vector g − H u_p."""
        qu = np.asarray(qu, float)
        if self.Xu is None:             # first step of a chunk: Exudyn's (initial) state, a_alg = ü
            a = np.asarray(au, float)
            self.Xu = np.vstack([qu, np.asarray(vu, float), a, a])
            self.initial_mode = False
            Pu = self.Cp @ self.Xu                         # [u_p, u̇_p, a_alg*]
        else:                           # X_u = [P_0, P_1, 0, P_2] + kf ⊗ δ_u, then its predictor
            du = qu - self.up
            self.u_last = qu
            self._finalize()
            Pu = self.Cp3 @ self.Pu
            Pu += np.multiply.outer(self.cpk, du)
        self.Pu = Pu
        self._predict(t, Pu[0], Pu[1])
        return self.g - self.H @ Pu[0]

    # -- the w-state (modal coordinates) -----------------------------------------------------
    def _predict(self, t, up, vpu):
        P = self.Cp @ self.X                               # [q_p, v_p, a_alg*]
        self.g = self.G @ P[:2].ravel() + self.Gu @ np.concatenate((vpu, up)) + self.g0
        self.P = P
        self.up, self.vpu = up, vpu
        self.t_step = t
        self.pending = True

    def _finalize(self):
        """δ_w = −S_ww⁻¹ r_w at the converged u (the w-rows of the step equations at δ_w = 0):
        r_w = Λ q_pw + C_ww v_pw − F_w + M_wu ü + C_wu u̇ + K_wu u.  Equal to −(S_ww⁻¹ r_p + Q δ_u)."""
        du = self.u_last - self.up
        P = self.P
        qp, vp = P[0], P[1]
        r = self.Awu3 @ np.concatenate((self.bp * du, self.vpu + self.gp * du, self.u_last)) + self.lam * qp - self.Fw
        lr = self.low_rank
        if lr is None:
            y = self.Sinv @ (r + self.Cww @ vp)
        else:
            # C_ww v_p = c∘v_p + V a, a = ev∘(Vᵀv_p); S⁻¹(r + V a) = s⁻¹∘r + Us (a − cap⁻¹ Usᵀ(r + V a))
            # with Us = s⁻¹∘V: V is read twice per step (memory-bound), the r×r algebra is one M3
            r += lr["c"] * vp
            if lr["M3"] is None:
                y = lr["s_inv"] * r
            else:
                Bt = lr["Bt"]
                Bt[0] = vp
                np.multiply(lr["s_inv"], r, out=Bt[1])
                y = lr["s_inv"] * (r + lr["V"] @ (lr["M3"] @ (Bt @ lr["V"]).ravel()))
        dw = -y
        base = self.base
        base[:2] = self.P[:2]
        base[3] = self.P[2]
        self.X = base + np.multiply.outer(self.kf, dw)
        self.pending = False
        self._record(self.t_step)

    def _record(self, t):
        if self.record_t and self.record_t[-1] == t:
            self.record_x[-1] = self.X[:2]
            return
        self.record_t.append(t)
        self.record_x.append(self.X[:2])        # X is replaced, never modified in place

    def take_records(self):
        """(t, q_w, q̇_w) of the steps since the last call, in the case's own coordinates."""
        t, x = np.array(self.record_t), np.array(self.record_x)
        self.record_t, self.record_x = self.record_t[-1:], self.record_x[-1:]
        return t, self.Phi @ x[:, 0].T, self.Phi @ x[:, 1].T


def _damping_split(model: InertialModel, Cww: np.ndarray, lam: np.ndarray):
    """(rank r, (α, β), ev (r,), V (n_w, r)) of the split C_ww = diag(α + βλ) + V diag(ev) Vᵀ of the
    smallest rank over the candidates of :func:`_rayleigh_candidates`."""
    best = None
    for ab in _rayleigh_candidates(model, Cww, lam):
        R = Cww - np.diag(ab[0] + ab[1] * lam)
        ev, V = np.linalg.eigh(0.5 * (R + R.T))
        keep = np.abs(ev) > 1e-12 * max(np.abs(Cww).max(), 1e-300)
        if best is None or keep.sum() < best[0]:
            best = (int(keep.sum()), ab, ev[keep], V[:, keep])
    return best


def _rayleigh_candidates(model: InertialModel, Cww: np.ndarray, lam: np.ndarray):
    """(α, β) pairs for the split C_ww = αI + βΛ + (low rank): the case's stated Rayleigh
    coefficients, a least-squares fit (exact when C is pure Rayleigh damping) and none."""
    out = [(0.0, 0.0)]
    case = model.system.train.case
    ab = (getattr(case, "provenance", None) or {}).get("rayleigh_alpha_beta")
    if ab is not None and len(ab) == 2:
        out.append((float(ab[0]), float(ab[1])))
    A = np.column_stack([np.ones_like(lam), lam])
    fit = np.linalg.lstsq(A, np.diag(Cww), rcond=None)[0]
    out.append((float(fit[0]), float(fit[1])))
    return out
