"""Lowest eigenpairs of a sparse pencil (K, M): block shift-invert Krylov with Rayleigh-Ritz
(:func:`lowest_modes`) on a growing M-orthonormal basis kept in chunks (:class:`_Basis`)."""
from __future__ import annotations


import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg.blas import dgemm

from .factor import SPDSolver
from .sparse import parallel
from .threads import blas_threads

class _Basis:
    """Growing M-orthonormal basis kept in Fortran-ordered chunks of up to ``_BASIS_CHUNK`` columns.

    A chunk is reserved whole but its pages are touched only as columns are filled (a column is
    contiguous), so memory follows the filled columns (where the system refuses the reservation,
    a chunk holds just the block appended), and growing past a chunk adds one -- no
    copy (doubling one contiguous array would peak at old + new = 3x the basis).  Products with
    the basis are one GEMM per chunk, in place (BLAS ``beta = 1``) where they update a block."""

    def __init__(self, n: int, p: int, chunk: int | None = None):
        self.n, self.chunk = n, max(p, chunk or _BASIS_CHUNK)
        self.chunks: list[np.ndarray] = []
        self.m = 0

    def _parts(self, start: int = 0):
        """(chunk view, its first column) over the filled columns from ``start`` on."""
        first = 0
        for Q in self.chunks:
            a, b = max(start - first, 0), min(Q.shape[1], self.m - first)
            if b > a:
                yield Q[:, a:b], first + a
            first += Q.shape[1]

    def blocks(self, width: int):
        """The filled columns as views of at most ``width`` columns (products with a sparse matrix)."""
        for Q, _ in self._parts():
            for j in range(0, Q.shape[1], width):
                yield Q[:, j:j + width]

    def T_dot(self, Y: np.ndarray, start: int = 0) -> np.ndarray:
        """Qᵀ Y (the columns from ``start`` on)."""
        out = np.empty((self.m - start, Y.shape[1]))
        for Q, s in self._parts(start):
            out[s - start:s - start + Q.shape[1]] = Q.T @ Y
        return out

    def _gemm_into(self, out: np.ndarray, A: np.ndarray, alpha: float, start: int = 0) -> None:
        """out += alpha Q A (Q: the columns from ``start`` on), in place for a row-major ``out``."""
        if out.size == 0:
            return
        inplace = out.dtype == np.float64 and out.flags.c_contiguous
        for Q, s in self._parts(start):
            a = A[s - start:s - start + Q.shape[1]]
            if inplace:        # outᵀ += alpha aᵀ Qᵀ: outᵀ is Fortran-ordered, Q is used as stored
                r = dgemm(alpha, a.T, Q, beta=1.0, c=out.T, trans_b=1, overwrite_c=1)
                if not np.shares_memory(r, out):     # (f2py copied c after all)
                    out[...] = r.T
            else:
                out += alpha * (Q @ a)

    def dot(self, A: np.ndarray) -> np.ndarray:
        """Q A."""
        out = np.zeros((self.n, A.shape[1]))
        self._gemm_into(out, A, 1.0)
        return out

    def subtract_dot(self, X: np.ndarray, A: np.ndarray, start: int = 0) -> None:
        """X -= Q A in place, Q the columns from ``start`` on."""
        self._gemm_into(X, A, -1.0, start)

    def append(self, X: np.ndarray):
        j = 0
        while j < X.shape[1]:
            free = sum(Q.shape[1] for Q in self.chunks) - self.m
            if free == 0:
                try:
                    self.chunks.append(np.empty((self.n, self.chunk), order="F"))
                except MemoryError:      # (no overcommit: reserve only what this block needs)
                    self.chunks.append(np.empty((self.n, X.shape[1] - j), order="F"))
                free = self.chunks[-1].shape[1]
            Q = self.chunks[-1]
            r = Q.shape[1] - free
            k = min(free, X.shape[1] - j)
            Q[:, r:r + k] = X[:, j:j + k]
            self.m += k
            j += k


_BASIS_CHUNK = 256   # columns reserved per basis chunk (virtual until filled; see _Basis)


