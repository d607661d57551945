"""The exact periodic solver as it was before the frozen-set harmonic balance (commit 9d6c13d), kept here
only as the benchmark's in-run baseline (bench_exact.py --baseline): fixed-point iteration with Anderson
mixing on merged line spectra (new lines admitted for 30 iterations), then GMRES over the frozen set with
one line solve per line and product.  Adapted to today's LinearSystem (the bearing law's harmonics from
``system.frame_harmonics``), otherwise the same algorithm; not used by the library."""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix

from mbs.model.lines import Lines
from mbs.solvers.exact import PeriodicModel


def _nonzero_pattern(A):
    if A.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    nz = np.abs(A).sum(axis=0) != 0
    return np.flatnonzero(nz.any(axis=1)), np.flatnonzero(nz.any(axis=0))


def _matrix_pairs(freqs, A, X, rows, cols):
    Xc = X.amps[:, cols]
    fs, amps = [], []
    for f, Al in zip(freqs, A):
        At = Al[np.ix_(rows, cols)].T
        for fl, al in ((f + X.freqs, Xc), (f - X.freqs, np.conj(Xc))):
            fs.append(fl)
            amps.append(0.5 * al @ At)
    return np.concatenate(fs), np.concatenate(amps)


def periodic_force(pm: PeriodicModel, X: Lines) -> Lines:
    n = pm.system.n
    W = np.array([m.w for m in pm.system.meshes])
    bK, bD = _nonzero_pattern(pm.bearing_K), _nonzero_pattern(pm.bearing_D)
    R = np.union1d(np.flatnonzero(np.abs(W).sum(axis=0)), np.union1d(bK[0], bD[0])).astype(int)
    at = np.full(n, -1)
    at[R] = np.arange(len(R))
    fs, amps = [np.zeros(0)], [np.zeros((0, len(R)), complex)]
    S = X.amps @ W.T
    f_, v_, c_ = [], [], []
    for j, dk in enumerate(pm.dk):
        f, a = Lines(X.freqs, S[:, j]).product_pairs(dk)
        f_.append(f), v_.append(a), c_.append(np.full(len(f), j))
    f, a, c = np.concatenate(f_), np.concatenate(v_), np.concatenate(c_)
    a = np.where(f < 0, np.conj(a), a)
    uniq, inv = np.unique(np.round(np.abs(f), 9), return_inverse=True)
    shape = (len(uniq), len(W))
    Sm = coo_matrix((a.real, (inv, c)), shape=shape).toarray() + 1j * coo_matrix((a.imag, (inv, c)), shape=shape).toarray()
    fs.append(uniq)
    amps.append(-Sm @ W[:, R])
    for (rows, cols), A, Y in ((bK, -pm.bearing_K, X), (bD, -pm.bearing_D, X.derivative())):
        if len(rows) and len(pm.bearing_freqs):
            f, a = _matrix_pairs(pm.bearing_freqs, A, Y, rows, cols)
            full = np.zeros((len(f), len(R)), complex)
            full[:, at[rows]] = a
            fs.append(f), amps.append(full)
    merged = Lines.from_pairs(np.concatenate(fs), np.concatenate(amps), (len(R),))
    out = np.zeros((len(merged.freqs), n), complex)
    out[:, R] = merged.amps
    return Lines(merged.freqs, out)


def _prune(L, rel, support=None, frozen=False):
    mag = np.abs(L.amps).max(axis=1)
    keep = mag >= rel * mag.max()
    key = np.round(L.freqs, 9)
    if support is not None and len(support):
        keep = (keep & (not frozen)) | np.isin(key, support)
    support = np.union1d(key[keep], support if support is not None else np.zeros(0))
    return Lines(L.freqs[keep], L.amps[keep]), support


