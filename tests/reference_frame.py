"""The frame-exact line solve as it was before issue 29 (commit d9479db, mbs/solvers/frame.py), kept for the
tests and benchmarks only as the reference path of :class:`mbs.solvers.frame.FrameSolver`: per forcing line
its own sideband window, one dense solve on the retained coordinates per line and sideband, the periodic
parts on every retained coordinate they touch, every sideband expanded to all DOFs before the merge."""
from __future__ import annotations

import math

import numpy as np

from mbs.model.lines import Lines
from mbs.solvers.line_solver import LineSolver

K_START = 3
K_MAX = 48
BATCH = 64
KEEP = 1e-12
class ReferenceFrameSolver:
    """Solves ``M q̈ + D(t) q̇ + K(t) q = F(t)`` with the periodic bearing law exactly and constant
    mesh stiffness (the left-hand side of the paper's Eq. 27, frames written physically)."""

    def __init__(self, system, K=None, D=None, tol: float = 1e-10):
        K = system.K if K is None else K
        D = system.D if D is None else D
        self.system = system
        self.tol = tol
        harm = list(system.frame_harmonics)
        extra = [h.K for h in harm] + [h.C for h in harm]
        self.ls = LineSolver.for_system(K, system.M, D, system, extra=extra)
        self.Omega = abs(system.Omega)
        self.info = dict(self.ls.info)
        if not harm:
            self.E = np.zeros(0, int)
            return
        proj = [(h.order, self.ls.project(h.K), self.ls.project(h.C)) for h in harm]
        touched = np.zeros(self.ls.n_retained, bool)
        for _, Kh, Ch in proj:
            for A in (Kh, Ch):
                nz = np.abs(A) > 0
                touched |= nz.any(axis=0) | nz.any(axis=1)
        self.E = np.flatnonzero(touched)
        E = self.E
        # two-sided harmonics on E: h -> (K̂_h, Ĉ_h)
        self.hat = {}
        for h, Kh, Ch in proj:
            self.hat[h] = (0.5 * Kh[np.ix_(E, E)], 0.5 * Ch[np.ix_(E, E)])
            self.hat[-h] = (0.5 * np.conj(Kh[np.ix_(E, E)]), 0.5 * np.conj(Ch[np.ix_(E, E)]))
        self.info.update(frame_coupled_coordinates=int(len(E)))

    @property
    def periodic(self) -> bool:
        return len(self.E) > 0

    def solve(self, F: Lines, interior: bool = True) -> Lines:
        """Response lines (DC included) to forcing lines ``F`` (vector amplitudes on the DOFs)."""
        if len(F.freqs) == 0:
            return Lines.zero((self.system.n,))
        if not self.periodic:
            X = self.ls.solve(F.freqs, F.amps, interior=interior)
            X[F.freqs == 0] = X[F.freqs == 0].real
            return Lines(F.freqs.copy(), X)
        fs, amps = [], []
        sidebands = []
        for s in range(0, len(F.freqs), BATCH):
            f_b, a_b, k_used = self._solve_batch(F.freqs[s:s + BATCH], F.amps[s:s + BATCH], interior)
            fs.append(f_b)
            amps.append(a_b)
            sidebands.append(k_used)
        self.info["sidebands"] = int(max(sidebands))
        return Lines.from_pairs(np.concatenate(fs), np.concatenate(amps), (self.system.n,))

    def _solve_batch(self, freqs, F, interior):
        """Every significant sideband of a batch of forcing lines, as unmerged (signed frequencies,
        amplitudes); each line's truncation K doubles until its outermost sidebands are below ``tol``."""
        w0 = 2 * math.pi * np.asarray(freqs, float)
        a = 0.5 * np.asarray(F, complex)             # analytic part; the conjugate follows by symmetry
        todo, K, k_used = np.arange(len(w0)), K_START, K_START
        fs, amps = [], []
        while len(todo):
            Xk, nu = self._sidebands(w0[todo], a[todo], K, interior)
            Y = np.abs(Xk).max(axis=2)                # (L, 2K+1)
            peak = Y.max(axis=1)
            done = (np.maximum(Y[:, 0], Y[:, -1]) <= self.tol * peak) | (K >= K_MAX)
            keep = (Y >= KEEP * peak[:, None]) & done[:, None]
            fs.append(nu[keep] / (2 * math.pi))
            amps.append(2.0 * Xk[keep])
            k_used = K
            todo, K = todo[~done], 2 * K
        return np.concatenate(fs), np.concatenate(amps), k_used

    def _sidebands(self, w0, a, K, interior):
        """X_k (L, 2K+1, n) and ν (L, 2K+1) for forcing amplitudes a (L, n) at ω0 (L,)."""
        ls, E = self.ls, self.E
        L, m = len(w0), len(E)
        ks = np.arange(-K, K + 1)
        nk = len(ks)
        nu = w0[:, None] + ks[None, :] * self.Omega                      # (L, nk)
        Fb, state0 = ls.retained_force(w0, a)
        S = ls.dynamic_matrices(nu.ravel()).reshape(L, nk, ls.n_retained, ls.n_retained)
        nb = ls.n_retained
        rhs = np.zeros((L, nk, nb, m + 1), complex)
        rhs[:, :, E, np.arange(m)] = 1.0
        rhs[:, K, :, m] = Fb
        sol = np.linalg.solve(S, rhs)                                     # S⁻¹[E, a]
        SinvE, Sinva = sol[..., :m], sol[:, K, :, m]
        G = SinvE[:, :, E, :]                                             # (L, nk, m, m)
        # block operator P: (P Y)_k = Σ_h (K̂_h + iν_{k−h} Ĉ_h) Y_{k−h}
        A = np.zeros((L, nk, m, nk, m), complex)
        for i in range(nk):
            A[:, i, :, i, :] = np.eye(m)
        for h, (Kh, Ch) in self.hat.items():
            for i in range(nk):
                j = i - h
                if 0 <= j < nk:
                    Pij = Kh[None] + 1j * nu[:, j][:, None, None] * Ch[None]     # (L, m, m)
                    A[:, i, :, j, :] += np.einsum("lab,lbc->lac", G[:, i], Pij)
        b = np.zeros((L, nk, m), complex)
        b[:, K] = Sinva[:, E]
        Y = np.linalg.solve(A.reshape(L, nk * m, nk * m), b.reshape(L, nk * m, 1))[..., 0].reshape(L, nk, m)
        PY = np.zeros((L, nk, m), complex)
        for h, (Kh, Ch) in self.hat.items():
            for i in range(nk):
                j = i - h
                if 0 <= j < nk:
                    Pij = Kh[None] + 1j * nu[:, j][:, None, None] * Ch[None]
                    PY[:, i] += np.einsum("lab,lb->la", Pij, Y[:, j])
        Xb = -np.einsum("lkam,lkm->lka", SinvE, PY)
        Xb[:, K] += Sinva
        out = np.zeros((L, nk, self.system.n), complex)
        for i in range(nk):
            st = state0 if i == K else {}
            out[:, i] = ls.expand(nu[:, i], Xb[:, i], st, interior)
        return out, nu
