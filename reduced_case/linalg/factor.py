"""Sparse SPD factorisation: MKL PARDISO if available, else SuperLU (:class:`SPDSolver`).

PARDISO is called directly (matrix type 2, real SPD, upper triangle, zero-based indices,
METIS ordering) and the factor is kept: ``pypardiso.spsolve`` would re-hash and copy the
matrix on every solve.
"""
from __future__ import annotations

import atexit
import ctypes
import os
import shutil
import tempfile
import time

os.environ.setdefault("KMP_BLOCKTIME", "0")  # PARDISO's OpenMP threads must not spin between calls

import numpy as np  # noqa: E402  (after KMP_BLOCKTIME: MKL reads it when it loads)
import scipy.sparse as sp  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

from gearbox_base.units import ConfigError  # noqa: E402


class SingularStiffness(ConfigError):
    """A stiffness matrix that is singular: the body is not fully constrained."""


def pardiso_library():
    """pypardiso's solver wrapper (MKL PARDISO and MKL itself), or None without pypardiso or MKL."""
    try:
        from pypardiso.pardiso_wrapper import PyPardisoSolver   # loads MKL: only where PARDISO is used
    except Exception:
        return None
    try:
        return PyPardisoSolver()
    except Exception:
        return None


_USER_OOC_CORE = os.environ.get("MKL_PARDISO_OOC_MAX_CORE_SIZE")   # MB; if the user set it, it stays
_OOC_DIRS: set = set()      # out-of-core factor folders alive; removed at exit too (Ctrl-C: GBs of files)


