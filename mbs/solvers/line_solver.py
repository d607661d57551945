"""Solve ``(K − ω²M + iωD)·X = F`` for many frequency lines — the one dynamic-stiffness solve
shared by the Fourier (paper Eq. 27), the frame-exact and the exact periodic solvers.

Direct path: one batched dense LU per line (``n`` DOFs, ~(8/3)n³ flops).

Condensed path (a reduced case is attached): the rest of the model touches the case only through a
few combinations of its DOFs — the rows of the bearings and supports on the bore masters (the bore
translations, the pin bores carried to the gear plane by their rotations, the mean of the pins at
the encased plane).  ``T`` (n_case × r, orthonormal) spans them; ``y = Tᵀ q_case`` are the
interface coordinates.  The case's receptance comes from a once-computed state-space modal
decomposition of the case alone (exact for non-proportional damping, e.g. the isolator dashpots)::

    A = [[0, I], [−M⁻¹K, −M⁻¹C]] = V Λ V⁻¹   ⇒   H(ω) = P · diag(1/(iω − λ_r)) · Q,
    P = V[:n_case, :],  Q = V⁻¹[:, n_case:] · M⁻¹,

so each line needs only ``H_yy = Tᵀ H T`` (one GEMM over the modes for all lines), the case's
dynamic stiffness at the interface ``Z_y = H_yy⁻¹`` (r × r) and a solve on the retained
coordinates ``b`` = gear train + y, whose matrix is the train's own part (projected on T) plus
``Z_y``; a force on the case enters as ``Z_y Tᵀ H F_c``.  The whole case is recovered from the
interface: ``q_c = H F_c − H T Z_y (Tᵀ H F_c − y)`` (skipped with ``interior=False``, which leaves
``q_c = T y``: exactly what every train element reads).  Cost per line O(n_b³ + 2 n_case·r²)
instead of O(n³).  The modal inverse is checked against a direct solve at three frequencies when
it is built; if the eigenvectors are too ill-conditioned for ``CHECK_TOL`` (near-defective damping)
the direct path is used instead and that choice is recorded in ``info``.
"""
from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

CHECK_TOL = 1e-8          # relative error of the modal case receptance vs a direct solve
BATCH = 256               # lines per batched step
INVERSE_CACHE_BYTES = 800 * 2 ** 20   # retained dynamic-stiffness inverses kept for repeated solves
RANK_TOL = 1e-12          # singular values of the coupling rows below this (relative) span nothing
_cache: "OrderedDict[str, _CaseModal | None]" = OrderedDict()
_CACHE_SIZE = 8


@dataclass
class _CaseModal:
    lam: np.ndarray           # (2 n,) state-space eigenvalues [1/s]
    P: np.ndarray             # (n, 2 n)
    Q: np.ndarray             # (2 n, n)
    check_error: float


