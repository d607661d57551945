"""Steady-state line solves with the exact, carrier-angle-periodic bearing law.

A fixed-frame film or spring on a carrier-frame body (the carrier's journals, the case-referenced
support of the differential ring) has generalised matrices ``K̄ + Re Σ_h K_h e^{ihΩt}`` (h = 1, 2;
:mod:`mbs.model.coupling`).  The response to a forcing line at ω then holds the sidebands ω + kΩ.  This
module solves that exactly (to a stated truncation) for any set of forcing lines: it is the
"H̄⁻¹" of the paper's method once the frame coupling is written physically, and it reduces to the
plain line solve when the law is constant.

Method, per forcing line (complex analytic part a·e^{iωt}, the real signal being it plus its
conjugate): unknowns X_k at ν_k = ω + kΩ, |k| ≤ K,

    S(ν_k) X_k + Σ_{h≠0} B (K̂_h + iν_{k−h} Ĉ_h) Bᵀ X_{k−h} = a δ_k0,

with S the mean dynamic stiffness on the line solver's retained coordinates, K̂_{±h} = K_h/2,
conj(K_h)/2 on ``B``: a real orthonormal basis of the few directions the periodic parts read and load
(the relative motions of the carrier journals and of the differential ring's support, 4 each; its rank,
not the coordinates they touch).  With Y_k = Bᵀ X_k and G_k = Bᵀ S_k⁻¹ B (a small receptance) the
coupled sidebands are one dense system of (2K+1)·m unknowns, ``(I + G P) Y = Bᵀ S_0⁻¹ a δ``; then
X_k = δ_k0 S_0⁻¹ a − S_k⁻¹ B (P Y)_k.  K starts at ``K_START`` and grows by half until the outermost
sidebands carry less than ``tol`` of the largest.  Lines are independent, so forcing lines one fH apart
are simply superposed; the lines of a batch share one factorisation per distinct sideband frequency, and
the response is merged on the retained coordinates before the case interior is recovered, once per
output line (the recovery is linear in the interface motion).
"""
from __future__ import annotations

import math

import numpy as np

from ..model.lines import Lines
from .line_solver import LineSolver
from .ports import port_solver

K_START = 3
K_MAX = 48
BATCH = 128
KEEP = 1e-12      # sidebands below this fraction of their forcing line's largest response are dropped
RANK_TOL = 1e-12  # singular values (relative) of the scaled periodic parts below this span nothing
BLOCK_BYTES = 256 * 2 ** 20   # the coupled sideband systems of one chunk of lines


def periodic_basis(mats, n: int) -> np.ndarray:
    """Real orthonormal basis (n × m) of the joint column and row spaces of the complex (n, n) ``mats``."""
    blocks = []
    for A in mats:
        s = np.abs(A).max(initial=0.0)
        if s > 0:
            A = A / s
            blocks += [A.real, A.imag, A.real.T, A.imag.T]
    if not blocks:
        return np.zeros((n, 0))
    U, sv, _ = np.linalg.svd(np.hstack(blocks), full_matrices=False)
    return np.ascontiguousarray(U[:, sv > RANK_TOL * sv[0]])


