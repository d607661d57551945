"""Solve ``(K − ω²M + iωD)·X = F`` for many frequency lines — the one dynamic-stiffness solve
shared by the Fourier (paper Eq. 27), the frame-exact and the exact periodic solvers.

Direct path: one batched dense LU per line (``n`` DOFs, ~(8/3)n³ flops).

Condensed path (a reduced case is attached): the rest of the model touches the case only through a
few combinations of its DOFs — the rows of the bearings and supports on the bore masters (the bore
translations, the pin bores carried to the gear plane by their rotations, the mean of the pins at
the encased plane).  ``T`` (n_case × r, orthonormal) spans them; ``y = Tᵀ q_case`` are the
interface coordinates.  The case's receptance comes from a once-computed state-space modal
decomposition of the case alone (:mod:`.case_modal`: exact for non-proportional damping, e.g. the
isolator dashpots), ``H(ω) = P · diag(1/(iω − λ_r)) · Q``, so each line needs only ``H_yy = Tᵀ H T``
(one real GEMM over the modes for all lines; its upper triangle when the case is symmetric), the case's
dynamic stiffness at the interface ``Z_y = H_yy⁻¹`` (r × r) and a solve on the retained
coordinates ``b`` = gear train + y, whose matrix is the train's own part (projected on T) plus
``Z_y``; a force on the case enters as ``Z_y Tᵀ H F_c``.  The whole case is recovered from the
interface: ``q_c = H F_c − H T Z_y (Tᵀ H F_c − y)`` (skipped with ``interior=False``, which leaves
``q_c = T y``: exactly what every train element reads).  Cost per line O(n_b³ + 2 n_case·r²)
instead of O(n³); the sums over conjugate modes are taken as real products.  The modal inverse is
checked against a direct solve at three frequencies when it is built; if the eigenvectors are too
ill-conditioned for ``CHECK_TOL`` (near-defective damping) the direct path is used instead and that
choice is recorded in ``info``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .case_modal import case_modal, interface_basis, mixed_product

BATCH = 256               # lines per batched step
INVERSE_CACHE_BYTES = 800 * 2 ** 20   # retained dynamic-stiffness inverses kept for repeated solves


def _as_index(ix: np.ndarray):
    """A slice for a contiguous ascending index array, else the array."""
    if len(ix) and np.array_equal(ix, np.arange(ix[0], ix[0] + len(ix))):
        return slice(int(ix[0]), int(ix[0]) + len(ix))
    return ix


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
        self._other, self._cd = np.setdiff1d(np.arange(n), cd), cd
        # contiguous DOF ranges (the assembler puts the case last) index as views, not fancy copies
        other, self._c = _as_index(self._other), _as_index(cd)
        self._o = other
        # the rest of the model reaches the case through its case columns and rows (the case's own
        # matrices taken out of the case block)
        rest = [(A, B) for A, B in ((self.K, Kc), (self.M, Mc), (self.D, Cc))]

        def case_blocks(mats):
            """The nonzero rows of every block of ``mats`` acting on (or reached from) the case DOFs."""
            out = []
            for A, sub in mats:
                Acc = self._block(A, self._c, self._c)
                Acc = Acc - sub if sub is not None else Acc
                for B in (self._block(A, other, self._c), Acc, self._block(A, self._c, other).T, Acc.T):
                    for part in ((B.real, B.imag) if np.iscomplexobj(B) else (B,)):
                        part = part[np.any(part != 0, axis=1)]
                        if part.size:
                            out.append(part)
            return out
        # the directions the periodic parts (``extra``) touch come first, so that they stay few coordinates
        T1 = interface_basis(case_blocks([(A, None) for A in self.extra]), len(cd))
        T2 = interface_basis([b - (b @ T1) @ T1.T for b in case_blocks(rest)], len(cd))
        T = np.hstack([T1, T2 - T1 @ (T1.T @ T2)])
        T, _ = np.linalg.qr(T) if T.shape[1] else (T, None)
        if T.shape[1] == len(cd):
            self.info.update(reason="every case DOF is coupled: nothing to condense")
            return
        modal = case_modal(Mc, Kc, Cc)
        if modal is None:
            self.info.update(reason="case state-space modes too ill-conditioned")
            return
        self._modal, self._T = modal, T
        r = T.shape[1]
        nb = len(self._other) + r
        self._nb, self._r = nb, r
        self._bb = [self.project(A, sub) for A, sub in rest]
        TP, QT = T.T @ modal.P, modal.Q @ T                                   # (r, 2n), (2n, r)
        self._TP, self._QT = TP, QT
        # per mode the r × r matrix of H_yy, as real rows; its upper triangle when the case is symmetric
        sym = modal.symmetric
        iu = np.triu_indices(r) if sym else np.unravel_index(np.arange(r * r), (r, r))
        self._Hidx = iu
        self._Hstack = modal.real_stack(TP[iu[0]].T * QT[:, iu[1]])
        self._Pstack = modal.real_stack(modal.P.T)                          # (2n, n_case)
        self.info.update(path="condensed", n_case=len(cd), n_coupled=r, n_retained=nb,
                         case_check_error=modal.check_error)

    @staticmethod
    def _block(A, rows, cols):
        """A[rows, cols] for index arrays or slices (a slice gives a view or a one-sided fancy copy)."""
        if isinstance(rows, slice) or isinstance(cols, slice):
            return A[rows, cols]
        return A[np.ix_(rows, cols)]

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

    def project(self, A: np.ndarray, sub: np.ndarray | None = None) -> np.ndarray:
        """An (n, n) matrix on the retained coordinates (exact for matrices whose case rows and columns
        lie in the interface space); ``sub`` is taken from its case block first."""
        if not self.condensed:
            return A
        o, c, T = self._o, self._c, self._T
        Acc = self._block(A, c, c)
        Acc = Acc - sub if sub is not None else Acc
        top = np.hstack([self._block(A, o, o), self._block(A, o, c) @ T])
        bottom = np.hstack([T.T @ self._block(A, c, o), T.T @ Acc @ T])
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

    def dynamic_matrices(self, w: np.ndarray, H: np.ndarray | None = None) -> np.ndarray:
        """S(ω) (L, n_b, n_b) on the retained coordinates for angular frequencies ω [rad/s] (any sign);
        ``H``: the case's interface receptance at ω if already known (:meth:`case_receptance`)."""
        w = np.asarray(w, float)
        w2, jw = (w ** 2)[:, None, None], 1j * w[:, None, None]
        if not self.condensed:
            return self.K[None] - w2 * self.M[None] + jw * self.D[None]
        S = self._bb[0][None] - w2 * self._bb[1][None] + jw * self._bb[2][None]
        k = len(self._other)
        S[:, k:, k:] += np.linalg.inv(self.case_receptance(w)[1] if H is None else H)
        return S

    def _g(self, w):
        return 1.0 / (1j * np.asarray(w, float)[:, None] - self._modal.lam[None, :])      # (L, 2 n_case)

    def case_receptance(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(g, H_yy): the case's modal weights 1/(iω − λ_r) (L, 2 n_case) and its receptance on the
        interface coordinates (L, r, r) at ω [rad/s]."""
        g = self._g(w)
        r, (i, j) = self._r, self._Hidx
        h = mixed_product(self._modal.coefficients(g), self._Hstack)
        H = np.empty((len(g), r, r), complex)
        H[:, i, j] = h
        H[:, j, i] = h
        return g, H

    def _Hyy_of(self, w):
        return self.case_receptance(w)[1]

    def _case_motion(self, z):
        """q_c = P z for modal weights z (L, 2 n_case)."""
        return mixed_product(self._modal.coefficients(z), self._Pstack)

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

    def expand(self, w: np.ndarray, Xb: np.ndarray, state: dict, interior: bool = True, gH=None) -> np.ndarray:
        """(L, n) solution on every DOF from the retained solution (``interior``: recover the case;
        ``gH``: :meth:`case_receptance` at ω if already known)."""
        if not self.condensed:
            return Xb
        X = self.from_retained(Xb)
        if not interior:
            return X
        k = len(self._other)
        y = Xb[:, k:]
        interior_load = state.get("Fc") is not None
        # the case sees its interior loads F_i and, through the interface, the force that holds it at y:
        # q_c = H F_i + H T f_y with f_y = Z_y (y − Tᵀ H F_i) (the interface forcing T f_y' is part of it)
        yi = y - state["TyHF"] if interior_load else y
        g, H = self.case_receptance(w) if gH is None else gH
        Zy = state.get("Zy")
        fy = np.einsum("lcd,ld->lc", Zy, yi) if Zy is not None else np.linalg.solve(H, yi[..., None])[..., 0]
        z = g * (fy @ self._QT.T)
        if interior_load:
            z += state["gq"]
        X[:, self._cd] = self._case_motion(z)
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