def _m_orth(X, M, basis: "_Basis | None" = None, local: int = 0):
    """M-orthonormalise block X against the M-orthonormal ``basis`` (classical Gram-Schmidt,
    two passes: "twice is enough"), then within itself.  Returns (X', M X', A, T) with
    X' = (X − Q A) T, Q the basis: the coefficients the Lanczos identities below need.

    ``local`` > 0: the first pass runs over the last ``local`` columns only.  A Lanczos block's
    large components lie in the last two blocks (the recurrence); what the rest holds is
    round-off and solve error, which the full second pass removes without cancellation, and the
    first pass over the whole basis would be a large part of the eigen solve."""
    MX = M @ X
    scale = np.einsum("ij,ij->j", X, MX).max()
    A = None
    if basis is not None and basis.m:
        A = np.zeros((basis.m, X.shape[1]))
        for start in ((max(basis.m - local, 0), 0) if local else (0, 0)):
            a = basis.T_dot(MX, start)
            basis.subtract_dot(X, a, start)
            A[start:] += a
            MX = M @ X
    G = X.T @ MX
    G = 0.5 * (G + G.T)
    w, U = np.linalg.eigh(G)
    keep = w > 1e-10 * scale
    T = U[:, keep] / np.sqrt(w[keep])
    return X @ T, MX @ T, A, T


# Convergence tolerance with inexact (single-precision) solves.  Their Krylov space is that of a
# slightly perturbed operator, and the relative change of the Ritz values stagnates near 5e-7;
# before that it contracts by 0.016-0.06 per step, so a step whose change is below 1e-4 leaves the
# values within ~0.06 x 1e-4 of their limit, one step before 1e-5 would stop.  A Craig-Bampton
# basis needs far less (its accuracy is held by the attachment modes; tests and the benchmark
# compare the superelement with double precision).
INEXACT_TOL = 1e-4

# Krylov block size of lowest_modes: smaller blocks need fewer Krylov vectors for the same modes,
# so less Gram-Schmidt and fewer right-hand sides, against more solve calls (each reads the whole
# factor); 16 was faster than 32 and 64 on the paper-scale and the default shells
EIGEN_BLOCK = 16

LAST_EIGEN: dict = {}    # diagnostics of the last lowest_modes call (rq_error, explicit_projection)


