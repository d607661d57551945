"""Sparse linear algebra of the reduction: SPD factorisation (:mod:`.factor`), sparse-times-block
products (:mod:`.sparse`), the lowest eigenpairs of a pencil (:mod:`.eigen`) and thread limits
(:mod:`.threads`)."""
from .eigen import EIGEN_BLOCK, INEXACT_TOL, LAST_EIGEN, lowest_modes
from .factor import (SINGLE_PRECISION_MAX_ERROR, SINGLE_PRECISION_MAX_REFINE_RATIO, SINGLE_PRECISION_MIN_DOF, SPDSolver,
                     SingularStiffness, factor_memory_budget_bytes)
from .sparse import MKLSparse, ParallelSparse, parallel
from .threads import blas_threads, pardiso_threads

__all__ = ["EIGEN_BLOCK", "INEXACT_TOL", "LAST_EIGEN", "lowest_modes", "SINGLE_PRECISION_MAX_ERROR",
           "SINGLE_PRECISION_MAX_REFINE_RATIO", "SINGLE_PRECISION_MIN_DOF", "SPDSolver", "SingularStiffness",
           "factor_memory_budget_bytes", "MKLSparse", "ParallelSparse", "parallel", "blas_threads", "pardiso_threads"]
