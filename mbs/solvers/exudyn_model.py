"""Exudyn model of the gear train in the inertial frame (built from an :class:`InertialModel`).

Items (names, not handles, in everything public):

* every member with torsion and translation: ``NodeRigidBody2D`` + ``ObjectRigidBody2D``
  (mass, polar inertia; X, Y global with the plane's H = global Z first, φ absolute); a member
  that tilts (the carrier, held at two journals): ``NodeRigidBodyRxyz`` + ``ObjectRigidBody``
  (Exudyn frame x = H, y = V, z = −X axial; ψ0, ψ1 fixed-frame tilts, ψ2 the spin), so its
  gyroscopic moments come from Exudyn's 3D rigid-body dynamics, not from the linear model's G;
* torsion-only members (floating couplings g1, f1, g2, f2): ``NodeGenericODE2`` (φ),
  their inertia in the coupling object's mass matrix;
* the case superelement (if any): ``NodeGenericODE2`` over its named DOFs; with
  ``condense_case`` (the default for generalized-α) only over the DOFs an element couples to
  the gear train (the bore Y, Z masters), see :class:`CaseCondensation`;
* ``case_superelement``: ``ObjectGenericODE2`` with the case's M, K, C on its node (the bore
  block only when condensed);
* ``gear_train_couplings``: ONE ``ObjectGenericODE2`` over all nodes with the constant stiffness
  and damping (fixed-frame meshes' mean stiffness, journal bearings with the housing as
  reference, supports, torsion springs) as sparse C++ matrices, gravity and load torques as its
  force vector;
* ``time_varying_couplings``: ONE ``ObjectGenericODE2`` over the body nodes (and the condensed
  case's bore node) carrying every time-varying term (k(t), errors), the carrier-frame elements
  (differential meshes and planet bearings, whose frames turn) and the condensed case's force on
  its bores, either as one ``forceUserFunction`` with its exact ``jacobianUserFunction``
  (``mode="force"``, needed for tooth separation) or as a linear element whose K, D, f are set
  once per step by a ``PreStepUserFunction`` (``mode="prestep"``, K and D from sparse triplets
  prepared for 64 steps at a time);
* ``condensed_case`` (prestep mode): the condensed case's force on its bores, g + H (u − u_p), as
  a linear element with the constant stiffness −H and the force vector g − H u_p set in the SAME
  prestep call, from Exudyn's u-predictor replicated there (``case_force="linear"``), so no Python
  runs inside the Newton iterations; ``case_force="user"`` keeps it as a force user function
  called every Newton iteration (the reference form).

Why the case is condensed: Exudyn evaluates ``ObjectGenericODE2`` matrices as triplets (≈ 4–8 ns
per non-zero and residual, the mass matrix included) and its sparse LU fills the dense case block;
the coarse default case (dense C from the isolator dashpots, arrow-shaped M, 382 DOFs) cost
≈ 4.5 ms/step that way, 95 % of the run, and no exact change of basis makes it sparse (the 54
isolator damping directions and the 14 bore DOFs couple to every mode through M or C).  The case
is linear and only its 14 bore Y/Z DOFs touch the gear train, so its other DOFs are advanced here
with the SAME generalized-α formulas (numpy, in their own modal basis, the damping as Rayleigh +
rank 54 through the Woodbury identity), and their reaction on the bores is the exact Schur
complement of the step equations: the discrete solution is the one of the full model to the Newton
tolerance (``tests/test_transient_full.py``), for ≈ 40 µs/step of numpy.

Trap 1 of the project's Exudyn notes: user functions + multithreading are silently wrong, so
``numberOfThreads = 1`` is set here and nowhere overridden.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .inertial import InertialModel

SHOW_HINTS = False
SPARSE = True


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
        import scipy.linalg as sla
        ga = ga_constants(rho_inf)
        self.h, self.ga, self.rho_inf = h, ga, rho_inf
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
        # damping of the w-block: diag(α + βλ) + U D Uᵀ of the smallest rank found
        self.low_rank = None
        n = len(w)
        best = None
        for ab in _rayleigh_candidates(model, Cww, lam):
            R = Cww - np.diag(ab[0] + ab[1] * lam)
            ev, V = np.linalg.eigh(0.5 * (R + R.T))
            keep = np.abs(ev) > 1e-12 * max(np.abs(Cww).max(), 1e-300)
            if best is None or keep.sum() < best[0]:
                best = (int(keep.sum()), ab, ev[keep], V[:, keep])
        r, ab, ev, V = best
        Sw_wu = bp * Xwu["M"] + gp * Xwu["C"] + Xwu["K"]
        self.Suw = np.ascontiguousarray(bp * Xuw["M"] + gp * Xuw["C"] + Xuw["K"])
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
        self.H = self.Suw @ self.Q
        # the step's force at the predictor, g = R r_p − (K_uw q_pw + C_uw v_pw) with R = S_uw S_ww⁻¹ and
        # r_p = Λ q_pw + C_ww v_pw + C_wu v_pu + K_wu u_p − F_w, folded into constant matrices once:
        # g = G [q_pw; v_pw] + G_u [v_pu; u_p] + g_0 (one 14 × 2n product per step; the S_ww⁻¹ solve
        # of the w-update is done once, at the end of the step, with the converged u: _finalize)
        if self.low_rank is not None:   # S_ww = diag(s) + γ' V diag(ev) Vᵀ is symmetric
            R = self._solve(np.ascontiguousarray(self.Suw.T)).T
            RC = R * self.low_rank["c"] + ((R @ V) * ev) @ V.T
        else:
            R = self.Suw @ self.Sinv
            RC = R @ self.Cww
        Awu = np.hstack([Xwu["C"], Xwu["K"]])
        self.G = np.ascontiguousarray(np.hstack([R * lam - Xuw["K"], RC - Xuw["C"]]))   # on [q_pw, v_pw]
        self.Gu = R @ Awu                                                                # on [v_pu, u_p]
        self.Fw = Phi.T @ model.Fe[w]
        self.g0 = -R @ self.Fw
        # the w-rows at the converged u: M_wu ü + C_wu u̇ + K_wu u (ü = β'δ_u, u̇ = u̇_p + γ'δ_u)
        self.Awu3 = np.ascontiguousarray(np.hstack([Xwu["M"], Xwu["C"], Xwu["K"]]))
        self.damping_rank = r
        self.Muw = Xuw["M"]
        self.cf = (1.0 - af) / (1.0 - am)
        # predictor rows [q_p, v_p, a_alg*] = Cp @ X, X = [q, v, a, a_alg] (modal w-state)
        k1, k2 = af / (1.0 - am), -am / (1.0 - am)
        self.Cp = np.array([[1.0, h, h * h * b * k1, h * h * (0.5 - b) + h * h * b * k2],
                            [0.0, 1.0, h * g * k1, h * (1.0 - g) + h * g * k2],
                            [0.0, 0.0, k1, k2]])
        self.kf = np.array([1.0, gp, bp, self.cf * bp])     # X_{n+1} = [q_p, v_p, 0, a_alg*] + kf ⊗ δ_w
        self.Au_qv = np.ascontiguousarray(np.hstack([Xuw["K"], Xuw["C"]]))         # on [q_pw, v_pw]
        self.X = np.vstack([self.PhiTM @ qe0[w], self.PhiTM @ ve0[w], self.PhiTM @ ae0[w], self.PhiTM @ ae0[w]])
        self.base = np.zeros((4, n))
        self.t_step = None
        self.pending = False
        self.initial_mode = False
        self.u_last = None
        self.Xu = None                 # linear protocol: u-state [u, u̇, ü, a_alg] (4 × n_u) at a chunk start
        # next predictor from the last one: Cp [P_0, P_1, 0, P_2] + (Cp kf) ⊗ δ
        self.Cp3 = np.ascontiguousarray(self.Cp[:, [0, 1, 3]])
        self.cpk = self.Cp @ self.kf
        self.record_t, self.record_x = [], []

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


class OperatorTable:
    """The time-varying part as ``f(t) − L(t)·[q; q̇]`` (:meth:`InertialModel.operator_values`) on
    Exudyn's step grid t_k = t0 + k·(t_end − t0)/n (exactly the times Exudyn passes), evaluated for
    ``block`` steps at a time; off-grid times are evaluated directly.  One Newton call then costs one
    (nu × 2nu) product instead of the per-call operator assembly.

    For the prestep mode the block also carries the stiffness and damping parts as Exudyn sparse
    triplets (row, column, value) per step (:meth:`triplets`): a fresh
    ``MatrixContainer`` is then filled from a ready array (≈ 2 µs) instead of scanning the dense
    (nu × nu) matrix (≈ 4–7 µs), twice per step.  Zero values stay in (harmless in a sum of
    triplets).  The (block, n, 3) arrays are allocated once with their rows and columns and only
    their values are rewritten per block: the container copies its triplets, so reusing OUR array
    is safe (unlike refilling a container the object holds)."""

    def __init__(self, model: InertialModel, block: int = 64):
        self.model, self.B = model, block
        nu = model._nu
        model.operator_values(np.zeros(1))
        self.pat = model._op_pattern
        self.L = np.zeros((nu, 2 * nu))
        self._Lflat = self.L.reshape(-1)
        self.f = np.zeros(nu)
        self.t = np.nan
        self.grid = None
        self.k0, self.vals, self.fb = 0, None, None
        p = np.asarray(self.pat)
        if len(np.unique(p)) != len(p):
            raise AssertionError("operator pattern with repeated entries (triplets would sum them)")
        row, col = p // (2 * nu), p % (2 * nu)
        self._iK, self._iD = np.flatnonzero(col < nu), np.flatnonzero(col >= nu)
        self._rcK = np.column_stack([row[self._iK], col[self._iK]]).astype(float)
        self._rcD = np.column_stack([row[self._iD], col[self._iD] - nu]).astype(float)
        self._tK = np.empty((block, len(self._iK), 3))
        self._tD = np.empty((block, len(self._iD), 3))
        self._tK[:, :, :2] = self._rcK
        self._tD[:, :, :2] = self._rcD
        self._t_block = None       # k0 of the block whose values are in _tK, _tD

    def set_grid(self, t0: float, t_end: float, n: int):
        self.grid = (t0, (t_end - t0) / n, n)
        self.vals = None

    def at(self, t: float):
        if t == self.t:
            return
        v = None
        if self.grid is not None:
            t0, hh, n = self.grid
            k = int(round((t - t0) / hh))
            if 0 <= k <= n and t0 + k * hh == t:
                if self.vals is None or not (self.k0 <= k < self.k0 + len(self.fb)):
                    kk = np.arange(k, min(k + self.B, n + 1))
                    self.vals, self.fb = self.model.operator_values(t0 + kk * hh)
                    self.k0 = k
                    self._t_block = None
                v, f = self.vals[k - self.k0], self.fb[k - self.k0]
                self._kk = k - self.k0
        if v is None:
            v, f = self.model.operator_values(np.array([t]))
            v, f = v[0], f[0]
            self._kk = None
        self._v = v
        self._Lflat[self.pat] = v
        self.f = f
        self.t = t

    def triplets(self, t: float):
        """(K, D) at ``t`` as (n, 3) arrays of Exudyn sparse triplets, built for a block at a time."""
        self.at(t)
        if self._kk is None:
            v = self._v
            return (np.column_stack([self._rcK, v[self._iK]]), np.column_stack([self._rcD, v[self._iD]]))
        if self._t_block != self.k0:
            B = len(self.vals)
            self._tK[:B, :, 2] = self.vals[:, self._iK]
            self._tD[:B, :, 2] = self.vals[:, self._iD]
            self._t_block = self.k0
        return self._tK[self._kk], self._tD[self._kk]


@dataclass
class ExudynModel:
    SC: object
    mbs: object
    model: InertialModel
    node_names: list
    node_coords: list              # exudyn coordinate indices of each node (model.lay order)
    sensors: list                  # (name, coords sensor, velocities sensor, coordinate indices)
    coupling: int                  # object number of the coupling GenericODE2
    user_functions: bool
    condensed: CaseCondensation | None = None
    table: OperatorTable | None = None
    info: dict = field(default_factory=dict)
    case_object: int | None = None     # condensed case as a linear element (its force vector set per step)
    case_slice: slice | None = None    # its Exudyn ODE2 coordinates


def case_split(model: InertialModel) -> tuple[np.ndarray, np.ndarray]:
    """(u, w): Exudyn indices of the case DOFs that an element couples to anything outside the case
    (mass, stiffness, damping, forces of the time-varying part), and of the rest."""
    ci = np.asarray(model.lay.case_idx, int)
    if not len(ci):
        return ci, ci
    other = np.setdiff1d(np.arange(model.lay.ne), ci)
    touch = np.zeros(len(ci), bool)
    for A in (model.Me, model.Ke, model.Ce):
        touch |= np.any(A[np.ix_(ci, other)] != 0, axis=1) | np.any(A[np.ix_(other, ci)] != 0, axis=0)
    return ci[touch], ci[~touch]


def initial_accelerations(model: InertialModel, t: float, qe: np.ndarray, ve: np.ndarray) -> np.ndarray:
    """Me q̈ = total force at (t, qe, q̇e): the accelerations Exudyn computes at a start."""
    return np.linalg.solve(model.Me, model.total_force(t, qe, ve))


def build_exudyn(model: InertialModel, qe0: np.ndarray, ve0: np.ndarray, user_functions: bool = True,
                 mode: str = "force", step: float | None = None, condense_case: bool | None = None,
                 rho_inf: float = 0.9, case_force: str | None = None) -> ExudynModel:
    """Build the Exudyn system; ``user_functions=False`` leaves the time-varying part out
    (only valid for a model without it: used to prove the user function changes nothing).

    ``mode = "force"``: one vectorised ``forceUserFunction`` (+ Jacobian), called every Newton
    iteration; needed for tooth separation.  ``mode = "prestep"``: the time-varying part is
    linear in the coordinates, so it is a second ``ObjectGenericODE2`` on the body block whose
    stiffness, damping and force are set once per step (at the step's end time t + ``step``,
    where generalized-α enforces equilibrium) by ONE ``PreStepUserFunction``; the Newton
    iterations then run without Python (except for a condensed case).

    ``condense_case`` (default: when there is a case and ``step`` is given): see
    :class:`CaseCondensation`; valid for the generalized-α integrator with spectral radius
    ``rho_inf`` and the fixed step ``step`` only.  How the condensed case's force enters without the
    force-mode user function (``case_force``): ``"linear"`` (default) a linear ``ObjectGenericODE2``
    with the constant stiffness −H and its force vector set in the one prestep call (Exudyn's
    u-predictor replicated there, :meth:`CaseCondensation.prestep_linear`: no Python in the Newton
    iterations); ``"user"`` its own ``forceUserFunction`` + Jacobian, called every Newton iteration
    (the earlier path, kept as the reference)."""
    import exudyn as exu
    from exudyn.itemInterface import (NodeGenericODE2, NodeRigidBody2D, NodeRigidBodyRxyz, ObjectGenericODE2,
                                      ObjectRigidBody, ObjectRigidBody2D, SensorNode, VNodeRigidBody2D,
                                      VNodeRigidBodyRxyz, VObjectGenericODE2, VObjectRigidBody, VObjectRigidBody2D)
    if not user_functions and (np.any(model.KR) or np.any(model.CR) or np.any(model.FR) or model.kappa.any()
                               or model.err_a.any() or np.any(model.k_const != model.k_mean)
                               or np.any(model.c_const != model.c_mesh) or model.contact_loss):
        raise ValueError("build_exudyn(user_functions=False): the model has time-varying or carrier-frame terms")
    if mode not in ("force", "prestep"):
        raise ValueError(f"build_exudyn: mode {mode!r}; choose force or prestep")
    if case_force is None:
        case_force = "linear"
    if case_force not in ("linear", "user"):
        raise ValueError(f"build_exudyn: case_force {case_force!r}; choose linear or user")
    if mode == "prestep" and (model.contact_loss or step is None):
        raise ValueError("build_exudyn: prestep mode needs the step size and no tooth separation")
    lay = model.lay
    ref = lay.ref
    nu = model._nu
    case = model.system.train.case
    u_idx, w_idx = case_split(model)
    if condense_case is None:
        condense_case = case is not None and step is not None and len(w_idx) > 0 and nu < lay.ne
    if condense_case and (step is None or nu == lay.ne or not len(w_idx)):
        raise ValueError("build_exudyn: condense_case needs the step size, a case with uncoupled DOFs and no "
                         "time-varying term on the case")
    cc = None
    if condense_case:
        ae0 = initial_accelerations(model, 0.0, qe0, ve0)
        cc = CaseCondensation(model, step, rho_inf, u_idx, w_idx, qe0, ve0, ae0)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes, names, coords = [], [], []
    Mc = model.Me.copy()
    for name, kind, idx, _lin in lay.groups:
        if name == "case" and condense_case:
            idx = list(u_idx)
        if kind == "rigid2d":
            n = mbs.AddNode(NodeRigidBody2D(name=f"node_{name}", referenceCoordinates=list(ref[idx]),
                                            initialCoordinates=list(qe0[idx]), initialVelocities=list(ve0[idx]),
                                            visualization=VNodeRigidBody2D(show=False)))
            body = model.system.train.body(name)
            mbs.AddObject(ObjectRigidBody2D(name=f"body_{name}", nodeNumber=n, mass=body.mass,
                                            inertia=body.inertia, visualization=VObjectRigidBody2D(show=False)))
            Mc[np.ix_(idx, idx)] = 0.0
        elif kind == "rigid3d":
            # Tait-Bryan x-y-z with the spin last: ψ0, ψ1 are fixed-frame tilts about H, V (small), ψ2 the spin;
            # Exudyn's rigid-body dynamics then supply the gyroscopic moments the linear model writes as G, Kω
            n = mbs.AddNode(NodeRigidBodyRxyz(name=f"node_{name}", referenceCoordinates=list(ref[idx]),
                                              initialCoordinates=list(qe0[idx]), initialVelocities=list(ve0[idx]),
                                              visualization=VNodeRigidBodyRxyz(show=False)))
            body = model.system.train.body(name)
            Id = body.inertia_transverse
            mbs.AddObject(ObjectRigidBody(name=f"body_{name}", nodeNumber=n, mass=body.mass,
                                          inertia=[Id, Id, body.inertia, 0.0, 0.0, 0.0],
                                          visualization=VObjectRigidBody(show=False)))
            Mc[np.ix_(idx, idx)] = 0.0
        else:
            n = mbs.AddNode(NodeGenericODE2(name=f"node_{name}", referenceCoordinates=list(ref[idx]),
                                            initialCoordinates=list(qe0[idx]), initialCoordinates_t=list(ve0[idx]),
                                            numberOfODE2Coordinates=len(idx)))
        nodes.append(n)
        names.append(name)
        coords.append(list(idx))
    ex = np.array([i for c in coords for i in c], int)     # Exudyn coordinate -> model index
    if not condense_case and not np.array_equal(ex, np.arange(lay.ne)):
        raise AssertionError("exudyn coordinate order differs from the inertial model's layout")
    if np.any(ex[:nu] != np.arange(nu)):
        raise AssertionError("the body coordinates must lead the Exudyn coordinates")

    def mc(a):   # sparse triplets in C++
        m = exu.MatrixContainer()
        m.SetWithDenseMatrix(np.asarray(a, float), useDenseMatrix=not SPARSE)
        return m

    def mc_triplets(trip):   # (n, 3) array of (row, column, value) of an (nu × nu) matrix
        m = exu.MatrixContainer()
        m.SetWithSparseMatrix(trip, numberOfRows=nu, numberOfColumns=nu, useDenseMatrix=not SPARSE)
        return m

    Kc, Cc = model.Ke.copy(), model.Ce.copy()
    if case is not None:   # the case superelement as its own object (its M, K, C on its node)
        ci = lay.case_idx
        Mc[np.ix_(ci, ci)] -= case.M
        Kc[np.ix_(ci, ci)] -= case.K
        Cc[np.ix_(ci, ci)] -= case.C
        cl = np.searchsorted(ci, u_idx) if condense_case else np.arange(len(ci))
        mbs.AddObject(ObjectGenericODE2(name="case_superelement", nodeNumbers=[nodes[-1]],
                                        massMatrix=mc(case.M[np.ix_(cl, cl)]), stiffnessMatrix=mc(case.K[np.ix_(cl, cl)]),
                                        dampingMatrix=mc(case.C[np.ix_(cl, cl)]),
                                        visualization=VObjectGenericODE2(show=False)))
    if condense_case:   # the w-block lives in CaseCondensation; nothing outside the case may touch it
        for A in (Mc, Kc, Cc):
            if np.any(A[w_idx]) or np.any(A[:, w_idx]):
                raise AssertionError("condensed case DOFs are coupled outside the case")
    X = np.ix_(ex, ex)
    obj = mbs.AddObject(ObjectGenericODE2(name="gear_train_couplings", nodeNumbers=nodes, massMatrix=mc(Mc[X]),
                                          stiffnessMatrix=mc(Kc[X]), dampingMatrix=mc(Cc[X]),
                                          forceVector=list(model.Fe[ex]), visualization=VObjectGenericODE2(show=False)))
    # the time-varying part on the body block (the leading nu coordinates; the case only when an
    # Eq. 5 journal ties a carrier-frame element to it), plus the condensed case's bore node
    block = [n for n, c in zip(nodes, coords) if c and c[0] < nu]
    nb = sum(len(c) for c in coords if c and c[0] < nu)
    if nb != nu:
        raise AssertionError("time-varying block does not match the body coordinates")
    ncu = len(u_idx) if condense_case else 0
    merged = condense_case and user_functions and mode == "force"   # one Python call for both
    tv_nodes = block + ([nodes[-1]] if merged else [])
    table = OperatorTable(model) if user_functions and not model.contact_loss else None
    if user_functions and mode == "force":
        out = np.zeros(nu + (ncu if merged else 0))

        def f_user(mbs_, t, itemNumber, q, q_t):
            if table is None:                  # tooth separation: the nonlinear force
                out[:nu] = model.force(t, q, q_t)[:nu]
            else:
                model.n_calls += 1
                table.at(t)
                if cc is None:
                    return table.f - table.L @ np.array(q + q_t)
                out[:nu] = table.f - table.L @ np.array(q[:nu] + q_t[:nu])
            if cc is not None:
                out[nu:] = cc.force(t, q[nu:], q_t[nu:])
            return out

        def j_user(mbs_, t, itemNumber, q, q_t, fODE2, fODE2_t):
            J = np.zeros((len(out), len(out)))
            if table is None:
                Jq, Jv = model.jacobian(t, np.asarray(q[:nu]), np.asarray(q_t[:nu]))
                J[:nu, :nu] = fODE2 * Jq[:nu, :nu] + fODE2_t * Jv[:nu, :nu]
            else:
                table.at(t)
                J[:nu, :nu] = fODE2 * table.L[:, :nu] + fODE2_t * table.L[:, nu:]
            if cc is not None:
                J[nu:, nu:] = -fODE2 * cc.H
            return mc(J)

        Z = np.zeros((len(out), len(out)))
        mbs.AddObject(ObjectGenericODE2(name="time_varying_couplings", nodeNumbers=tv_nodes, massMatrix=mc(Z),
                                        stiffnessMatrix=mc(Z), dampingMatrix=mc(Z), forceUserFunction=f_user,
                                        jacobianUserFunction=j_user, visualization=VObjectGenericODE2(show=False)))
    cobj = None
    linear_case = cc is not None and not (user_functions and mode == "force") and case_force == "linear"
    if cc is not None and not (user_functions and mode == "force"):
        Zc = np.zeros((ncu, ncu))
        if linear_case:
            # f = f_c − K u with K = −H: the Schur-complement force g + H (u − u_p) when f_c = g − H u_p
            cobj = mbs.AddObject(ObjectGenericODE2(name="condensed_case", nodeNumbers=[nodes[-1]], massMatrix=mc(Zc),
                                                   stiffnessMatrix=mc(-cc.H), dampingMatrix=mc(Zc),
                                                   forceVector=list(np.zeros(ncu)),
                                                   visualization=VObjectGenericODE2(show=False)))
        else:
            def fc_user(mbs_, t, itemNumber, q, q_t):
                return cc.force(t, q, q_t)

            def jc_user(mbs_, t, itemNumber, q, q_t, fODE2, fODE2_t):
                return mc(-fODE2 * cc.H)

            mbs.AddObject(ObjectGenericODE2(name="condensed_case", nodeNumbers=[nodes[-1]], massMatrix=mc(Zc),
                                            stiffnessMatrix=mc(Zc), dampingMatrix=mc(Zc), forceUserFunction=fc_user,
                                            jacobianUserFunction=jc_user, visualization=VObjectGenericODE2(show=False)))
    tv = None
    if user_functions and mode == "prestep":
        table.at(0.0)

        tv = mbs.AddObject(ObjectGenericODE2(name="time_varying_couplings", nodeNumbers=block,
                                             massMatrix=mc(np.zeros((nu, nu))), stiffnessMatrix=mc(table.L[:, :nu]),
                                             dampingMatrix=mc(table.L[:, nu:]), forceVector=list(table.f),
                                             visualization=VObjectGenericODE2(show=False)))
    case_slice = None
    if tv is not None or linear_case:
        sd = mbs.systemData
        if linear_case:
            # the bore node's Exudyn ODE2 coordinates: the trailing ncu (asserted after Assemble)
            n_ode2 = len(ex)
            case_slice = slice(n_ode2 - ncu, n_ode2)

        def prestep(mbs_, t):
            # Exudyn passes the time the step is solved for (its end time) and still holds the last
            # step's converged state; fresh containers each step: refilling a container that the
            # object holds breaks the Newton consistency
            if tv is not None:
                tK, tD = table.triplets(t)
                model.n_calls += 1
                mbs_.SetObjectParameter(tv, "stiffnessMatrix", mc_triplets(tK))
                mbs_.SetObjectParameter(tv, "dampingMatrix", mc_triplets(tD))
                mbs_.SetObjectParameter(tv, "forceVector", table.f)
            if linear_case:
                q = np.asarray(sd.GetODE2Coordinates())[case_slice]
                if cc.Xu is None:
                    v = np.asarray(sd.GetODE2Coordinates_t())[case_slice]
                    a = np.asarray(sd.GetODE2Coordinates_tt())[case_slice]
                else:
                    v = a = None
                mbs_.SetObjectParameter(cobj, "forceVector", cc.prestep_linear(t, q, v, a))
            return True

        mbs.SetPreStepUserFunction(prestep)
    sensors = []
    for name, n, c in zip(names, nodes, coords):
        s1 = mbs.AddSensor(SensorNode(name=f"q_{name}", nodeNumber=n, storeInternal=True, writeToFile=False,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
        s2 = mbs.AddSensor(SensorNode(name=f"qt_{name}", nodeNumber=n, storeInternal=True, writeToFile=False,
                                      outputVariableType=exu.OutputVariableType.Coordinates_t))
        sensors.append((name, s1, s2, c))
    mbs.Assemble()
    if case_slice is not None and (mbs.GetNodeODE2Index(nodes[-1]) != case_slice.start
                                   or len(mbs.systemData.GetODE2Coordinates()) != case_slice.stop):
        raise AssertionError("condensed case: the bore node's coordinates are not the trailing ones")
    return ExudynModel(SC, mbs, model, names, coords, sensors, obj, user_functions, cc, table,
                       info={"condensed_case_dofs": int(len(w_idx)) if condense_case else 0,
                             "exudyn_coordinates": int(len(ex)),
                             "case_force": ("linear" if linear_case else "user" if cc is not None and
                                            not (user_functions and mode == "force") else
                                            "merged" if cc is not None else None)},
                       case_object=cobj, case_slice=case_slice)


def simulation_settings(h: float, n_steps: int, t0: float, sample_dt: float, integrator: str = "generalized_alpha",
                        rho_inf: float = 0.9):
    import exudyn as exu
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.startTime = t0
    ti.endTime = t0 + n_steps * h
    ti.numberOfSteps = n_steps
    ti.verboseMode = 0
    ti.adaptiveStep = False
    ti.generalizedAlpha.spectralRadius = rho_inf
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = 1e-8
    ti.newton.absoluteTolerance = 1e-6
    s.solution.file.write = False
    s.solution.sensors.writePeriod = sample_dt
    s.parallel.numberOfThreads = 1          # trap 1: user functions + threads are silently wrong
    s.linearSolver.solverType = exu.LinearSolverType.EXUdense
    s.show.computationTime = False
    s.show.statistics = False
    return s


def solve_chunk(em: ExudynModel, settings, integrator: str = "generalized_alpha"):
    import exudyn as exu
    st = {"generalized_alpha": exu.DynamicSolverType.GeneralizedAlpha,
          "trapezoidal": exu.DynamicSolverType.TrapezoidalIndex2,
          "rk44": exu.DynamicSolverType.RK44}[integrator]
    cc = em.condensed
    ti = settings.timeIntegration
    if em.table is not None:
        em.table.set_grid(ti.startTime, ti.endTime, ti.numberOfSteps)
    if cc is not None:
        h = (ti.endTime - ti.startTime) / ti.numberOfSteps
        if integrator != "generalized_alpha" or abs(h - cc.h) > 1e-8 * cc.h \
                or abs(ti.generalizedAlpha.spectralRadius - cc.rho_inf) > 0:
            raise ValueError("condensed case: built for generalized-α at a fixed step and spectral radius")
        cc.begin_chunk(ti.startTime)
        if em.case_object is not None:    # Exudyn's initial accelerations see the physical case force
            import exudyn as exu
            u0 = np.asarray(em.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))[em.case_slice]
            em.mbs.SetObjectParameter(em.case_object, "forceVector", cc.initial_force_vector(u0))
    em.mbs.SolveDynamic(settings, solverType=st, updateInitialValues=True, storeSolver=False, showHints=SHOW_HINTS)
    if cc is not None:
        if em.case_object is not None:
            cc.end_chunk(np.asarray(em.mbs.systemData.GetODE2Coordinates())[em.case_slice])
        else:
            cc.end_chunk()


def read_sensors(em: ExudynModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, qe, q̇e) from the stored sensor data of the last chunk (coordinates in layout order)."""
    ne = em.model.lay.ne
    t = None
    q = qd = None
    for name, s1, s2, c in em.sensors:
        a = np.asarray(em.mbs.GetSensorStoredData(s1))
        b = np.asarray(em.mbs.GetSensorStoredData(s2))
        if t is None:
            t = a[:, 0]
            q = np.zeros((ne, len(t)))
            qd = np.zeros((ne, len(t)))
        q[c] = a[:, 1:1 + len(c)].T
        qd[c] = b[:, 1:1 + len(c)].T
    cc = em.condensed
    if cc is not None:
        tw, qw, vw = cc.take_records()
        k = np.clip(np.searchsorted(tw, t - 1e-6 * cc.h), 0, len(tw) - 1)
        if np.any(np.abs(tw[k] - t) > 1e-6 * cc.h):
            raise AssertionError("condensed case: no state recorded at a sensor time")
        q[cc.w_idx] = qw[:, k]
        qd[cc.w_idx] = vw[:, k]
    return t, q, qd
