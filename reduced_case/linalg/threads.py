"""Thread limits around PARDISO and the dense BLAS of the eigen solver."""
from __future__ import annotations

import os

from threadpoolctl import threadpool_limits


def pardiso_threads():
    """Context for code that calls PARDISO: OpenBLAS on one thread (its spinning threads and
    PARDISO's OpenMP threads fight for the cores otherwise), MKL left free -- limiting "blas"
    limits PARDISO too."""
    return threadpool_limits(limits={"openblas": 1})


def blas_threads(n: int | None = None):
    """Context with ``n`` BLAS threads (default: all cores) for the dense Gram-Schmidt and
    Rayleigh-Ritz GEMMs, which dominate the eigen solve; PARDISO solves run between them,
    so its OpenMP threads and OpenBLAS's never compute at the same time."""
    return threadpool_limits(n or os.cpu_count() or 1, user_api="blas")