def _remove_ooc_dirs():
    for d in list(_OOC_DIRS):
        shutil.rmtree(d, ignore_errors=True)
        _OOC_DIRS.discard(d)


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
    again at paper scale."""
    from .environment import factor_memory_gb
    gb = factor_memory_gb()
    return int(gb * 1024 ** 3) if gb is not None else int(0.4 * _physical_memory_bytes())




# Single-precision PARDISO factors (auto) from this size on: above ~0.25 M DOF the factorisation
# and the solves dominate a reduction, and single precision halves both.  The solves are then
# accurate to ~3e-4 -- the reduction bases are used in Rayleigh-Ritz projections with the
# double-precision matrices, whose eigenvalue and static-compliance errors are quadratic in the
# basis error (tests: single = double reduction).
SINGLE_PRECISION_MIN_DOF = 250_000
SINGLE_PRECISION_MAX_ERROR = 1e-2   # random-solve error above which a single factor is redone in double:
# the reduction errors are quadratic in it
SINGLE_PRECISION_MAX_REFINE_RATIO = 0.5   # ... and its contraction by one refinement step (~ cond x eps):
# ~1 for a (nearly) singular matrix


class SPDSolver:
    """Factor a sparse symmetric positive definite matrix once, solve many right-hand sides.

    ``out_of_core`` (PARDISO only): ``"auto"`` (default, or ``REDUCED_CASE_OUT_OF_CORE`` =
    auto/always/never) keeps the factor in memory unless PARDISO's own estimate after the
    analysis exceeds :func:`factor_memory_budget_bytes`; then the factor goes to files in a
    private temporary folder (MKL's out-of-core mode, iparm[59] = 2, with half the in-core
    estimate, at most the budget, in memory: ``MKL_PARDISO_OOC_MAX_CORE_SIZE``) which :meth:`free`
    deletes.  Solves then read the factor back: fast while the OS keeps the files cached,
    disk-bound otherwise.

    ``precision`` (PARDISO only): ``"auto"`` (default, or ``REDUCED_CASE_FACTOR_PRECISION`` =
    auto/single/double) factors in single precision from :data:`SINGLE_PRECISION_MIN_DOF` DOF on,
    in double below.  A single factor whose random-solve error exceeds
    :data:`SINGLE_PRECISION_MAX_ERROR`, or which one step of iterative refinement does not
    contract by :data:`SINGLE_PRECISION_MAX_REFINE_RATIO` (an ill-conditioned or singular
    matrix), is redone in double (``precision_note`` says why).  :attr:`exact` tells callers
    which one they got; :attr:`solve_error` is the single factor's random-solve error."""

    def __init__(self, A: sp.spmatrix, name: str = "K", backend: str | None = None, out_of_core: str | bool | None = None,
                 precision: str | None = None):
        A = sp.csr_matrix(A)
        self.n = A.shape[0]
        self.name = name
        from .environment import choice
        if precision is None:
            precision = choice("REDUCED_CASE_FACTOR_PRECISION")
        if precision not in ("auto", "single", "double"):
            raise ConfigError(f"precision: {precision!r}; choose auto, single or double")
        if out_of_core is None:
            out_of_core = choice("REDUCED_CASE_OUT_OF_CORE")
        out_of_core = {True: "always", False: "never"}.get(out_of_core, out_of_core)
        if out_of_core not in ("auto", "always", "never"):
            raise ConfigError(f"out_of_core: {out_of_core!r}; choose auto, always or never")
        self._ooc_mode = out_of_core
        self.out_of_core = False
        self._ooc_dir = None
        self.factor_memory_estimate = None
        backend = backend or choice("REDUCED_CASE_SOLVER") or ("pardiso" if self.n > 3000 else "splu")
        self._w = None
        if backend == "pardiso":
            self._w = pardiso_library()
            if self._w is None:
                backend = "splu"
        self.backend = backend
        if backend != "pardiso":
            precision = "double"
        elif precision == "auto":
            precision = "single" if self.n >= SINGLE_PRECISION_MIN_DOF else "double"
        self.precision = precision
        self.precision_note = ""
        t = time.perf_counter()
        if backend == "pardiso" and precision == "single":
            err, ratio = np.inf, np.inf
            try:
                self._factor_pardiso(A, single=True)
                err, ratio = self._single_quality(A)
            except (SingularStiffness, RuntimeError) as e:
                self.precision_note = str(e)
            if not (err <= SINGLE_PRECISION_MAX_ERROR and ratio <= SINGLE_PRECISION_MAX_REFINE_RATIO):
                self.free()            # refactor in double (and judge singularity there)
                self.precision = "double"
                self.precision_note = (f"single-precision factor refused (random-solve error {err:.1e}, limit "
                                       f"{SINGLE_PRECISION_MAX_ERROR:g}; refinement ratio {ratio:.2f}, limit "
                                       f"{SINGLE_PRECISION_MAX_REFINE_RATIO:g}) {self.precision_note}").strip()
        if backend == "pardiso" and self.precision == "double":
            self._factor_pardiso(A)
        elif backend != "pardiso":
            try:
                self._lu = spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A",
                                     options=dict(SymmetricMode=True))
                self.nnz_factor = int(self._lu.L.nnz)
            except RuntimeError as e:
                raise SingularStiffness(f"{name}: singular stiffness matrix (the body is not constrained: {e})") from None
        self.factor_time = time.perf_counter() - t
        self._check(A)

    # ---------------------------------------------------------------- PARDISO
    def _factor_pardiso(self, A, single: bool = False):
        self._w = w = self._w or pardiso_library()      # (None again after a refused single factor's free())
        self._dtype = np.float32 if single else np.float64
        self._ia, self._ja, self._a = _upper_triangle(A, self._dtype)
        self._pt = np.zeros(64, np.int64)
        ip = np.zeros(64, np.int32)
        ip[0] = 1    # not default
        ip[1] = 3    # METIS nested dissection, OpenMP-parallel
        ip[7] = 0    # no iterative refinement
        ip[9] = 13
        ip[17] = -1  # report nnz(L)
        ip[20] = 1   # Bunch-Kaufman (unused for SPD)
        ip[23] = 1   # two-level parallel factorisation
        ip[27] = 1 if single else 0   # single-precision factor and solves (see SINGLE_PRECISION_MIN_DOF)
        ip[34] = 1   # zero-based indexing
        self._iparm = ip
        self._mkl = w._mkl_pardiso
        err = self._call(11, np.zeros((self.n, 1)))[1]
        if err == 0:
            # PARDISO's estimate of the in-core memory after the analysis (iparm[15] + iparm[16], KB)
            self.factor_memory_estimate = 1024 * int(ip[15] + ip[16])
            if self._ooc_mode == "always" or (self._ooc_mode == "auto"
                                              and self.factor_memory_estimate > factor_memory_budget_bytes()):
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

    def _call(self, phase, b, x=None):
        """One PARDISO call; the solution goes to ``x`` (Fortran-ordered, the factor's dtype) if given."""
        b = np.asfortranarray(b, dtype=self._dtype)
        x = np.zeros_like(b) if x is None else x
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
        """Release the factor (and an out-of-core factor's files)."""
        if self.backend == "pardiso" and self._w is not None:
            self._call(-1, np.zeros((self.n, 1)))
            # MKL keeps freed factor memory in its own pool (resident, GBs at paper scale); hand it
            # back to the system
            lib = getattr(self._w, "libmkl", None)
            if lib is not None:
                lib.mkl_free_buffers()
            self._w = None
        self._a = self._ia = self._ja = None
        if self._ooc_dir is not None:
            shutil.rmtree(self._ooc_dir, ignore_errors=True)
            _OOC_DIRS.discard(self._ooc_dir)
            self._ooc_dir = None

    def __del__(self):
        try:
            self.free()
        except Exception:
            pass

    # ---------------------------------------------------------------- solve
    def solve(self, B, block: int = 256, out: np.ndarray | None = None) -> np.ndarray:
        """K⁻¹ B for a dense (n,) / (n, k) or a sparse (n, k) B (densified a block at a time,
        straight into the factor's precision).  ``out`` (n, k), for a 2-D B: written in place and returned --
        PARDISO writes straight into it when it is Fortran-ordered in the factor's dtype (no
        solution copy: the paper-scale seat modes)."""
        if sp.issparse(B):
            B2 = sp.csc_matrix(B)
            vec = False
            dt = self._dtype if self.backend == "pardiso" else np.float64

            def cols(s, e):
                return B2[:, s:e].astype(dt).toarray(order="F")
        else:
            B = np.asarray(B, float)
            vec = B.ndim == 1
            B2 = B[:, None] if vec else B

            def cols(s, e):
                return B2[:, s:e]
        if out is None:
            out = np.empty(B2.shape)
        elif vec or out.shape != B2.shape:
            raise ValueError(f"out: shape {out.shape}, expected {B2.shape} (2-D right-hand sides only)")
        direct = self.backend == "pardiso" and out.dtype == self._dtype and out.flags.f_contiguous
        for s in range(0, B2.shape[1], block):
            e = min(s + block, B2.shape[1])
            if self.backend == "pardiso":
                x, err = self._call(33, cols(s, e), out[:, s:e] if direct else None)
                if err != 0:
                    raise RuntimeError(f"PARDISO solve with {self.name} failed with error {err}")
                if not direct:
                    out[:, s:e] = x             # (float32 -> float64 for a single-precision factor)
            else:
                out[:, s:e] = self._lu.solve(np.asfortranarray(cols(s, e)))
        return out[:, 0] if vec else out

    @property
    def factor_bytes(self) -> int:
        """Size of the factor's entries (nnz(L) x 4 or 8 bytes)."""
        return int(self.nnz_factor) * (4 if self.precision == "single" else 8)

    @property
    def exact(self) -> bool:
        """False for a single-precision factor: its solves carry a relative error of ~1e-4
        (``solve_error``), so callers must not rely on K X = B holding to round-off."""
        return self.precision == "double"

    def _random_solves(self, A, refine: int = 0) -> list[float]:
        """Relative errors of a solve for a random solution (the worst case: it excites the
        stiffest modes, where the factor's round-off is amplified by the condition number), then
        after each of ``refine`` steps of iterative refinement in double.  Sets ``solve_error``."""
        x = np.random.default_rng(1).standard_normal(self.n)
        b = A @ x
        y = self.solve(b)
        errs = [float(np.linalg.norm(y - x) / np.linalg.norm(x))]
        for _ in range(refine):
            y += self.solve(b - A @ y)
            errs.append(float(np.linalg.norm(y - x) / np.linalg.norm(x)))
        errs = [e if np.isfinite(e) else np.inf for e in errs]
        self.solve_error = errs[0]
        return errs

    def _single_quality(self, A) -> tuple[float, float]:
        """(random-solve error, its ratio after one step of iterative refinement in double).
        The ratio is ~ cond(A) x float32 round-off: < 1 for a matrix single precision can
        factor, ~1 for a (nearly) singular one, whose null directions the random-solve error alone
        can miss."""
        e0, e1 = self._random_solves(A, refine=1)      # (non-finite errors come back as inf)
        if np.inf in (e0, e1):
            return np.inf, np.inf
        return e0, (e1 / e0 if e0 > 0 else 0.0)

    def _check(self, A):
        """A free (unconstrained) body gives a numerically singular matrix without a
        factorisation error: detect it by the residual of one solve."""
        if self.precision == "single":      # judged when accepted (a singular matrix is refused there)
            return
        err = self._random_solves(A)[0]
        if not np.isfinite(err) or err > 1e-3:
            raise SingularStiffness(f"{self.name}: singular stiffness matrix (solve error {err:.1e}) -- the body is not fully constrained (fix feet / masters)")



def _upper_triangle(A: sp.csr_matrix, dtype) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indptr, indices, data) of the upper triangle of a square CSR matrix, int32 indices sorted
    within rows, data in ``dtype``: one mask over the entries (scipy's ``triu`` goes through COO,
    seconds at paper scale)."""
    if not A.has_sorted_indices:
        A = A.sorted_indices()
    n = A.shape[0]
    rows = np.repeat(np.arange(n, dtype=np.int32), np.diff(A.indptr))
    keep = A.indices >= rows
    del rows
    # row starts of the kept entries: the cumulative kept count at the old row starts
    ck = np.zeros(len(keep) + 1, np.int64 if len(keep) >= 2 ** 31 else np.int32)
    np.cumsum(keep, out=ck[1:])
    ia = ck[A.indptr].astype(np.int32)
    return ia, A.indices[keep].astype(np.int32), np.ascontiguousarray(A.data[keep], dtype)
