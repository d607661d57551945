"""One BLAS thread per worker, also after numpy is loaded (threadpoolctl, or a small stand-in for it).

Environment variables (``OMP_NUM_THREADS`` ...) only act before the BLAS library is loaded;
they are set for LocalCluster worker processes before they start.  In a process that already
has numpy (the serial executor, workers of an existing cluster), the OpenBLAS libraries that
numpy and scipy bundle are told directly through their ``*_set_num_threads`` entry points.
Identical thread counts make serial and distributed runs identical bit for bit.
"""
from __future__ import annotations

import ctypes
from contextlib import contextmanager

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS",
               "NUMEXPR_NUM_THREADS")


def _libraries():
    libs = []
    try:
        with open("/proc/self/maps") as f:
            paths = {line.split()[-1] for line in f if ".so" in line and ("blas" in line.lower() or "mkl" in line.lower())}
    except OSError:
        return libs
    for p in sorted(paths):
        try:
            libs.append(ctypes.CDLL(p))
        except OSError:
            pass
    return libs


def _entry_points():
    """(getter, setter) of each loaded OpenBLAS build (one pair per library)."""
    out = []
    for lib in _libraries():
        for pre, suffix in (("scipy_openblas", "64_"), ("scipy_openblas", ""), ("openblas", "64_"), ("openblas", "")):
            try:
                get = getattr(lib, f"{pre}_get_num_threads{suffix}")
                put = getattr(lib, f"{pre}_set_num_threads{suffix}")
            except AttributeError:
                continue
            get.restype = ctypes.c_int
            put.argtypes = [ctypes.c_int]
            out.append((get, put))
            break
    return out


@contextmanager
def single_thread():
    """Run the block with one BLAS/OpenMP thread (restored afterwards); best effort, never fails.

    threadpoolctl (OpenBLAS, MKL, OpenMP) when it is installed, else the OpenBLAS entry points.  Both act
    only on libraries already loaded, so numpy's and scipy's BLAS are loaded first (scipy's otherwise comes
    with the first ``scipy.linalg`` import inside the block and runs on every core)."""
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        threadpool_limits = None
    if threadpool_limits is not None:
        with threadpool_limits(1):
            yield
        return
    eps = _entry_points()
    saved = []
    for get, put in eps:
        try:
            saved.append((put, get()))
            put(1)
        except Exception:  # pragma: no cover
            pass
    try:
        yield
    finally:
        for put, n in reversed(saved):
            try:
                put(n)
            except Exception:  # pragma: no cover
                pass


def worker_environ() -> dict:
    return {v: "1" for v in THREAD_VARS}