def lowest_modes(K: sp.spmatrix, M: sp.spmatrix, solver: SPDSolver, f_max: float, block: int | None = None,
                 max_vectors: int = 6000, tol: float = 1e-7, progress=None,
                 f_converge: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """All eigenpairs of (K, M) with f <= f_max (Hz), mass-normalised.

    ``f_converge`` (Hz, default ``f_max``): only the Ritz values up to it (and the first one
    above) are waited on; the pairs in (f_converge, f_max] are returned as they stand -- a
    margin band of basis vectors, as the level-1 shells' modes above the superelement cutoff.

    Block shift-invert Krylov (about 0) with Rayleigh-Ritz: each step is one multi-RHS
    solve with the kept factor of K (PARDISO solves many right-hand sides at once far
    faster than ARPACK's one-vector-at-a-time iteration); iterate until every Ritz value
    below ``f_max`` and the first one above it changed by less than ``tol`` (relative) in
    one step.  Ritz values converge quadratically in the vector error, so ``tol = 1e-7``
    leaves ~3e-4 in the vectors of the modes nearest the cutoff -- enough for a
    Craig-Bampton basis, whose accuracy is checked against the unreduced FE model in the
    tests (the frequencies themselves agree with ``tol = 1e-9`` to < 1e-9).

    The projected stiffness QᵀKQ is built from the Lanczos identities (K X_raw = M Q_l for the
    block just solved for) instead of products with K and the whole basis: one GEMM of the
    basis fewer per step.  The Rayleigh quotients of the returned vectors are checked against
    it (relative 1e-8) and the explicit projection is used if they disagree.
    """
    n = K.shape[0]
    lam_max = (2 * np.pi * f_max) ** 2
    lam_conv = lam_max if f_converge is None else (2 * np.pi * min(f_converge, f_max)) ** 2
    if not solver.exact:
        tol = max(tol, INEXACT_TOL)
    from .environment import choice
    if choice("REDUCED_CASE_EIGEN") == "arpack":
        return _arpack_modes(K, M, solver, f_max)
    p = min(block or EIGEN_BLOCK, n // 4 + 1)
    K, M = parallel(K), parallel(M)
    rng = np.random.default_rng(12345)
    basis = _Basis(n, p)
    with blas_threads():
        X, MX, _, _ = _m_orth(rng.standard_normal((n, p)), M)
    Kr = np.zeros((0, 0))
    prev = np.zeros(0)
    last = None                  # columns of the basis holding the block solved for next
    while True:
        Xraw = solver.solve(MX)
        with blas_threads():
            B0 = Xraw.T @ MX             # X_rawᵀ M Q_l (Q_l: the block solved for)
            m0 = basis.m
            del MX                       # (memory: one block fewer alive in _m_orth)
            X, MX, A, T = _m_orth(Xraw, M, basis, local=2 * p)
            del Xraw
            C, D = _projected_block(K, basis, Kr, X, A, T, B0, last, m0, solver.exact)
            Kr = np.block([[Kr, C], [C.T, 0.5 * (D + D.T)]])
            basis.append(X)
            last = np.arange(m0, basis.m)
            w2 = np.linalg.eigvalsh(Kr)           # values only while iterating (vectors once, below)
        m_tot = Kr.shape[0]
        nw = int(np.sum(w2 <= lam_max))
        nc = int(np.sum(w2 <= lam_conv))
        # stop when every value up to f_converge and the first one above it moved by < tol
        m = min(len(w2), nc + 1)
        change = np.abs(w2[:m] - prev[:m]) / w2[:m] if len(prev) >= m else np.array([np.inf])
        prev = w2
        if progress:
            progress(m_tot, dict(n_wanted=nw, change=float(change.max())))
        if (m > nc and change.max() < tol) or m_tot + p > min(max_vectors, n):   # nc = 0: no mode below the cutoff
            break
    return _ritz_pairs(K, basis, Kr, nw, lam_max, p)


def _projected_block(K, basis: "_Basis", Kr, X, A, T, B0, last, m0: int, exact: bool):
    """The new columns (C = Qᵀ K X, D = Xᵀ K X) of the projected stiffness for the block X.

    Without K: K X_raw = M Q_l, so with X = (X_raw − Q A) T and QᵀMQ = I
      Qᵀ K X = (E − Kr A) T,  Xᵀ K X = Tᵀ (B0 − EᵀA − AᵀE + Aᵀ Kr A) T
    (E = QᵀM Q_l: the unit columns of Q_l in the basis, zero for the random start block).
    Inexact (single-precision) solves break that identity: explicit products with K then."""
    if not exact:
        KX = K @ X
        C = basis.T_dot(KX) if m0 else np.zeros((0, X.shape[1]))
        return C, X.T @ KX
    if m0:                     # Q_l is the last block of the basis (columns ``last``)
        KrA = Kr @ A
        E = np.zeros_like(A)             # Qᵀ M Q_l (m × p, Xraw has the columns of Q_l)
        E[last] = np.eye(len(last))
        return (E - KrA) @ T, T.T @ (B0 + A.T @ KrA - A[last] - A[last].T) @ T
    return np.zeros((0, T.shape[1])), T.T @ B0 @ T


def _ritz_pairs(K, basis: "_Basis", Kr, nw: int, lam_max: float, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies [Hz] and M-orthonormal vectors of the ``nw`` lowest Ritz pairs (those up to
    ``lam_max`` [1/s^2] in the last step); the recurrence's Kr is checked against the Rayleigh
    quotients of the Ritz vectors (:data:`LAST_EIGEN`) and replaced by the explicit projection if
    they disagree."""
    with blas_threads():
        w2, Y = np.linalg.eigh(Kr)
        Phi = basis.dot(Y[:, :nw])
        rq = np.einsum("ij,ij->j", Phi, K @ Phi)
        LAST_EIGEN["rq_error"] = float(np.max(np.abs(rq - w2[:nw]) / w2[:nw])) if nw else 0.0
        LAST_EIGEN["explicit_projection"] = LAST_EIGEN["rq_error"] > 1e-8
        if LAST_EIGEN["explicit_projection"]:
            Kr = np.hstack([basis.T_dot(K @ Q) for Q in basis.blocks(p)])
            w2, Y = np.linalg.eigh(0.5 * (Kr + Kr.T))
            nw = int(np.sum(w2 <= lam_max))
            Phi = basis.dot(Y[:, :nw])
    f = np.sqrt(np.abs(w2[:nw])) / (2 * np.pi)
    return f, Phi


def _arpack_modes(K, M, solver, f_max, k0=40):
    n = K.shape[0]
    op = spla.LinearOperator((n, n), matvec=solver.solve, dtype=float)
    k = min(k0, n - 2)
    while True:
        w2, V = spla.eigsh(K, k=k, M=M, sigma=0.0, which="LM", OPinv=op, tol=1e-10)
        o = np.argsort(w2)
        w2, V = w2[o], V[:, o]
        f = np.sqrt(np.abs(w2)) / (2 * np.pi)
        if f[-1] >= f_max or k >= n - 2:
            break
        k = min(int(k * (f_max / f[-1]) ** 2 * 1.15) + 10, n - 2)
    keep = f <= f_max
    return f[keep], V[:, keep]