def _align(a, b):
    ka, kb = np.round(a.freqs, 9), np.round(b.freqs, 9)
    union = np.union1d(ka, kb)
    A = np.zeros((len(union),) + a.amps.shape[1:], complex)
    B = np.zeros_like(A)
    A[np.searchsorted(union, ka)] = a.amps
    B[np.searchsorted(union, kb)] = b.amps
    return union, A, B


def _anderson(hx, hg):
    union = hx[-1][0]
    for fr, _ in hx + hg:
        union = np.union1d(union, fr)

    def on_union(fr, A):
        out = np.zeros((len(union),) + A.shape[1:], complex)
        out[np.searchsorted(union, fr)] = A
        return out.ravel()
    Xs, Gs = [on_union(*h) for h in hx], [on_union(*h) for h in hg]
    Fs = [g - x for g, x in zip(Gs, Xs)]
    dF = np.array([Fs[i + 1] - Fs[i] for i in range(len(Fs) - 1)]).T
    dG = np.array([Gs[i + 1] - Gs[i] for i in range(len(Gs) - 1)]).T
    gamma, *_ = np.linalg.lstsq(dF, Fs[-1], rcond=None)
    A = (Gs[-1] - dG @ gamma).reshape(len(union), hx[-1][1].shape[1])
    A[union == 0] = A[union == 0].real
    return Lines(union, A)


def solve(system, tol=1e-9, max_iter=200, prune=1e-10, anderson=5, admit=30, gmres_products=600):
    """(lines, iterations) of the previous algorithm."""
    import scipy.sparse.linalg as spla
    pm = PeriodicModel.of(system)
    ls = pm.line_solver()

    def solve_lines(F, interior=False):
        X = ls.solve(F.freqs, F.amps, interior=interior)
        X[F.freqs == 0] = X[F.freqs == 0].real
        return Lines(F.freqs.copy(), X)
    F = system.forces + system.mesh_rhs_lines(None)
    X = solve_lines(F)
    hx, hg, support = [], [], None
    for it in range(1, max_iter + 1):
        R, support = _prune(F + periodic_force(pm, X), prune, support, frozen=it > admit)
        G = solve_lines(R)
        freqs, Xa, Ga = _align(X, G)
        if np.abs(Ga - Xa).max() / max(np.abs(Ga).max(), 1e-300) < tol:
            return solve_lines(R, True), it
        hx.append((freqs, Xa)), hg.append((freqs, Ga))
        hx, hg = hx[-anderson - 1:], hg[-anderson - 1:]
        X = _anderson(hx, hg) if len(hx) > 1 else G
    keys, n, nb = np.asarray(support, float), system.n, ls.n_retained
    L = len(keys)

    def restrict(lines):
        out = np.zeros((L, n), complex)
        k = np.round(lines.freqs, 9)
        pos = np.searchsorted(keys, k)
        ok = (pos < L) & (keys[np.minimum(pos, L - 1)] == k)
        out[pos[ok]] = lines.amps[ok]
        return out
    on = lambda force: ls.to_retained(solve_lines(Lines(keys, restrict(force))).amps)   # noqa: E731
    N = L * nb
    count = [0]

    def mv(v):
        count[0] += 1
        c = v[:N] + 1j * v[N:]
        y = c - on(periodic_force(pm, Lines(keys, ls.from_retained(c.reshape(L, nb))))).ravel()
        return np.concatenate([y.real, y.imag])
    r = on(F).ravel()
    c0 = ls.to_retained(restrict(X)).ravel()
    x, _ = spla.gmres(spla.LinearOperator((2 * N, 2 * N), matvec=mv, dtype=float), np.concatenate([r.real, r.imag]),
                      x0=np.concatenate([c0.real, c0.imag]), rtol=0.3 * tol, atol=0.0, restart=60,
                      maxiter=max(1, gmres_products // 60 + 1))
    c = x[:N] + 1j * x[N:]
    Xl = Lines(keys, ls.from_retained(c.reshape(L, nb)))
    return solve_lines(Lines(keys, restrict(F) + restrict(periodic_force(pm, Xl))), True), max_iter + count[0]
