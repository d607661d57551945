"""The time-varying part of the gear train on Exudyn's step grid, for the Exudyn coupling objects."""
from __future__ import annotations

import numpy as np

from ..inertial import InertialModel


class OperatorTable:
    """The time-varying part as ``f(t) − L(t)·[q; q̇]`` (:meth:`InertialModel.operator_values`) on
    Exudyn's step grid t_k = t0 + k·(t_end − t0)/n (exactly the times Exudyn passes), evaluated for
    ``block`` steps at a time; off-grid times are evaluated directly.  One Newton call then costs one
    (nu × 2nu) product instead of the per-call operator assembly.

    For the prestep mode the block also carries the stiffness and damping parts as Exudyn sparse
    triplets (row, column, value) per step (:meth:`triplets`): a fresh
    ``MatrixContainer`` is then filled from a ready array (≈ 2 µs) instead of scanning the dense
    (nu × nu) matrix (≈ 4–7 µs), twice per step.  Zero values stay in (harmless in a sum of
    triplets).  The (block, n, 3) arrays are allocated once with their rows and columns and only
    their values are rewritten per block: the container copies its triplets, so reusing OUR array
    is safe (unlike refilling a container the object holds)."""

    def __init__(self, model: InertialModel, block: int = 64):
        self.model, self.B = model, block
        nu = model._nu
        model.operator_values(np.zeros(1))
        self.pat = model._op_pattern
        self.L = np.zeros((nu, 2 * nu))
        self._Lflat = self.L.reshape(-1)
        self.f = np.zeros(nu)
        self.t = np.nan
        self.grid = None
        self.k0, self.vals, self.fb = 0, None, None
        p = np.asarray(self.pat)
        if len(np.unique(p)) != len(p):
            raise AssertionError("operator pattern with repeated entries (triplets would sum them)")
        row, col = p // (2 * nu), p % (2 * nu)
        self._iK, self._iD = np.flatnonzero(col < nu), np.flatnonzero(col >= nu)
        self._rcK = np.column_stack([row[self._iK], col[self._iK]]).astype(float)
        self._rcD = np.column_stack([row[self._iD], col[self._iD] - nu]).astype(float)
        self._tK = np.empty((block, len(self._iK), 3))
        self._tD = np.empty((block, len(self._iD), 3))
        self._tK[:, :, :2] = self._rcK
        self._tD[:, :, :2] = self._rcD
        self._t_block = None       # k0 of the block whose values are in _tK, _tD

    def set_grid(self, t0: float, t_end: float, n: int):
        self.grid = (t0, (t_end - t0) / n, n)
        self.vals = None

    def at(self, t: float):
        if t == self.t:
            return
        v = None
        if self.grid is not None:
            t0, hh, n = self.grid
            k = int(round((t - t0) / hh))
            if 0 <= k <= n and t0 + k * hh == t:
                if self.vals is None or not (self.k0 <= k < self.k0 + len(self.fb)):
                    kk = np.arange(k, min(k + self.B, n + 1))
                    self.vals, self.fb = self.model.operator_values(t0 + kk * hh)
                    self.k0 = k
                    self._t_block = None
                v, f = self.vals[k - self.k0], self.fb[k - self.k0]
                self._kk = k - self.k0
        if v is None:
            v, f = self.model.operator_values(np.array([t]))
            v, f = v[0], f[0]
            self._kk = None
        self._v = v
        self._Lflat[self.pat] = v
        self.f = f
        self.t = t

    def triplets(self, t: float):
        """(K, D) at ``t`` as (n, 3) arrays of Exudyn sparse triplets, built for a block at a time."""
        self.at(t)
        if self._kk is None:
            v = self._v
            return (np.column_stack([self._rcK, v[self._iK]]), np.column_stack([self._rcD, v[self._iD]]))
        if self._t_block != self.k0:
            B = len(self.vals)
            self._tK[:B, :, 2] = self.vals[:, self._iK]
            self._tD[:B, :, 2] = self.vals[:, self._iD]
            self._t_block = self.k0
        return self._tK[self._kk], self._tD[self._kk]
