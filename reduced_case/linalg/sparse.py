"""Sparse matrix times dense block: MKL's sparse BLAS (:class:`MKLSparse`) or row blocks in
threads (:class:`ParallelSparse`), chosen by :func:`parallel`."""
from __future__ import annotations

import ctypes
import functools
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import scipy.sparse as sp

from .factor import pardiso_library


class _Descr(ctypes.Structure):      # MKL's struct matrix_descr
    _fields_ = [("type", ctypes.c_int), ("mode", ctypes.c_int), ("diag", ctypes.c_int)]


@functools.lru_cache(maxsize=1)
def _mkl_sparse_lib():
    w = pardiso_library()
    lib = getattr(w, "libmkl", None)
    if lib is None or not hasattr(lib, "mkl_sparse_d_mm"):
        return None
    lib.mkl_sparse_d_mm.argtypes = [ctypes.c_int, ctypes.c_double, ctypes.c_void_p, _Descr, ctypes.c_int,
                                    ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_void_p,
                                    ctypes.c_int]
    lib.mkl_sparse_destroy.argtypes = [ctypes.c_void_p]
    return lib


class MKLSparse:
    """A CSR matrix applied to dense blocks by MKL's sparse BLAS (``mkl_sparse_d_mm``, row-major
    blocks, OpenMP threads), the fastest of the three on the shells' matrices.  The matrix arrays are shared with ``A`` where their dtypes allow (no copy)."""

    _GENERAL = _Descr(20, 40, 50)      # SPARSE_MATRIX_TYPE_GENERAL, fill mode and diagonal unused

    def __init__(self, A: sp.spmatrix, lib):
        A = sp.csr_matrix(A)
        self.A, self.shape, self._lib = A, A.shape, lib
        self._keep = (A.indptr.astype(np.int32, copy=False), A.indices.astype(np.int32, copy=False),
                      np.ascontiguousarray(A.data, np.float64))
        ip, ix, v = self._keep
        self._h = ctypes.c_void_p()
        st = lib.mkl_sparse_d_create_csr(ctypes.byref(self._h), 0, ctypes.c_int(A.shape[0]), ctypes.c_int(A.shape[1]),
                                         ctypes.c_void_p(ip.ctypes.data), ctypes.c_void_p(ip.ctypes.data + 4),
                                         ctypes.c_void_p(ix.ctypes.data), ctypes.c_void_p(v.ctypes.data))
        if st != 0:
            raise RuntimeError(f"mkl_sparse_d_create_csr failed with status {st}")

    def __matmul__(self, X):
        X = np.asarray(X)
        vec = X.ndim == 1
        X2 = X[:, None] if vec else X
        # a column slice of a row-major block is passed with its row stride (ldx): no copy
        if not (X2.dtype == np.float64 and X2.strides[1] == 8 and X2.strides[0] % 8 == 0
                and X2.strides[0] >= 8 * X2.shape[1]):
            X2 = np.ascontiguousarray(X2, dtype=np.float64)
        p = X2.shape[1]
        ldx = X2.strides[0] // 8 if X2.shape[0] > 1 else p
        out = np.empty((self.shape[0], p))
        if p:
            st = self._lib.mkl_sparse_d_mm(10, 1.0, self._h, self._GENERAL, 101, X2.ctypes.data, p, ldx, 0.0,
                                           out.ctypes.data, p)
            if st != 0:
                raise RuntimeError(f"mkl_sparse_d_mm failed with status {st}")
        return out[:, 0] if vec else out

    def __del__(self):
        try:
            self._lib.mkl_sparse_destroy(self._h)
        except Exception:
            pass


class ParallelSparse:
    """A CSR matrix seen as row blocks, one per core, so that ``A @ X`` runs the blocks in
    threads: scipy's sparse kernels release the GIL.  The blocks are views of ``A`` (no copy)."""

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
            ParallelSparse._pool = ThreadPoolExecutor(max(2, os.cpu_count() or 2), thread_name_prefix="spmm")

        def run(i):
            a, b = self.rows[i]
            out[a:b] = self.parts[i] @ X

        list(ParallelSparse._pool.map(run, range(len(self.parts))))
        return out


def parallel(A) -> "MKLSparse | ParallelSparse":
    """``A`` as a fast sparse-times-dense-block operator: MKL's sparse BLAS where MKL is
    present, row blocks in threads otherwise (``REDUCED_CASE_SPMM=threads`` forces the latter)."""
    if isinstance(A, (MKLSparse, ParallelSparse)):
        return A
    from .environment import choice
    lib = _mkl_sparse_lib() if choice("REDUCED_CASE_SPMM") == "mkl" else None
    return MKLSparse(A, lib) if lib is not None else ParallelSparse(A)
