"""Sparse SPD factorisation (MKL PARDISO if available, else SuperLU) and shift-invert Lanczos.

PARDISO is called directly (matrix type 2, real SPD, upper triangle, zero-based indices,
METIS ordering) and the factor is kept: ``pypardiso.spsolve`` would re-hash and copy the
matrix on every solve.
"""
from __future__ import annotations

import ctypes
import os
import time

os.environ.setdefault("KMP_BLOCKTIME", "0")  # PARDISO's OpenMP threads must not spin between calls

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from mbs.units import ConfigError


class SingularStiffness(ConfigError):
    pass


def _pardiso_lib():
    try:
        import pypardiso  # noqa: F401
        from pypardiso.pardiso_wrapper import PyPardisoSolver
    except Exception:
        return None
    try:
        return PyPardisoSolver()
    except Exception:
        return None


_USER_OOC_CORE = os.environ.get("MKL_PARDISO_OOC_MAX_CORE_SIZE")   # MB; if the user set it, it stays
_OOC_DIRS: set = set()      # out-of-core factor folders alive; removed at exit too (Ctrl-C: GBs of files)


def _remove_ooc_dirs():
    import shutil
    for d in list(_OOC_DIRS):
        shutil.rmtree(d, ignore_errors=True)
        _OOC_DIRS.discard(d)


import atexit  # noqa: E402

atexit.register(_remove_ooc_dirs)


def _physical_memory_bytes() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return 16 * 1024 ** 3


def factor_memory_budget_bytes() -> int:
    """In-core budget for one PARDISO factor: ``REDUCED_CASE_FACTOR_MEMORY_GB`` or 40 % of the
    physical memory (9.6 GB on a 24 GiB machine).  Rule: the factor is the largest array of a
    reduction, the eigen basis, the stiffness and mass and the attachment blocks need about as much
    again at paper scale (measured: 13.0 GB peak with a 7 GB inner-shell factor)."""
    v = os.environ.get("REDUCED_CASE_FACTOR_MEMORY_GB")
    if v:
        try:
            gb = float(v)
        except ValueError:
            raise ConfigError(f"REDUCED_CASE_FACTOR_MEMORY_GB: a number of GB expected, got {v!r}") from None
        if not gb > 0:
            raise ConfigError(f"REDUCED_CASE_FACTOR_MEMORY_GB: must be > 0, got {v!r}")
        return int(gb * 1024 ** 3)
    return int(0.4 * _physical_memory_bytes())


