"""The reduced case's receptance from its state-space modes, and the interface it is seen through.

``A = [[0, I], [−M⁻¹K, −M⁻¹C]] = V Λ V⁻¹ ⇒ H(ω) = (K − ω²M + iωC)⁻¹ = P · diag(1/(iω − λ_r)) · Q``:
exact for non-proportional damping (the isolator dashpots).  The decomposition is taken in
mass-normalised coordinates with the velocity scaled by the geometric mean frequency ``s`` (the state
``[Lᵀx; Lᵀẋ/s]``, M = LLᵀ), which balances the stiff shell modes against the isolator modes: the
receptance then agrees with a direct solve to ~1e-12 instead of ~1e-9 (the velocity rows of the plain
state are |λ| times the displacement rows, 3·10⁴ apart).  The modes are stored as the real ones, then
the complex ones with Im λ > 0, then their conjugates, and ``V⁻¹`` comes from the inverse of the real
eigenvector basis, so conjugate modes carry exactly conjugate P columns and Q rows: a sum over the modes
of a real signal then needs only real products (:meth:`CaseModal.real_stack`).
"""
from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

CHECK_TOL = 1e-8          # relative error of the modal case receptance vs a direct solve
RANK_TOL = 1e-12          # singular values of the coupling rows below this (relative) span nothing
_cache: "OrderedDict[str, tuple]" = OrderedDict()     # key -> (CaseModal | None, (M, K, C))
_CACHE_SIZE = 8


@dataclass
class CaseModal:
    lam: np.ndarray           # (2 n,) state-space eigenvalues [1/s]: real, then Im > 0, then their conjugates
    P: np.ndarray             # (n, 2 n)
    Q: np.ndarray             # (2 n, n)
    check_error: float
    n_real: int               # real eigenvalues first; then n_pair complex ones and their conjugates
    n_pair: int
    symmetric: bool = False   # M, K, C symmetric: the receptance is a symmetric matrix

    def coefficients(self, z: np.ndarray) -> np.ndarray:
        return pair_coefficients(z, self.n_real, self.n_pair)

    def real_stack(self, X: np.ndarray) -> np.ndarray:
        return pair_stack(X, self.n_real, self.n_pair)


def pair_coefficients(z: np.ndarray, a: int, p: int) -> np.ndarray:
    """Weights (L, 2n) per mode (``a`` real modes, ``p`` with Im λ > 0, their conjugates) -> the weights
    (L, 2n) of :func:`pair_stack`'s rows: Σ_r z_r X_r = Σ_j c_j R_j when the conjugate modes' X are the
    conjugates (and the real modes' X real)."""
    zp, zc = z[:, a:a + p], z[:, a + p:]
    return np.concatenate([z[:, :a], zp + zc, 1j * (zp - zc)], axis=1)


def pair_stack(X: np.ndarray, a: int, p: int) -> np.ndarray:
    """(2n, k) per-mode quantities (conjugate modes: conjugate rows) -> their real rows
    [Re X_real; Re X_+; Im X_+]."""
    return np.ascontiguousarray(np.concatenate([X[:a].real, X[a:a + p].real, X[a:a + p].imag]))


def mixed_product(c: np.ndarray, R: np.ndarray) -> np.ndarray:
    """c @ R for complex c (L, N) and real R (N, k), as one real product."""
    L = c.shape[0]
    out = np.concatenate([c.real, c.imag]) @ R
    return out[:L] + 1j * out[L:]


def _paired(lam, V):
    """Order (real | Im > 0 | conjugates) and the real eigenvector basis, or None if the eigenvalues are
    not in exactly conjugate adjacent pairs."""
    pos = np.flatnonzero(lam.imag > 0)
    real = np.flatnonzero(lam.imag == 0)
    if len(pos) and (pos[-1] + 1 >= len(lam) or np.any(lam[pos + 1] != np.conj(lam[pos]))
                     or np.any(V[:, pos + 1] != np.conj(V[:, pos]))):
        return None
    if len(real) + 2 * len(pos) != len(lam):
        return None
    order = np.concatenate([real, pos, pos + 1])
    W = np.concatenate([V[:, real].real, V[:, pos].real, V[:, pos].imag], axis=1)
    return order, W, len(real), len(pos)


def decompose(M, K, C):
    """(λ, P, Q, n_real, n_pair) of ``M q̈ + C q̇ + K q`` from its scaled state (module docstring;
    M symmetric positive definite, K and C any), or None."""
    n = len(M)
    try:
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return None
    Li = np.linalg.inv(L)
    Kt, Ct = Li @ K @ Li.T, Li @ C @ Li.T
    w2 = np.linalg.eigvalsh(0.5 * (Kt + Kt.T))
    s = math.sqrt(math.sqrt(max(w2[-1], 1e-300) * max(w2[0], 1e-12 * w2[-1], 1e-300)))
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = s * np.eye(n)
    A[n:, :n] = -Kt / s
    A[n:, n:] = -Ct
    lam, V = np.linalg.eig(A)
    pr = _paired(lam, V)
    if pr is None:
        return None
    order, W, a, p = pr
    try:
        Wi = np.linalg.inv(W)
    except np.linalg.LinAlgError:
        return None
    Vi = np.concatenate([Wi[:a], 0.5 * (Wi[a:a + p] - 1j * Wi[a + p:]), 0.5 * (Wi[a:a + p] + 1j * Wi[a + p:])])
    Vr = V[:, order]
    return lam[order], Li.T @ Vr[:n], (Vi[:, n:] @ Li) / s, a, p


def case_modal(M, K, C) -> CaseModal | None:
    """State-space decomposition of a substructure (cached by content, and by identity for the same
    arrays), or None if it fails the accuracy check."""
    for entry, arrays in _cache.values():
        if all(a is b for a, b in zip(arrays, (M, K, C))):
            return entry
    key = hashlib.sha1(b"".join(np.ascontiguousarray(a).tobytes() for a in (M, K, C))).hexdigest()
    if key in _cache:
        _cache.move_to_end(key)
        entry = _cache[key][0]
        _cache[key] = (entry, (M, K, C))
        return entry
    out = None
    dec = decompose(M, K, C)
    if dec is not None:
        lam, P, Q, a, p = dec
        wmax = float(np.abs(lam).max())
        err = 0.0
        rhs = np.random.default_rng(0).standard_normal((len(M), 3))
        for w in (0.0, math.sqrt(wmax * max(np.abs(lam).min(), 1e-12)), 0.5 * wmax):
            x_ref = np.linalg.solve(K - w * w * M + 1j * w * C, rhs)
            x = P @ ((Q @ rhs) / (1j * w - lam)[:, None])
            err = max(err, float(np.linalg.norm(x - x_ref) / np.linalg.norm(x_ref)))
        if err <= CHECK_TOL:
            out = CaseModal(lam, P, Q, err, a, p, all(np.array_equal(A, A.T) for A in (M, K, C)))
    _cache[key] = (out, (M, K, C))      # the arrays themselves: an identity hit is then never stale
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
