"""The mean system's receptance on the line solver's retained coordinates through the gear train's own
modes: one small interface solve per frequency instead of a factorisation of the retained system.

On the retained coordinates b = (t, y) — the train's DOFs and the case interface — the mean dynamic
stiffness is ``S(ν) = [[Z_tt, Z_ty], [Z_yt, Z_yy + H⁻¹]]`` with H = H_yy(ν) the case's interface
receptance.  The train touches the rest only through a few directions ``L`` of its DOFs (the journal
rows of the elements on the case, and the train part of the frame solver's periodic basis B: p ≈ 20 of
45), so with the train's own state-space modes (the case held still; :func:`.case_modal.decompose`)
``Z_tt⁻¹ = Φ diag(1/(iν − μ)) Ψ`` and its port receptance ``R = Lᵀ Z_tt⁻¹ L`` (one real product over
the modes for all frequencies), S⁻¹ r follows from the r × r interface equation

    (I + H Y) y = H (r_y − Ẑ_yt Lᵀ Z_tt⁻¹ r_t),    Y = Z_yy − Ẑ_yt R Ẑ_ty,    x = Z_tt⁻¹ (r_t − L Ẑ_ty y)

with ``Z_ty = L Ẑ_ty``, ``Z_yt = Ẑ_yt Lᵀ`` (exact: L spans their columns and rows).  The train's modes
are checked against a direct solve when they are built; if they miss ``CHECK_TOL`` (a near-defective
train) :func:`port_solver` returns None and the caller factorises S per frequency instead.
"""
from __future__ import annotations

import math

import numpy as np

from .case_modal import decompose, mixed_product, pair_coefficients, pair_stack

CHECK_TOL = 1e-9       # relative error of the train's modal receptance vs a direct solve
RANK_TOL = 1e-12


class PortSolver:
    """S(ν)⁻¹ on the retained coordinates of a condensed :class:`.line_solver.LineSolver` for the
    periodic basis ``B`` (n_b × m) of the frame solver: per frequency the receptance G = Bᵀ S⁻¹ B, and
    the solutions S⁻¹ r of given right-hand sides."""

    def __init__(self, ls, B, lam, P, Q, a, p, L):
        self.ls, self.B = ls, B
        nt = len(ls._other)
        self.nt = nt
        t, y = slice(0, nt), slice(nt, None)
        Kb, Mb, Db = ls._bb
        self.pairs = (a, p)
        self.lam = lam
        self.Phi, self.Psi = P, Q                                # (nt, 2nt), (2nt, nt)
        self.L = L
        self.PsiL = Q @ L                                        # (2nt, p)
        R_modes = (L.T @ P).T[:, :, None] * self.PsiL[:, None, :]   # per mode (Lᵀφ_j)(ψ_j L)
        self.Rstack = pair_stack(R_modes.reshape(len(lam), -1), a, p)
        self.beta, self.By = L.T @ B[t], B[y]
        self.Zty = [L.T @ A[t, y] for A in (Kb, Db, Mb)]         # (p, r): K, D, M parts
        self.Zyt = [A[y, t] @ L for A in (Kb, Db, Mb)]           # (r, p)
        self.Zyy = [A[y, y] for A in (Kb, Db, Mb)]

    @staticmethod
    def _at(parts, w):
        w = np.asarray(w, float)[:, None, None]
        K, D, M = parts
        return K[None] + 1j * w * D[None] - w * w * M[None]

    def _train(self, g, z):
        """Z_tt⁻¹ applied through the modes: Φ (g ⊙ z) for modal weights z (…, 2nt)."""
        return (g * z) @ self.Phi.T

    def slots(self, w: np.ndarray, H: np.ndarray) -> dict:
        """The per-frequency operators at angular frequencies w (U,) [rad/s], the case's interface
        receptance there being H (U, r, r)."""
        p = self.L.shape[1]
        g = 1.0 / (1j * np.asarray(w, float)[:, None] - self.lam[None, :])               # (U, 2nt)
        R = mixed_product(pair_coefficients(g, *self.pairs), self.Rstack).reshape(len(w), p, p)
        Zty, Zyt = self._at(self.Zty, w), self._at(self.Zyt, w)
        RZ = R @ Zty
        A = np.eye(H.shape[1])[None] + H @ (self._at(self.Zyy, w) - Zyt @ RZ)
        Rb = R @ self.beta
        yB = np.linalg.solve(A, H @ (self.By[None] - Zyt @ Rb))                        # (U, r, m)
        G = self.beta.T[None] @ (Rb - RZ @ yB) + self.By.T[None] @ yB
        return {"g": g, "H": H, "A": A, "Zty": Zty, "Zyt": Zyt, "yB": yB, "W": self.beta[None] - Zty @ yB,
                "G": G}

    def solve_at(self, op: dict, slot: np.ndarray, Fb: np.ndarray) -> np.ndarray:
        """S⁻¹ Fb (L, n_b) for retained forcing Fb at the frequencies of ``slot`` (L,)."""
        nt = self.nt
        g = op["g"][slot]
        u = self._train(g, Fb[:, :nt] @ self.Psi.T)
        r = Fb[:, nt:] - (op["Zyt"][slot] @ (u @ self.L)[..., None])[..., 0]
        y = np.linalg.solve(op["A"][slot], op["H"][slot] @ r[..., None])[..., 0]
        x = u - self._train(g, (op["Zty"][slot] @ y[..., None])[..., 0] @ self.PsiL.T)
        return np.concatenate([x, y], axis=-1)

    def apply_B(self, op: dict, idx: np.ndarray, c: np.ndarray) -> np.ndarray:
        """S⁻¹ B c (…, n_b) for vectors c (…, m) at the slots ``idx`` (…)."""
        v = (op["W"][idx] @ c[..., None])[..., 0]                                       # (…, p)
        x = self._train(op["g"][idx], v @ self.PsiL.T)
        y = (op["yB"][idx] @ c[..., None])[..., 0]
        return np.concatenate([x, y], axis=-1)