class SPDSolver:
    """Factor a sparse symmetric positive definite matrix once, solve many right-hand sides.

    ``out_of_core`` (PARDISO only): ``"auto"`` (default, or ``REDUCED_CASE_OUT_OF_CORE`` =
    auto/always/never) keeps the factor in memory unless PARDISO's own estimate after the
    analysis exceeds :func:`factor_memory_budget_bytes`; then the factor goes to files in a
    private temporary folder (MKL's out-of-core mode, iparm[59] = 2, with half the in-core
    estimate, at most the budget, in memory: ``MKL_PARDISO_OOC_MAX_CORE_SIZE``) which :meth:`free`
    deletes.  Solves then read the factor back: fast while the OS keeps the files cached,
    disk-bound otherwise."""

    def __init__(self, A: sp.spmatrix, name: str = "K", backend: str | None = None, out_of_core: str | bool | None = None):
        A = sp.csr_matrix(A)
        self.n = A.shape[0]
        self.name = name
        if out_of_core is None:
            out_of_core = os.environ.get("REDUCED_CASE_OUT_OF_CORE", "auto")
        out_of_core = {True: "always", False: "never"}.get(out_of_core, out_of_core)
        if out_of_core not in ("auto", "always", "never"):
            raise ConfigError(f"out_of_core: {out_of_core!r}; choose auto, always or never")
        self._ooc_mode = out_of_core
        self.out_of_core = False
        self._ooc_dir = None
        self.factor_memory_estimate = None
        backend = backend or os.environ.get("REDUCED_CASE_SOLVER") or ("pardiso" if self.n > 3000 else "splu")
        self._w = None
        if backend == "pardiso":
            self._w = _pardiso_lib()
            if self._w is None:
                backend = "splu"
        self.backend = backend
        t = time.perf_counter()
        if backend == "pardiso":
            self._factor_pardiso(A)
        else:
            try:
                self._lu = spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A",
                                     options=dict(SymmetricMode=True))
                self.nnz_factor = int(self._lu.L.nnz)
            except RuntimeError as e:
                raise SingularStiffness(f"{name}: singular stiffness matrix (the body is not constrained: {e})") from None
        self.factor_time = time.perf_counter() - t
        self._check(A)

    # ---------------------------------------------------------------- PARDISO
    def _factor_pardiso(self, A):
        w = self._w
        U = sp.triu(A, format="csr")
        U.sort_indices()
        self._ia = U.indptr.astype(np.int32)
        self._ja = U.indices.astype(np.int32)
        self._a = np.ascontiguousarray(U.data, np.float64)
        self._pt = np.zeros(64, np.int64)
        ip = np.zeros(64, np.int32)
        ip[0] = 1    # not default
        ip[1] = 3    # METIS nested dissection, OpenMP-parallel (analysis 17 s -> 10 s at 0.94 M DOF)
        ip[7] = 0    # no iterative refinement
        ip[9] = 13
        ip[17] = -1  # report nnz(L)
        ip[20] = 1   # Bunch-Kaufman (unused for SPD)
        ip[23] = 1   # two-level parallel factorisation
        ip[34] = 1   # zero-based indexing
        self._iparm = ip
        self._mkl = w._mkl_pardiso
        err = self._call(11, np.zeros((self.n, 1)))[1]
        if err == 0:
            # PARDISO's estimate of the in-core memory after the analysis (iparm[15] + iparm[16], KB)
            self.factor_memory_estimate = 1024 * int(ip[15] + ip[16])
            if self._ooc_mode == "always" or (self._ooc_mode == "auto"
                                              and self.factor_memory_estimate > factor_memory_budget_bytes()):
                import tempfile
                self._ooc_dir = tempfile.mkdtemp(prefix="pardiso-ooc-")
                _OOC_DIRS.add(self._ooc_dir)
                os.environ["MKL_PARDISO_OOC_PATH"] = self._ooc_dir + os.sep
                # in-memory part of the out-of-core factor: half PARDISO's in-core estimate (MKL
                # needs its largest fronts in memory: 2000 MB gave error -2 at 1.6 M DOF), at most
                # the budget, at least MKL's default 2000 MB; MKL_PARDISO_OOC_MAX_CORE_SIZE set by
                # the user (MB) wins
                if _USER_OOC_CORE is None:
                    core = max(2000 * 2 ** 20, min(factor_memory_budget_bytes(), self.factor_memory_estimate // 2))
                    os.environ["MKL_PARDISO_OOC_MAX_CORE_SIZE"] = str(int(core // 2 ** 20))
                os.environ["MKL_PARDISO_OOC_KEEP_FILE"] = "1"
                ip[59] = 2
                self.out_of_core = True
            err = self._call(22, np.zeros((self.n, 1)))[1]
        if err != 0:          # no phase -1 after a failed factorisation (MKL crashes there)
            self._w = None
            self.free()
        if err == -4 or err == -7:
            raise SingularStiffness(f"{self.name}: singular (or indefinite) stiffness matrix -- the body is not fully constrained")
        if err == -2:
            raise MemoryError(f"{self.name}: not enough memory for the PARDISO factor (estimate "
                              f"{(self.factor_memory_estimate or 0) / 1e9:.1f} GB in core, out of core: {self.out_of_core}); "
                              "lower REDUCED_CASE_FACTOR_MEMORY_GB or use a coarser mesh")
        if err != 0:
            raise RuntimeError(f"PARDISO factorisation of {self.name} failed with error {err}")
        self.nnz_factor = int(ip[17])

    def _call(self, phase, b):
        b = np.asfortranarray(b, dtype=np.float64)
        x = np.zeros_like(b)
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        f64 = ctypes.POINTER(ctypes.c_double)
        self._mkl(self._pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), ctypes.byref(ctypes.c_int32(1)),
                  ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(2)), ctypes.byref(ctypes.c_int32(phase)),
                  ctypes.byref(ctypes.c_int32(self.n)), self._a.ctypes.data_as(f64), self._ia.ctypes.data_as(i32),
                  self._ja.ctypes.data_as(i32), np.zeros(1, np.int32).ctypes.data_as(i32),
                  ctypes.byref(ctypes.c_int32(b.shape[1])), self._iparm.ctypes.data_as(i32),
                  ctypes.byref(ctypes.c_int32(0)), b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(err))
        return x, err.value

    def free(self):
        if self.backend == "pardiso" and self._w is not None:
            self._call(-1, np.zeros((self.n, 1)))
            self._w = None
        if self._ooc_dir is not None:
            import shutil
            shutil.rmtree(self._ooc_dir, ignore_errors=True)
            _OOC_DIRS.discard(self._ooc_dir)
            self._ooc_dir = None

    def __del__(self):
        try:
            self.free()
        except Exception:
            pass

    # ---------------------------------------------------------------- solve
    def solve(self, B: np.ndarray, block: int = 256) -> np.ndarray:
        B = np.asarray(B, float)
        vec = B.ndim == 1
        B2 = B[:, None] if vec else B
        out = np.empty_like(B2)
        for s in range(0, B2.shape[1], block):
            e = min(s + block, B2.shape[1])
            if self.backend == "pardiso":
                x, err = self._call(33, B2[:, s:e])
                if err != 0:
                    raise RuntimeError(f"PARDISO solve with {self.name} failed with error {err}")
                out[:, s:e] = x
            else:
                out[:, s:e] = self._lu.solve(np.asfortranarray(B2[:, s:e]))
        return out[:, 0] if vec else out

    def _check(self, A):
        """A free (unconstrained) body gives a numerically singular matrix without a
        factorisation error: detect it by the residual of one solve."""
        rng = np.random.default_rng(1)
        x = rng.standard_normal(self.n)
        b = A @ x
        y = self.solve(b)
        err = np.linalg.norm(y - x) / np.linalg.norm(x)
        if not np.isfinite(err) or err > 1e-3:
            raise SingularStiffness(f"{self.name}: singular stiffness matrix (solve error {err:.1e}) -- the body is not fully constrained (fix feet / masters)")


class ParallelSparse:
    """A CSR matrix seen as row blocks, one per core, so that ``A @ X`` runs the blocks in
    threads: scipy's sparse kernels release the GIL (measured 1.8x on 2 cores for a
    64-column block of a 1e6-DOF stiffness).  The blocks are views of ``A`` (no copy)."""

    _pool = None

    def __init__(self, A: sp.spmatrix, n_threads: int | None = None):
        A = sp.csr_matrix(A)
        self.A = A
        self.shape = A.shape
        n = max(1, n_threads or os.cpu_count() or 1)
        # split rows so that every block holds about the same number of nonzeros
        cuts = np.searchsorted(A.indptr, np.linspace(0, A.nnz, n + 1)).clip(0, A.shape[0])
        cuts[0], cuts[-1] = 0, A.shape[0]
        self.rows = [(int(a), int(b)) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
        self.parts = [sp.csr_matrix((A.data[A.indptr[a]:A.indptr[b]], A.indices[A.indptr[a]:A.indptr[b]],
                                     A.indptr[a:b + 1] - A.indptr[a]), shape=(b - a, A.shape[1]), copy=False)
                      for a, b in self.rows]

    def __matmul__(self, X):
        X = np.asarray(X)
        if len(self.parts) == 1 or X.size < 20000:
            return self.A @ X
        out = np.empty((self.shape[0],) + X.shape[1:], np.result_type(self.A.dtype, X.dtype))
        if ParallelSparse._pool is None:
            from concurrent.futures import ThreadPoolExecutor
            ParallelSparse._pool = ThreadPoolExecutor(max(2, os.cpu_count() or 2), thread_name_prefix="spmm")

        def run(i):
            a, b = self.rows[i]
            out[a:b] = self.parts[i] @ X

        list(ParallelSparse._pool.map(run, range(len(self.parts))))
        return out


def parallel(A) -> "ParallelSparse":
    return A if isinstance(A, ParallelSparse) else ParallelSparse(A)


def _blas_threads(n: int | None = None):
    """Context with ``n`` BLAS threads (default: all cores) for the dense Gram-Schmidt and
    Rayleigh-Ritz GEMMs, which dominate the eigen solve; PARDISO solves run between them,
    so its OpenMP threads and OpenBLAS's never compute at the same time."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(n or os.cpu_count() or 1, user_api="blas")


class _Basis:
    """Growing M-orthonormal basis kept in ONE contiguous array (one GEMM per projection
    instead of one per block)."""

    def __init__(self, n: int, p: int):
        self.Q = np.empty((n, 8 * p))
        self.m = 0

    @property
    def view(self) -> np.ndarray:
        return self.Q[:, :self.m]

    def append(self, X: np.ndarray):
        if self.m + X.shape[1] > self.Q.shape[1]:
            Q = np.empty((self.Q.shape[0], 2 * (self.m + X.shape[1])))
            Q[:, :self.m] = self.Q[:, :self.m]
            self.Q = Q
        self.Q[:, self.m:self.m + X.shape[1]] = X
        self.m += X.shape[1]


def _m_orth(X, M, basis: "_Basis | None" = None):
    """M-orthonormalise block X against the M-orthonormal ``basis`` (classical Gram-Schmidt,
    two passes: "twice is enough"), then within itself.  Returns (X', M X', A, T) with
    X' = (X − Q A) T, Q the basis: the coefficients the Lanczos identities below need."""
    MX = M @ X
    scale = np.einsum("ij,ij->j", X, MX).max()
    A = None
    if basis is not None and basis.m:
        Q = basis.view
        A = np.zeros((basis.m, X.shape[1]))
        for _ in range(2):
            a = Q.T @ MX
            X -= Q @ a
            A += a
            MX = M @ X
    G = X.T @ MX
    G = 0.5 * (G + G.T)
    w, U = np.linalg.eigh(G)
    keep = w > 1e-10 * scale
    T = U[:, keep] / np.sqrt(w[keep])
    return X @ T, MX @ T, A, T


LAST_EIGEN: dict = {}    # diagnostics of the last lowest_modes call (rq_error, explicit_projection)


def lowest_modes(K: sp.spmatrix, M: sp.spmatrix, solver: SPDSolver, f_max: float, block: int | None = None,
                 max_vectors: int = 6000, tol: float = 1e-7, progress=None) -> tuple[np.ndarray, np.ndarray]:
    """All eigenpairs of (K, M) with f <= f_max (Hz), mass-normalised.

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
    it (relative 1e-8; measured 1.5e-10 on the default shells) and the explicit projection is
    used if they disagree.
    """
    n = K.shape[0]
    lam_max = (2 * np.pi * f_max) ** 2
    if os.environ.get("REDUCED_CASE_EIGEN") == "arpack":
        return _arpack_modes(K, M, solver, f_max)
    # block 32: fewer Krylov vectors than 64 for the same modes, so less Gram-Schmidt (default
    # shells: 41k DOF 5.3 -> 4.1 s, 53k DOF 11.0 -> 9.4 s; 0.94 M DOF 256 vs 384 vectors for 39 modes)
    p = min(block or 32, n // 4 + 1)
    K, M = parallel(K), parallel(M)
    rng = np.random.default_rng(12345)
    basis = _Basis(n, p)
    with _blas_threads():
        X, MX, _, _ = _m_orth(rng.standard_normal((n, p)), M)
    Kr = np.zeros((0, 0))
    prev = np.zeros(0)
    last = None                  # columns of the basis holding the block solved for next
    while True:
        Xraw = solver.solve(MX)
        with _blas_threads():
            B0 = Xraw.T @ MX             # X_rawᵀ M Q_l (Q_l: the block solved for)
            m0 = basis.m
            X, MX, A, T = _m_orth(Xraw, M, basis)
            # Rayleigh-Ritz without K: K X_raw = M Q_l, so with X = (X_raw − Q A) T and QᵀMQ = I
            #   Qᵀ K X = (E − Kr A) T,  Xᵀ K X = Tᵀ (B0 − EᵀA − AᵀE + Aᵀ Kr A) T
            # (E = QᵀM Q_l: the unit columns of Q_l in the basis, zero for the random start block)
            if m0:                       # Q_l is the last block of the basis (columns ``last``)
                KrA = Kr @ A
                E = np.zeros_like(A)             # Qᵀ M Q_l (m × p, Xraw has the columns of Q_l)
                E[last] = np.eye(len(last))
                C = (E - KrA) @ T
                D = T.T @ (B0 + A.T @ KrA - A[last] - A[last].T) @ T
            else:
                C, D = np.zeros((0, T.shape[1])), T.T @ B0 @ T
            Kr = np.block([[Kr, C], [C.T, 0.5 * (D + D.T)]])
            basis.append(X)
            last = np.arange(m0, basis.m)
            w2 = np.linalg.eigvalsh(Kr)           # values only while iterating (vectors once, below)
        m_tot = Kr.shape[0]
        nw = int(np.sum(w2 <= lam_max))
        # stop when every wanted value and the first one above the cutoff moved by < tol
        m = min(len(w2), nw + 1)
        change = np.abs(w2[:m] - prev[:m]) / w2[:m] if len(prev) >= m else np.array([np.inf])
        prev = w2
        if progress:
            progress(m_tot, dict(n_wanted=nw, change=float(change.max())))
        if (m > nw and change.max() < tol) or m_tot + p > min(max_vectors, n):   # nw = 0: no mode below the cutoff
            break
    with _blas_threads():
        w2, Y = np.linalg.eigh(Kr)
        Phi = basis.view @ Y[:, :nw]
        # the recurrence's Kr is checked against the Rayleigh quotients of the Ritz vectors
        rq = np.einsum("ij,ij->j", Phi, K @ Phi)
        LAST_EIGEN["rq_error"] = float(np.max(np.abs(rq - w2[:nw]) / w2[:nw])) if nw else 0.0
        LAST_EIGEN["explicit_projection"] = LAST_EIGEN["rq_error"] > 1e-8
        if LAST_EIGEN["explicit_projection"]:
            Q = basis.view
            Kr = Q.T @ (K @ Q)
            w2, Y = np.linalg.eigh(0.5 * (Kr + Kr.T))
            nw = int(np.sum(w2 <= lam_max))
            Phi = Q @ Y[:, :nw]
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