class FrameSolver:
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
        proj = [(h.order, self.ls.project(h.K), self.ls.project(h.C)) for h in harm]
        self.B = B = periodic_basis([A for _, Kh, Ch in proj for A in (Kh, Ch)], self.ls.n_retained)
        self.hat = {}     # two-sided harmonics on B: h -> (K̂_h, Ĉ_h)
        for h, Kh, Ch in proj:
            Kb, Cb = B.T @ Kh @ B, B.T @ Ch @ B
            self.hat[h] = (0.5 * Kb, 0.5 * Cb)
            self.hat[-h] = (0.5 * np.conj(Kb), 0.5 * np.conj(Cb))
        self.ports = port_solver(self.ls, B) if harm else None
        if harm:
            self.info.update(frame_coupled_coordinates=int(B.shape[1]),
                             frame_receptance="train modes" if self.ports is not None else "factorised")

    @property
    def periodic(self) -> bool:
        return self.B.shape[1] > 0

    def solve(self, F: Lines, interior: bool = True) -> Lines:
        """Response lines (DC included) to forcing lines ``F`` (vector amplitudes on the DOFs)."""
        if len(F.freqs) == 0:
            return Lines.zero((self.system.n,))
        if not self.periodic:
            X = self.ls.solve(F.freqs, F.amps, interior=interior)
            X[F.freqs == 0] = X[F.freqs == 0].real
            return Lines(F.freqs.copy(), X)
        fs, amps, sidebands = [], [], []
        self._memo = []           # (keys [Hz], g, H) of every slot: the expansion's lines are among them
        for s in range(0, len(F.freqs), BATCH):
            f_b, a_b, k_used = self._solve_batch(F.freqs[s:s + BATCH], F.amps[s:s + BATCH])
            fs.append(f_b)
            amps.append(a_b)
            sidebands.append(k_used)
        self.info["sidebands"] = int(max(sidebands))
        Xb = Lines.from_pairs(np.concatenate(fs), np.concatenate(amps), (self.ls.n_retained,))
        X = self._expand(Xb, F, interior)
        self._memo = []
        return X

    def _expand(self, Xb: Lines, F: Lines, interior: bool) -> Lines:
        """Every DOF of the merged retained lines; the forcing at a line's frequency gives the case interior
        its own loads back."""
        n, ls = self.system.n, self.ls
        Fu = np.zeros((len(Xb.freqs), n), complex)
        kf, kx = np.round(F.freqs, 9), np.round(Xb.freqs, 9)
        pos = np.minimum(np.searchsorted(kx, kf), max(len(kx) - 1, 0))
        hit = kx[pos] == kf if len(kx) else np.zeros(len(kf), bool)
        Fu[pos[hit]] = F.amps[hit]
        w = 2 * math.pi * Xb.freqs
        gH = self._recall(np.round(Xb.freqs, 9)) if interior and ls.condensed else None
        _, st = ls.retained_force(w, Fu) if np.any(Fu) else (None, {})
        X = ls.expand(w, Xb.amps, st, interior, gH)
        X[Xb.freqs == 0] = X[Xb.freqs == 0].real
        return Lines(Xb.freqs.copy(), X)

    def _recall(self, keys):
        """(g, H) at line keys [Hz] from the slots solved (computed afresh where one is missing)."""
        if not self._memo:
            return None
        k = np.concatenate([m[0] for m in self._memo])
        g = np.concatenate([m[1] for m in self._memo])
        H = np.concatenate([m[2] for m in self._memo])
        k, first = np.unique(k, return_index=True)
        pos = np.minimum(np.searchsorted(k, keys), len(k) - 1)
        if not np.all(k[pos] == keys):
            return None
        return g[first[pos]], H[first[pos]]

    def _solve_batch(self, freqs, F):
        """Every significant sideband of a batch of forcing lines on the retained coordinates, as unmerged
        (signed frequencies [Hz], amplitudes); each line's truncation K grows by half until its outermost
        sidebands are below ``tol``."""
        w0 = 2 * math.pi * np.asarray(freqs, float)
        Fb, st = self.ls.retained_force(w0, 0.5 * np.asarray(F, complex))  # analytic part; conjugate by symmetry
        ports = self.ports if st.get("Fc") is None else None     # loads inside the case: factorise S
        todo, K, k_used = np.arange(len(w0)), K_START, K_START
        fs, amps = [], []
        m = self.B.shape[1]
        while len(todo):
            chunk = max(1, int(BLOCK_BYTES // (16 * 3 * ((2 * K + 1) * m) ** 2)))
            done_all = []
            for c in range(0, len(todo), chunk):
                sel = todo[c:c + chunk]
                Xk, nu = self._sidebands(w0[sel], Fb[sel], K, ports)
                Y = np.abs(Xk).max(axis=2)                # (L, 2K+1)
                peak = Y.max(axis=1)
                done = (np.maximum(Y[:, 0], Y[:, -1]) <= self.tol * peak) | (K >= K_MAX)
                keep = (Y >= KEEP * peak[:, None]) & done[:, None]
                fs.append(nu[keep] / (2 * math.pi))
                amps.append(2.0 * Xk[keep])
                done_all.append(done)
            k_used = K
            todo, K = todo[~np.concatenate(done_all)], min(K + max(1, K // 2), K_MAX)
        return np.concatenate(fs), np.concatenate(amps), k_used

    def _sidebands(self, w0, Fb, K, ports=None):
        """X_k (L, 2K+1, n_b) on the retained coordinates and ν (L, 2K+1) for retained forcing Fb (L, n_b)
        at ω0 (L,).  The mean system is solved once per distinct |ν| of the chunk (S(−ν) = conj S(ν)):
        factorised where a forcing line sits, through the train's modes (``ports``) at the sidebands,
        whose response is a small fraction of their line's (the modal route is ~1e-10 relative, the
        factorisation ~1e-12)."""
        B = self.B
        L, m = len(w0), B.shape[1]
        nk = 2 * K + 1
        nu = w0[:, None] + np.arange(-K, K + 1)[None, :] * self.Omega              # (L, nk)
        neg = nu < 0
        _, first, inv = np.unique(np.round(np.abs(nu).ravel() / (2 * math.pi), 9), return_index=True,
                                  return_inverse=True)
        idx = inv.reshape(L, nk)
        wu = np.abs(nu).ravel()[first]
        gH = self.ls.case_receptance(wu) if self.ls.condensed else (None, None)
        self._memo.append((np.round(wu / (2 * math.pi), 9), *gH))
        lu = np.zeros(len(wu), bool)
        lu[idx[:, K]] = True
        if ports is None:
            lu[:] = True
        at = np.cumsum(lu) - 1                                                      # slot -> LU slot
        S_lu = self.ls.dynamic_matrices(wu[lu], None if gH[1] is None else gH[1][lu])
        rhs = np.zeros((int(lu.sum()), B.shape[0], m + 1), complex)
        rhs[:, :, :m] = B
        shared = len(np.unique(idx[:, K])) < L or np.any(neg[:, K])
        if not shared:
            rhs[at[idx[:, K]], :, m] = Fb
        sol = np.linalg.solve(S_lu, rhs)
        SB = sol[..., :m]
        x0 = np.linalg.solve(self.ls.dynamic_matrices(w0), Fb[..., None])[..., 0] if shared else \
            sol[at[idx[:, K]], :, m]
        if ports is not None:
            op = ports.slots(wu, gH[1])
            Gu = op["G"]
            Gu[lu] = B.T[None] @ SB
        else:
            Gu = B.T[None] @ SB
        G = Gu[idx]                                                                 # (L, nk, m, m)
        G[neg] = np.conj(G[neg])
        Y, PY = self._couple(G, nu, x0 @ B, K)
        c = np.where(neg[..., None], np.conj(PY), PY)
        Xb = (SB[at[idx]] @ c[..., None])[..., 0]
        if ports is not None:
            modal = ~lu[idx]
            Xb[modal] = ports.apply_B(op, idx[modal], c[modal])
        Xb = -np.where(neg[..., None], np.conj(Xb), Xb)
        Xb[:, K] += x0
        return Xb, nu

    def _couple(self, G, nu, b0, K):
        """Y (L, nk, m) of (I + G P) Y = b0 δ_k0 and (P Y) (L, nk, m): the sidebands' coupling on B."""
        L, nk, m = G.shape[:3]
        A = np.zeros((L, nk, nk, m, m), complex)
        A[:, np.arange(nk), np.arange(nk)] = np.eye(m)
        P = {}
        for h, (Kh, Ch) in self.hat.items():
            i = np.arange(max(0, h), nk + min(0, h))
            P[h] = (i, i - h, Kh[None, None] + 1j * nu[:, i - h, None, None] * Ch[None, None])
            A[:, i, i - h] += G[:, i] @ P[h][2]
        b = np.zeros((L, nk, m), complex)
        b[:, K] = b0
        Y = np.linalg.solve(A.transpose(0, 1, 3, 2, 4).reshape(L, nk * m, nk * m),
                            b.reshape(L, nk * m, 1)).reshape(L, nk, m)
        PY = np.zeros((L, nk, m), complex)
        for i, j, Pij in P.values():
            PY[:, i] += (Pij @ Y[:, j, :, None])[..., 0]
        return Y, PY