def port_basis(blocks, B_t) -> np.ndarray:
    """Orthonormal basis of the columns of ``blocks`` (each scaled to its largest entry) and ``B_t``."""
    cols = [b / np.abs(b).max() for b in blocks if np.abs(b).max(initial=0.0) > 0] + [B_t]
    U, sv, _ = np.linalg.svd(np.hstack(cols), full_matrices=False)
    return np.ascontiguousarray(U[:, sv > RANK_TOL * sv[0]]) if sv.size and sv[0] > 0 else U[:, :0]


def port_solver(ls, B: np.ndarray) -> PortSolver | None:
    """The port solver of a condensed line solver, or None (not condensed, a train DOF without mass, or
    train modes that fail the accuracy check)."""
    if not ls.condensed:
        return None
    nt = len(ls._other)
    t, y = slice(0, nt), slice(nt, None)
    Kb, Mb, Db = ls._bb
    dec = decompose(Mb[t, t], Kb[t, t], Db[t, t])
    if dec is None:
        return None
    lam, P, Q, a, p = dec
    wmax = float(np.abs(lam).max())
    rhs = np.random.default_rng(1).standard_normal((nt, 3))
    for w in (0.0, math.sqrt(wmax * max(float(np.abs(lam).min()), 1e-12)), 0.5 * wmax):
        x_ref = np.linalg.solve(Kb[t, t] - w * w * Mb[t, t] + 1j * w * Db[t, t], rhs)
        x = P @ ((Q @ rhs) / (1j * w - lam)[:, None])
        if not np.linalg.norm(x - x_ref) <= CHECK_TOL * np.linalg.norm(x_ref):
            return None
    L = port_basis([A[t, y] for A in ls._bb] + [A[y, t].T for A in ls._bb], B[t])
    return PortSolver(ls, B, lam, P, Q, a, p, L)