def case_modal(M, K, C) -> _CaseModal | None:
    """State-space decomposition of a substructure (cached by content), or None if it fails
    the accuracy check."""
    key = hashlib.sha1(b"".join(np.ascontiguousarray(a).tobytes() for a in (M, K, C))).hexdigest()
    if key in _cache:
        _cache.move_to_end(key)
        return _cache[key]
    n = len(M)
    Minv = np.linalg.inv(M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ K
    A[n:, n:] = -Minv @ C
    lam, V = np.linalg.eig(A)
    out = None
    try:
        Vinv = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        pass
    else:
        P, Q = V[:n], Vinv[:, n:] @ Minv
        wmax = float(np.abs(lam).max())
        err = 0.0
        rhs = np.random.default_rng(0).standard_normal((n, 3))
        for w in (0.0, math.sqrt(wmax * max(np.abs(lam).min(), 1e-12)), 0.5 * wmax):
            x_ref = np.linalg.solve(K - w * w * M + 1j * w * C, rhs)
            x = P @ ((Q @ rhs) / (1j * w - lam)[:, None])
            err = max(err, float(np.linalg.norm(x - x_ref) / np.linalg.norm(x_ref)))
        if err <= CHECK_TOL:
            out = _CaseModal(lam, P, Q, err)
    _cache[key] = out
    while len(_cache) > _CACHE_SIZE:
        _cache.popitem(last=False)
    return out


def interface_basis(blocks, n_case: int) -> np.ndarray:
    """Orthonormal basis (n_case × r) of the case-DOF space that the matrices in ``blocks`` touch:
    each block is an (·, n_case) array of rows acting on (or reached from) the case DOFs."""
    rows = []
    for b in blocks:
        b = b[np.any(b != 0, axis=1)]
        if b.size:
            rows.append(b / np.abs(b).max())
    if not rows:
        return np.zeros((n_case, 0))
    A = np.vstack(rows)
    # the row space of a tall A from a random sketch of its range (rank ≪ n_case): exact once the sketch
    # has more columns than the rank, which the loop makes sure of
    rng = np.random.default_rng(12345)
    k = min(64, n_case)
    while True:
        Y = A.T @ rng.standard_normal((A.shape[0], k))
        U, sv, _ = np.linalg.svd(Y, full_matrices=False)
        r = int(np.sum(sv > RANK_TOL * sv[0])) if sv[0] > 0 else 0
        if r < k - 8 or k >= n_case:
            break
        k = min(2 * k, n_case)
    Q = U[:, :r]
    if np.abs(A - (A @ Q) @ Q.T).max() > 1e-10 * np.abs(A).max():   # the sketch missed a direction
        _, sv, Vt = np.linalg.svd(A, full_matrices=False)
        r = int(np.sum(sv > RANK_TOL * sv[0]))
        Q = Vt[:r].T
    return np.ascontiguousarray(Q)


@dataclass
class LineSolver:
    """Batched solves of ``(K − ω²M + iωD) X = F`` (SI: K in N/m, M in kg, D in N·s/m, f in Hz).

    ``case_dofs`` and ``case_matrices`` = (M_c, K_c, C_c): a substructure contained in K, M, D
    on those DOFs, condensed through its receptance (see module docstring).  ``extra``: further
    (n, n) matrices the retained coordinates must carry exactly (periodic parts of the bearing law)."""

    K: np.ndarray
    M: np.ndarray
    D: np.ndarray
    case_dofs: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    case_matrices: tuple | None = None
    info: dict = field(default_factory=dict)
    extra: tuple = ()

    def __post_init__(self):
        n = len(self.M)
        cd = np.asarray(self.case_dofs, int)
        self._modal = None
        self.info.update(path="direct")
        if len(cd) == 0 or self.case_matrices is None:
            return
        Mc, Kc, Cc = self.case_matrices
        # the rest of the model: everything but the case's own matrices
        Kt, Mt, Dt = self.K.copy(), self.M.copy(), self.D.astype(complex if np.iscomplexobj(self.D) else float).copy()
        cc = np.ix_(cd, cd)
        Kt[cc] -= Kc
        Mt[cc] -= Mc
        Dt[cc] -= Cc
        other = np.setdiff1d(np.arange(n), cd)
        def case_blocks(mats):
            out = []
            for A in mats:
                for B in (A[:, cd], A[cd, :].T):
                    out += [B.real, B.imag] if np.iscomplexobj(B) else [B]
            return out
        # the directions the periodic parts (``extra``) touch come first, so that they stay few coordinates
        T1 = interface_basis(case_blocks(self.extra), len(cd))
        rest = [b - (b @ T1) @ T1.T for b in case_blocks((Kt, Mt, Dt))]
        T2 = interface_basis(rest, len(cd))
        T = np.hstack([T1, T2 - T1 @ (T1.T @ T2)])
        T, _ = np.linalg.qr(T) if T.shape[1] else (T, None)
        if T.shape[1] == len(cd):
            self.info.update(reason="every case DOF is coupled: nothing to condense")
            return
        modal = case_modal(Mc, Kc, Cc)
        if modal is None:
            self.info.update(reason="case state-space modes too ill-conditioned")
            return
        self._modal = modal
        self._other, self._cd, self._T = other, cd, T
        r = T.shape[1]
        nb = len(other) + r
        self._nb, self._r = nb, r
        self._bb = [self.project(A) for A in (Kt, Mt, Dt)]
        P, Q = modal.P, modal.Q
        self._TP, self._QT = T.T @ P, Q @ T                                  # (r, 2n), (2n, r)
        self._Hyy = np.einsum("cr,rd->rcd", self._TP, self._QT).reshape(len(modal.lam), r * r)
        self.info.update(path="condensed", n_case=len(cd), n_coupled=r, n_retained=nb,
                         case_check_error=modal.check_error)

    @classmethod
    def for_system(cls, K, M, D, system, extra=()) -> "LineSolver":
        """Solver for matrices on ``system``'s DOFs; condenses its reduced case if it has one."""
        case = getattr(system.train, "case", None) if system.train is not None else None
        if case is None:
            return cls(K, M, D)
        cd = np.array([k for k, nm in enumerate(system.dof_names) if nm.startswith("case.")], int)
        return cls(K, M, D, cd, (case.M, case.K, case.C), extra=tuple(extra))

    # -- retained coordinates ----------------------------------------------------------------
    @property
    def condensed(self) -> bool:
        return self._modal is not None

    @property
    def n_retained(self) -> int:
        return self._nb if self.condensed else len(self.M)

    def project(self, A: np.ndarray) -> np.ndarray:
        """An (n, n) matrix on the retained coordinates (exact for matrices whose case rows and columns
        lie in the interface space)."""
        if not self.condensed:
            return A
        o, cd, T = self._other, self._cd, self._T
        top = np.hstack([A[np.ix_(o, o)], A[np.ix_(o, cd)] @ T])
        bottom = np.hstack([T.T @ A[np.ix_(cd, o)], T.T @ A[np.ix_(cd, cd)] @ T])
        return np.vstack([top, bottom])

    def to_retained(self, X: np.ndarray) -> np.ndarray:
        """(L, n) amplitudes on the DOFs -> (L, n_b) on the retained coordinates."""
        if not self.condensed:
            return X
        return np.hstack([X[:, self._other], X[:, self._cd] @ self._T])

    def from_retained(self, Xb: np.ndarray) -> np.ndarray:
        """(L, n_b) -> (L, n) with the case at its interface part ``T y`` (what the train reads)."""
        if not self.condensed:
            return Xb
        X = np.zeros((Xb.shape[0], len(self.M)), complex)
        k = len(self._other)
        X[:, self._other] = Xb[:, :k]
        X[:, self._cd] = Xb[:, k:] @ self._T.T
        return X

    def dynamic_matrices(self, w: np.ndarray) -> np.ndarray:
        """S(ω) (L, n_b, n_b) on the retained coordinates for angular frequencies ω [rad/s] (any sign)."""
        w = np.asarray(w, float)
        w2, jw = (w ** 2)[:, None, None], 1j * w[:, None, None]
        if not self.condensed:
            return self.K[None] - w2 * self.M[None] + jw * self.D[None]
        S = self._bb[0][None] - w2 * self._bb[1][None] + jw * self._bb[2][None]
        k = len(self._other)
        S[:, k:, k:] += np.linalg.inv(self._Hyy_of(w))
        return S

    def _g(self, w):
        return 1.0 / (1j * np.asarray(w, float)[:, None] - self._modal.lam[None, :])      # (L, 2 n_case)

    def _Hyy_of(self, w):
        r = self._r
        return (self._g(w) @ self._Hyy).reshape(len(w), r, r)

    def retained_force(self, w: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, dict]:
        """(F_b (L, n_b), state for :meth:`expand`) of full forcing amplitudes F (L, n) at ω [rad/s].

        A force on the case within the interface space (what the bearings put there) enters as Tᵀ F_c
        directly (Z_y Tᵀ H T f = f); only a part outside it (a load inside the case) goes through the
        case's receptance."""
        F = np.asarray(F, complex)
        if not self.condensed:
            return F.copy(), {}
        k = len(self._other)
        Fb = np.zeros((len(w), self._nb), complex)
        Fb[:, :k] = F[:, self._other]
        Fc = F[:, self._cd]
        state = {"Fc": None}
        if np.any(Fc != 0):
            fy = Fc @ self._T
            Fi = Fc - fy @ self._T.T                            # the part the interface does not carry
            Fb[:, k:] = fy
            if np.abs(Fi).max() > 1e-13 * np.abs(Fc).max():
                g = self._g(w)
                gq = g * (Fi @ self._modal.Q.T)                 # (L, 2n): g·Q F_i
                TyHF = gq @ self._TP.T                         # Tᵀ H F_i
                Zy = np.linalg.inv(self._Hyy_of(w))
                Fb[:, k:] += np.einsum("lcd,ld->lc", Zy, TyHF)
                state = {"Fc": Fi, "gq": gq, "TyHF": TyHF, "Zy": Zy, "fy": fy}
            else:
                state = {"Fc": None, "fy": fy}
        return Fb, state

    def expand(self, w: np.ndarray, Xb: np.ndarray, state: dict, interior: bool = True) -> np.ndarray:
        """(L, n) solution on every DOF from the retained solution (``interior``: recover the case)."""
        if not self.condensed:
            return Xb
        X = self.from_retained(Xb)
        if not interior:
            return X
        k = len(self._other)
        y = Xb[:, k:]
        g = self._g(w)
        Zy = state.get("Zy")
        if Zy is None:
            Zy = np.linalg.inv(self._Hyy_of(w))
        # the case sees its interior loads F_i and, through the interface, the force that holds it at y:
        # q_c = H F_i + H T f_y with f_y = Z_y (y − Tᵀ H F_i) (the interface forcing T f_y' is part of it)
        if state.get("Fc") is not None:
            fy = np.einsum("lcd,ld->lc", Zy, y - state["TyHF"])
            z = state["gq"] + g * (fy @ self._QT.T)
        else:
            fy = np.einsum("lcd,ld->lc", Zy, y)
            z = g * (fy @ self._QT.T)
        X[:, self._cd] = z @ self._modal.P.T
        return X

    def solve(self, freqs: np.ndarray, F: np.ndarray, interior: bool = True, cache: bool = False) -> np.ndarray:
        """X (L, n) for forcing amplitudes F (L, n) at line frequencies ``freqs`` (L,) [Hz].

        ``interior=False`` leaves the condensed case at its interface part (for iterations that only
        need what the rest of the model reads).  ``cache``: keep the retained inverses per frequency
        (iterative solvers solve the same lines again and again)."""
        freqs = np.asarray(freqs, float)
        F = np.asarray(F, complex)
        out = np.zeros(F.shape, complex)
        w = 2 * math.pi * freqs
        for s in range(0, len(w), BATCH):
            sl = slice(s, s + BATCH)
            Fb, st = self.retained_force(w[sl], F[sl])
            if cache:
                Xb = np.einsum("lij,lj->li", self._inverses(freqs[sl]), Fb)
            else:
                Xb = np.linalg.solve(self.dynamic_matrices(w[sl]), Fb[..., None])[..., 0]
            out[sl] = self.expand(w[sl], Xb, st, interior)
        return out

    def _inverses(self, freqs: np.ndarray) -> np.ndarray:
        """S(ω)⁻¹ (L, n_b, n_b) from a per-frequency cache (filled on demand; cleared when it would pass
        ``INVERSE_CACHE_BYTES``)."""
        keys = np.round(freqs, 9)
        cap = max(1, INVERSE_CACHE_BYTES // (16 * self.n_retained ** 2))
        if not hasattr(self, "_inv_index") or len(self._inv_index) + len(keys) > cap:
            self._inv_index, self._inv_store, self._inv_n = {}, np.zeros((0, self.n_retained, self.n_retained), complex), 0
        missing = np.array([i for i, k in enumerate(keys) if k not in self._inv_index], int)
        if len(missing):
            new = np.linalg.inv(self.dynamic_matrices(2 * math.pi * freqs[missing]))
            need = self._inv_n + len(missing)
            if need > len(self._inv_store):
                grown = np.zeros((max(need, 2 * len(self._inv_store)), self.n_retained, self.n_retained), complex)
                grown[:self._inv_n] = self._inv_store[:self._inv_n]
                self._inv_store = grown
            self._inv_store[self._inv_n:need] = new
            for j, i in enumerate(missing):
                self._inv_index[keys[i]] = self._inv_n + j
            self._inv_n = need
        return self._inv_store[[self._inv_index[k] for k in keys]]
