"""Level 2 of the two-level substructuring: the coupled case with its isolators, reduced again.

Per isolator count and stiffness (dense, tens of milliseconds): pick the reduced coordinates of
the N used seats, add the isolator springs/dampers between the seat functionals of the two
shells, and Craig-Bampton reduce the coupled system again onto the bore masters plus its
fixed-interface modes below the cutoff, the second-order constraint modes and the dashpot
modes.  Each shell's interior is put on an M-orthonormal basis once (:class:`BodyBasis`: the
modal block Ritz-diagonalised, the candidate attachment modes orthogonalised against it; per
count only a Cholesky factor of the used seats' block, :class:`BodyLevel2`), so the coupled
interior has identity mass and its eigen problem is a standard one (:func:`level2_fast`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .level1 import F_DIFF_MESH, F_ENCASED_MESH
from .reduction import DOF_SUFFIX, ReducedBody, residual_static


def rayleigh(zeta: float, f_a: float = F_ENCASED_MESH, f_b: float = F_DIFF_MESH) -> tuple[float, float]:
    """alpha, beta giving damping ratio ``zeta`` at f_a and f_b."""
    wa, wb = 2 * math.pi * f_a, 2 * math.pi * f_b
    return 2 * zeta * wa * wb / (wa + wb), 2 * zeta / (wa + wb)


def master_dof_names(names) -> list[str]:
    return [f"{m}.{s}" for m in names for s in DOF_SUFFIX]


def foundation_rows(K, C, M, nb, inertia, alpha):
    """Force-summation recovery of the force ON the foundation, (F_K, F_C, F_M), each (3, n).

    The whole case (both shells, isolators internal) is in dynamic equilibrium under the
    forces applied at its masters, its inertia and mass-proportional damping forces, and the
    support reactions; steel stiffness (rigid translations are free of strain), the
    ``beta K`` damping and the isolators (seat functionals are averages) add nothing to the
    resultant.  Hence, per global direction d,

        F_d = sum over masters of (M q'' + C q' + K q)[master.d] - m_d (q'' + alpha q'),

    with ``m`` (3 x n) the case's inertia-resultant rows on the superelement coordinates and
    the first ``nb`` coordinates the masters (6 each: X, Y, Z, RX, RY, RZ).  This equals
    minus the support reaction of the FE model for any response in the reduced basis, and
    converges with the modal truncation like the (fast) effective masses instead of like
    the stresses at the feet (see the tests: 3-5x smaller errors than the reaction rows).
    """
    E = np.zeros((3, K.shape[0]))
    for i in range(nb // 6):
        E[:, 6 * i:6 * i + 3] = np.eye(3)
    return E @ K, E @ C - alpha * inertia, E @ M - inertia


@dataclass
class BodyBasis:
    """Count-independent part of a shell's level-2 basis (computed once per shell).

    The shell's reduced coordinates are [masters b | modal block m (fixed-interface and
    second-order constraint modes) | attachment modes a of all candidate seats].  The modal block
    is Ritz-diagonalised (K = diag(lam_m), M = I, coordinates Xm); every attachment vector is made
    M-orthogonal to it, ``g' = e_a - Xm P`` with ``P = Xm^T M_ma``.  Rows (bilinear-form rows of
    the masters, seat rows, recovery rows) are kept on [m | a'] coordinates.
    """

    n_master: int
    lam_m: np.ndarray        # (nm,)
    K_aa: np.ndarray         # (na, na) on the orthogonalised attachments
    M_aa: np.ndarray
    K_ma: np.ndarray         # (nm, na) modal-attachment coupling (M_ma = 0 by construction)
    K_bb: np.ndarray
    M_bb: np.ndarray
    rows: dict               # name -> (R_m (k, nm), R_a (k, na)); K_b, M_b, S, F_K, F_M, I
    S_b: np.ndarray          # (3 n_candidates, nb) seat rows, master part
    I_b: np.ndarray | None   # (3, nb) inertia rows, master part

    @classmethod
    def make(cls, rb: ReducedBody) -> "BodyBasis":
        nb, nm, na = rb.n_master_dof, rb.n_modes, rb.n_attach
        b, m, a = np.arange(nb), np.arange(nb, nb + nm), np.arange(nb + nm, nb + nm + na)
        lam_m, Xm = sla.eigh(rb.K[np.ix_(m, m)], rb.M[np.ix_(m, m)], driver="gvd")
        P = Xm.T @ rb.M[np.ix_(m, a)]
        KamX = rb.K[np.ix_(a, m)] @ Xm
        K_aa = rb.K[np.ix_(a, a)] - KamX @ P - P.T @ KamX.T + P.T @ (lam_m[:, None] * P)
        M_aa = rb.M[np.ix_(a, a)] - P.T @ P
        K_ma = KamX.T - lam_m[:, None] * P
        rows = {}
        src = dict(K_b=rb.K[b], M_b=rb.M[b], S=rb.S, F_K=rb.foundation_K, F_M=rb.foundation_M, I=rb.inertia)
        for k, R in src.items():
            if R is None:
                continue
            Rm = R[:, m] @ Xm
            rows[k] = (Rm, R[:, a] - Rm @ P)
        if nb and rb.foundation_K is not None:  # master columns of the reaction rows are not carried
            raise NotImplementedError("support-reaction rows of a shell with both masters and fixed feet")
        return cls(nb, lam_m, 0.5 * (K_aa + K_aa.T), 0.5 * (M_aa + M_aa.T), K_ma, rb.K[np.ix_(b, b)],
                   rb.M[np.ix_(b, b)], rows, rb.S[:, b], None if rb.inertia is None else rb.inertia[:, b])

    def select(self, seat_idx: np.ndarray) -> "BodyLevel2":
        """The shell with the attachment modes of the seats ``seat_idx`` only, their block made
        orthonormal (Cholesky of its Gram matrix): the same subspace as the plain selection."""
        sel = (3 * np.asarray(seat_idx)[:, None] + np.arange(3)).ravel()
        L = np.linalg.cholesky(self.M_aa[np.ix_(sel, sel)])
        tr = lambda A: sla.solve_triangular(L, A.T, lower=True, check_finite=False).T   # A L^-T
        K_mg = tr(self.K_ma[:, sel])
        K_gg = tr(tr(self.K_aa[np.ix_(sel, sel)]).T)
        on = {k: np.hstack([Rm, tr(Ra[:, sel])]) for k, (Rm, Ra) in self.rows.items()}
        return BodyLevel2(self.n_master, self.lam_m, K_mg, 0.5 * (K_gg + K_gg.T), self.K_bb, self.M_bb,
                           on["K_b"], on["M_b"], self.S_b[sel], on["S"][sel], on.get("F_K"), on.get("F_M"),
                           self.I_b if "I" in on else None, on.get("I"))


@dataclass
class BodyLevel2:
    """One shell on [its masters | its interior (modes + used seats' attachment modes)] with an
    M-orthonormal interior basis: M_ii = I, K_ii = [[diag(lam_m), K_mg], [K_mg^T, K_gg]]
    (modal block diagonal, a dense border of 3 per used seat) -- the same subspace as the plain
    selection of :meth:`~reduced_case.substructure.TwinLayerCase.coupled_matrices`, so nothing is approximated."""

    n_master: int
    lam_m: np.ndarray        # (nm,) modal-block eigenvalues [1/s^2]
    K_mg: np.ndarray         # (nm, g)
    K_gg: np.ndarray         # (g, g)
    K_bb: np.ndarray         # (nb, nb)
    M_bb: np.ndarray
    K_bi: np.ndarray         # (nb, ni) master-interior coupling
    M_bi: np.ndarray
    S_b: np.ndarray          # (r, nb) seat rows of the used seats, master part
    S_int: np.ndarray        # (r, ni) interior part
    F_K: np.ndarray | None   # (3, ni) support-reaction rows on the interior (bodies with fixed DOFs)
    F_M: np.ndarray | None
    I_b: np.ndarray | None   # (3, nb) inertia-resultant rows, master part
    I_int: np.ndarray | None  # (3, ni) interior part

    @property
    def n(self) -> int:
        return len(self.lam_m) + self.K_gg.shape[0]

    def add_K(self, A: np.ndarray, off: int) -> None:
        """A[off:off+n, off:off+n] += the interior structural stiffness."""
        nm = len(self.lam_m)
        m, g = slice(off, off + nm), slice(off + nm, off + self.n)
        A[m, m][np.diag_indices(nm)] += self.lam_m
        A[m, g] += self.K_mg
        A[g, m] += self.K_mg.T
        A[g, g] += self.K_gg

    def K_times(self, X: np.ndarray) -> np.ndarray:
        nm = len(self.lam_m)
        Xm, Xg = X[:nm], X[nm:]
        return np.vstack([self.lam_m[:, None] * Xm + self.K_mg @ Xg, self.K_mg.T @ Xm + self.K_gg @ Xg])



def _interior_basis(Kii, cf, Psi, Mib, U, Cl, cutoff_Hz: float, reduction: str, damper_modes: bool):
    """Interior basis Z of the coupled case (M_ii = I) and its Ritz values [1/s^2], ascending:
    fixed-interface modes below ``cutoff_Hz`` plus the second-order constraint modes
    K_ii^-1 (M_ii Psi + M_ib) and (``damper_modes``) the dashpot modes K_ii^-1 U^T Cl, minus their
    modal part, orthonormal to the modes, Ritz-diagonalised among themselves."""
    N = Kii.shape[0]
    if reduction == "guyan" or cutoff_Hz <= 0:
        return np.zeros((N, 0)), np.zeros(0)
    lam_c = (2 * math.pi * cutoff_Hz) ** 2
    w2, Phi = np.linalg.eigh(Kii)                # standard problem: M_ii = I
    keep = w2 <= lam_c
    w2, Phi = w2[keep], Phi[:, keep]
    F = Psi + Mib
    if damper_modes:
        F = np.hstack([F, U.T @ Cl])
    Y = residual_static(sla.cho_solve(cf, F, check_finite=False), F, Phi, w2)
    Y -= Phi @ (Phi.T @ Y)
    Y /= np.linalg.norm(Y, axis=0, keepdims=True) + 1e-300
    # drop numerically dependent directions (relative to the unit-norm modes)
    d, Ug = np.linalg.eigh(Y.T @ Y)
    ok = d > 1e-9 * max(d.max(initial=0.0), 1.0)
    Yo = Y @ (Ug[:, ok] / np.sqrt(d[ok]))
    mu, Q = np.linalg.eigh(Yo.T @ (Kii @ Yo))
    Z = np.hstack([Phi, Yo @ Q])
    w2z = np.concatenate([w2, mu])
    order = np.argsort(w2z, kind="stable")
    return Z[:, order], w2z[order]


def _project(bi: "BodyLevel2", bo: "BodyLevel2", Psi, Z, Ks_ib, Mib, U, Ub, Kl, Cl, alpha: float, beta: float):
    """Mf, Kf, Cf on the superelement coordinates, T = [[I, 0], [Psi, Z]]: the structural part by
    the shells' block structure, then the isolators through the seat rows B T."""
    ni, nb, nz = bi.n, bi.n_master, Z.shape[1]

    def ks(X):                                       # structural interior stiffness times X
        return np.vstack([bi.K_times(X[:ni]), bo.K_times(X[ni:])])
    lamPsi, lamZ = ks(Psi), ks(Z)
    Ks = np.zeros((nb + nz, nb + nz))
    Ks[:nb, :nb] = bi.K_bb + Ks_ib.T @ Psi + Psi.T @ Ks_ib + Psi.T @ lamPsi
    Ks[:nb, nb:] = Ks_ib.T @ Z + Psi.T @ lamZ
    Ks[nb:, nb:] = Z.T @ lamZ
    Ks[nb:, :nb] = Ks[:nb, nb:].T
    Mf = np.zeros_like(Ks)
    Mf[:nb, :nb] = bi.M_bb + Mib.T @ Psi + Psi.T @ Mib + Psi.T @ Psi
    Mf[:nb, nb:] = Mib.T @ Z + Psi.T @ Z
    Mf[nb:, nb:] = Z.T @ Z
    Mf[nb:, :nb] = Mf[:nb, nb:].T
    BT = np.hstack([Ub + U @ Psi, U @ Z])            # seat rows on the superelement coordinates
    sym = lambda A: 0.5 * (A + A.T)
    Ks, Mf = sym(Ks), sym(Mf)
    Kf = Ks + sym(BT.T @ Kl @ BT)
    Cf = alpha * Mf + beta * Ks + sym(BT.T @ Cl @ BT)
    return Mf, Kf, Cf


def _recovery_rows(bi: "BodyLevel2", bo: "BodyLevel2", Psi, Z) -> dict:
    """Inertia-resultant and support-reaction rows on the superelement coordinates (None if absent)."""
    nb, ni = bi.n_master, bi.n
    on_se = lambda A_b, A_int: np.hstack([A_b + A_int @ Psi, A_int @ Z])
    rec = dict(inertia=None, reaction_K=None, reaction_M=None)
    if bi.I_int is not None and bo.I_int is not None:
        rec["inertia"] = on_se(bi.I_b, np.hstack([bi.I_int, bo.I_int]))
    if bo.F_K is not None:
        z = np.zeros((3, ni))
        rec["reaction_K"] = on_se(np.zeros((3, nb)), np.hstack([z, bo.F_K]))
        rec["reaction_M"] = on_se(np.zeros((3, nb)), np.hstack([z, bo.F_M]))
    return rec


def level2_fast(bi: "BodyLevel2", bo: "BodyLevel2", Kl, Cl, alpha: float, beta: float, cutoff_Hz: float,
                reduction: str, damper_modes: bool = True):
    """The level-2 Craig-Bampton stage on Ritz-diagonalised shells.

    Coordinates before the reduction: masters b (inner shell) | inner interior | outer
    interior, every shell interior on an M-orthonormal basis (M = I, structural K_s).  With
    the isolator seat rows ``B = [B_b | U]`` (r x .) and the local blocks Kl [N/m], Cl [N s/m]:
    K_ii = K_s + U^T Kl U, M_ii = I, K_ib = K_ib^shell + U^T Kl B_b.
    (Each shell's interior block is diagonal in its modes and dense only in the border of the
    used seats' attachment modes, see :class:`BodyLevel2`.)  ``alpha`` [1/s], ``beta`` [s]:
    Rayleigh damping of the steel.  The projections use the block structure instead of forming
    T^T A T.  Returns Mf, Kf, Cf, fixed-interface frequencies [Hz] and the recovery rows
    (inertia, reaction_K, reaction_M on the superelement coordinates; None where absent).
    """
    nb = bi.n_master
    ni, no = bi.n, bo.n
    N = ni + no
    U = np.hstack([bi.S_int, -bo.S_int])            # (r, N)
    Ub = bi.S_b                                      # (r, nb); the outer shell has no masters
    KlU = Kl @ U
    Kii = U.T @ KlU
    bi.add_K(Kii, 0)
    bo.add_K(Kii, ni)
    Ks_ib = np.zeros((N, nb))                        # structural (shell) coupling interior-masters
    Ks_ib[:ni] = bi.K_bi.T
    Kib = Ks_ib + KlU.T @ Ub
    Mib = np.zeros((N, nb))
    Mib[:ni] = bi.M_bi.T
    cf = sla.cho_factor(Kii, lower=False, check_finite=False)
    Psi = -sla.cho_solve(cf, Kib, check_finite=False)
    Z, w2z = _interior_basis(Kii, cf, Psi, Mib, U, Cl, cutoff_Hz, reduction, damper_modes)
    fr = np.sqrt(np.abs(w2z)) / (2 * math.pi)
    Mf, Kf, Cf = _project(bi, bo, Psi, Z, Ks_ib, Mib, U, Ub, Kl, Cl, alpha, beta)
    return Mf, Kf, Cf, fr, _recovery_rows(bi, bo, Psi, Z)
