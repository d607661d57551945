"""The harmonic balance of the exact periodic solver as it was before issue 29 (commit d9479db,
mbs/solvers/harmonic.py), kept for the tests and benchmarks only as the reference path of
:func:`mbs.solvers.harmonic.solve_harmonic_balance`: the periodic terms on the ~50 retained coordinates they
touch, open products merged as vectors, the bearing products over every touched coordinate."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from mbs.model.lines import Lines
from mbs.solvers.harmonic_preconditioner import FramePreconditioner

KEY_DIGITS = 9
STEPS_PER_ROUND = 3     # preconditioned steps between admissions (each contracts the error by ~0.05)


def _keys(f):
    return np.round(np.asarray(f, float), KEY_DIGITS)


@dataclass
class PeriodicTerms:
    """The periodic parts of one system on the retained coordinates' subset E."""

    E: np.ndarray             # retained coordinates touched
    W: np.ndarray             # (J, m) mesh coupling vectors on E
    dk_f: list                # per mesh: harmonic frequencies [Hz]
    dk_a: list                # per mesh: complex amplitudes of Δk [N/m]
    bearing: list             # [(f_h [Hz], K_h (m, m), C_h (m, m))] complex

    @classmethod
    def of(cls, pm, ls) -> "PeriodicTerms":
        sysm = pm.system
        W = ls.to_retained(np.array([m.w for m in sysm.meshes]).reshape(-1, sysm.n)).real if pm.meshes \
            and sysm.meshes else np.zeros((0, ls.n_retained))
        harm = [(f, ls.project(K), ls.project(C)) for f, K, C in zip(pm.bearing_freqs, pm.bearing_K, pm.bearing_D)]
        touched = np.any(W != 0, axis=0)
        for _, K, C in harm:
            for A in (K, C):
                nz = A != 0
                touched |= nz.any(axis=0) | nz.any(axis=1)
        E = np.flatnonzero(touched)
        dk = [d for d in pm.dk] if pm.meshes else []
        return cls(E, W[:, E], [d.freqs for d in dk], [d.amps for d in dk],
                   [(f, K[np.ix_(E, E)], C[np.ix_(E, E)]) for f, K, C in harm])

    @property
    def m(self) -> int:
        return len(self.E)


class LineOperator:
    """P on one line set (sorted unique frequencies ``keys`` [Hz]); ``open=True`` also returns the
    product lines that fall outside the set (for admitting new lines)."""

    def __init__(self, terms: PeriodicTerms, keys: np.ndarray):
        self.t, self.keys = terms, _keys(keys)
        L = len(self.keys)
        self.dc = self.keys == 0
        src, f_out, coef, conj, jj = [], [], [], [], []
        for j, (fs, amps) in enumerate(zip(terms.dk_f, terms.dk_a)):
            for f, a in zip(fs, amps):
                up, dn = self.keys + f, self.keys - f
                neg = dn < 0
                src += [np.arange(L)] * 2
                f_out += [up, np.abs(dn)]
                coef += [np.full(L, -0.5 * a), np.where(neg, -0.5 * a, -0.5 * np.conj(a))]
                conj += [np.zeros(L, bool), neg]
                jj += [np.full(L, j)] * 2
        self.mesh = self._place(src, f_out, coef, conj, jj)
        self.bear = []
        for f, K, C in terms.bearing:
            up, dn = self.keys + f, self.keys - f
            neg = dn < 0
            w = 2 * math.pi * self.keys
            for out, sel, mats, cj in (
                    (up, np.ones(L, bool), (K, C, 1.0), False),
                    (np.abs(dn), ~neg, (np.conj(K), np.conj(C), 1.0), False),
                    (np.abs(dn), neg, (K, C, -1.0), True)):
                i = np.flatnonzero(sel)
                if len(i):
                    self.bear.append((self._place([i], [out[i]], [np.ones(len(i))], [np.full(len(i), cj)],
                                                  [np.zeros(len(i), int)]), mats, w))

    def _place(self, src, f_out, coef, conj, jj):
        """Index arrays of the terms: those landing on the set, and those outside (open outputs)."""
        if not src:
            return None
        src, f_out = np.concatenate(src), _keys(np.concatenate(f_out))
        coef, conj, jj = np.concatenate(coef), np.concatenate(conj), np.concatenate(jj)
        pos = np.searchsorted(self.keys, f_out)
        inside = (pos < len(self.keys)) & (self.keys[np.minimum(pos, len(self.keys) - 1)] == f_out)
        return dict(src=src[inside], dst=pos[inside], coef=coef[inside], conj=conj[inside], j=jj[inside],
                    out_src=src[~inside], out_f=f_out[~inside], out_coef=coef[~inside], out_conj=conj[~inside],
                    out_j=jj[~inside])

    def apply_bearings(self, XE: np.ndarray) -> np.ndarray:
        """The bearing law's periodic part alone, P_f(X_E), on the set."""
        return self.apply(XE, meshes=False)

    def apply_meshes(self, XE: np.ndarray) -> np.ndarray:
        """The mesh stiffness fluctuation alone, P_m(X_E), on the set."""
        return self.apply(XE, bearings=False)

    def apply(self, XE: np.ndarray, open: bool = False, meshes: bool = True, bearings: bool = True):
        """P(X_E) on the set (L, m); with ``open`` also (frequencies, amplitudes (·, m)) outside it."""
        L, m = len(self.keys), self.t.m
        Y = np.zeros((L, m), complex)
        outside_f, outside_a = [], []
        if self.mesh is not None and meshes:
            s = XE @ self.t.W.T                                   # (L, J) scalar mesh deflections
            J = s.shape[1]
            g = self.mesh
            v = s[g["src"], g["j"]]
            v = g["coef"] * np.where(g["conj"], np.conj(v), v)
            idx = g["dst"] * J + g["j"]
            Ys = (np.bincount(idx, v.real, L * J) + 1j * np.bincount(idx, v.imag, L * J)).reshape(L, J)
            Y += Ys @ self.t.W
            if open and len(g["out_src"]):
                v = s[g["out_src"], g["out_j"]]
                v = g["out_coef"] * np.where(g["out_conj"], np.conj(v), v)
                outside_f.append(g["out_f"])
                outside_a.append(v[:, None] * self.t.W[g["out_j"]])
        for g, (A, B, sgn), w in (self.bear if bearings else ()):
            for key in ("", "out_"):
                if key and not open:
                    continue
                src = g[key + "src"]
                if not len(src):
                    continue
                V = XE[src]
                V = np.where(g[key + "conj"][:, None], np.conj(V), V)
                c = -0.5 * (V @ A.T + 1j * sgn * w[src][:, None] * (V @ B.T))
                if key:
                    outside_f.append(g["out_f"])
                    outside_a.append(c)
                else:
                    Y[g["dst"]] += c          # one line lands on one line within a group: no duplicates
        Y[self.dc] = Y[self.dc].real
        if not open:
            return Y
        if not outside_f:
            return Y, np.zeros(0), np.zeros((0, m), complex)
        f = np.concatenate(outside_f)
        a = np.concatenate(outside_a)
        uniq, inv = np.unique(f, return_inverse=True)
        idx = (inv[:, None] * m + np.arange(m)[None, :]).ravel()
        n_out = len(uniq) * m
        out = (np.bincount(idx, a.real.ravel(), n_out) + 1j * np.bincount(idx, a.imag.ravel(), n_out)).reshape(-1, m)
        out[uniq == 0] = out[uniq == 0].real
        return Y, uniq, out


class LineSet:
    """The growing set of lines with, per line, the mean system's receptance on E (Z = H̄⁻¹[:, E]) and
    the response to the forcing (X⁰ = H̄⁻¹F) on the retained coordinates."""

    BATCH = 512

    def __init__(self, ls, E, F):
        self.ls, self.E = ls, E
        self.F = F                                                # forcing lines on the DOFs
        self.keys = np.zeros(0)
        self.Z = np.zeros((0, ls.n_retained, len(E)), complex)
        self.X0 = np.zeros((0, ls.n_retained), complex)
        self.add(F.freqs)

    def add(self, freqs) -> np.ndarray:
        """Admit lines (Hz); returns the order that maps the previous arrays into the new sorted set."""
        new = np.setdiff1d(_keys(freqs), self.keys)
        if not len(new):
            return np.arange(len(self.keys))
        Zs, X0s = [], []
        Fn = self.forcing_on_subset(new)
        m, ls = len(self.E), self.ls
        I = np.zeros((ls.n_retained, m + 1), complex)
        I[self.E, np.arange(m)] = 1.0
        for s in range(0, len(new), self.BATCH):
            w = 2 * math.pi * new[s:s + self.BATCH]
            Fb, _ = ls.retained_force(w, Fn[s:s + self.BATCH])
            rhs = np.broadcast_to(I, (len(w),) + I.shape).copy()
            rhs[:, :, m] = Fb
            sol = np.linalg.solve(ls.dynamic_matrices(w), rhs)
            Zs.append(sol[..., :m])
            X0s.append(sol[..., m])
        keys = np.concatenate([self.keys, new])
        order = np.argsort(keys, kind="stable")
        self.keys = keys[order]
        self.Z = np.concatenate([self.Z] + Zs)[order]
        self.X0 = np.concatenate([self.X0] + X0s)[order]
        self.X0[self.keys == 0] = self.X0[self.keys == 0].real
        where_old = np.empty(len(keys), int)
        where_old[order] = np.arange(len(keys))
        return where_old[:len(keys) - len(new)]

    def forcing_on_subset(self, keys):
        out = np.zeros((len(keys), self.F.amps.shape[1]), complex)
        k = _keys(self.F.freqs)
        pos = np.searchsorted(keys, k)
        ok = (pos < len(keys)) & (keys[np.minimum(pos, len(keys) - 1)] == k)
        out[pos[ok]] = self.F.amps[ok]
        return out

    @property
    def G(self):
        if getattr(self, "_G_for", None) is not self.Z:
            self._G, self._G_for = self.Z[:, self.E, :], self.Z
        return self._G

    def XE(self, y):
        return self.X0[:, self.E] + (self.G @ y[..., None])[..., 0]

    def solution(self, y, interior: bool = True):
        """(L, n) amplitudes on the DOFs of X = H̄⁻¹(F + E y) (the case interior recovered)."""
        Xb = self.X0 + (self.Z @ y[..., None])[..., 0]
        Xb[self.keys == 0] = Xb[self.keys == 0].real
        w = 2 * math.pi * self.keys
        out = []
        for s in range(0, len(w), self.BATCH):
            sl = slice(s, s + self.BATCH)
            _, st = self.ls.retained_force(w[sl], self.forcing_on_subset(self.keys[sl]))
            out.append(self.ls.expand(w[sl], Xb[sl], st, interior))
        X = np.concatenate(out) if out else np.zeros((0, self.ls.M.shape[0]), complex)
        X[self.keys == 0] = X[self.keys == 0].real
        return X


def _admit(f_out, a_out, scale, prune):
    if not len(f_out):
        return np.zeros(0)
    mag = np.abs(a_out).max(axis=1)
    return f_out[mag >= prune * scale]


def solve_harmonic_balance(pm, F, tol: float = 1e-9, prune: float = 1e-9, max_products: int = 600,
                           admit_rounds: int = 40, refinements: int = 3):
    """(X lines on the DOFs, work done {"rounds", "products", "lines", "factorizations"}, relative residual) —
    see the module docstring.  ``prune`` is relative to the largest forcing amplitude on the retained
    coordinates.  Every step is preconditioned by the exact bearing-law solve on the current line set
    (:class:`FramePreconditioner`), so the iteration contracts at the rate of the mesh stiffness
    fluctuation alone."""
    ls = pm.line_solver()
    terms = PeriodicTerms.of(pm, ls)
    lines = LineSet(ls, terms.E, F)
    Fb_scale = np.abs(ls.retained_force(2 * math.pi * F.freqs, F.amps)[0]).max(initial=0.0)
    y = np.zeros((len(lines.keys), terms.m), complex)
    rounds = factorizations = 0
    # discovery: stationary steps y ← y + M⁻¹(P(X⁰ + G y) − y) with the bearing-law solve M factored on the
    # set as it was (new lines pass through unpreconditioned), refactored when the set has doubled
    Mp, fact_keys = FramePreconditioner(LineOperator(terms, lines.keys), lines.G), lines.keys.copy()
    factorizations += 1
    for rounds in range(1, admit_rounds + 1):
        op = LineOperator(terms, lines.keys)
        at = np.searchsorted(lines.keys, fact_keys)
        for _ in range(STEPS_PER_ROUND):
            r = op.apply(lines.XE(y)) - y
            r[at] = Mp.solve(r[at])
            y = y + r
        _, f_out, a_out = op.apply(lines.XE(y), open=True)
        new = _admit(f_out, a_out, Fb_scale, prune)
        if not len(new):
            break
        where = lines.add(new)
        y_new = np.zeros((len(lines.keys), terms.m), complex)
        y_new[where] = y
        pos = np.searchsorted(lines.keys, _keys(f_out))
        ok = (pos < len(lines.keys)) & (lines.keys[np.minimum(pos, len(lines.keys) - 1)] == _keys(f_out))
        y_new[pos[ok]] += a_out[ok]
        y = y_new
        if len(lines.keys) > 2 * len(fact_keys):
            Mp, fact_keys = FramePreconditioner(LineOperator(terms, lines.keys), lines.G), lines.keys.copy()
            factorizations += 1
    products, res = 0, math.inf
    for _ in range(refinements + 1):
        op = LineOperator(terms, lines.keys)
        Mp = FramePreconditioner(op, lines.G)
        factorizations += 1
        y, n_mv, res = _gmres(op, lines, y, tol, max_products - products, Mp)
        products += n_mv
        _, f_out, a_out = op.apply(lines.XE(y), open=True)
        new = _admit(f_out, a_out, Fb_scale, prune)
        if not len(new) or products >= max_products:
            break
        where = lines.add(new)
        y_new = np.zeros((len(lines.keys), terms.m), complex)
        y_new[where] = y
        y = y_new
    X = Lines(lines.keys.copy(), lines.solution(y))
    return X, {"rounds": rounds, "products": products, "lines": int(len(lines.keys)),
               "factorizations": factorizations}, res


def _gmres(op: LineOperator, lines: LineSet, y0, tol, max_products, Mp):
    """The preconditioned fixed point y = M⁻¹(P_f X⁰ + P_m(X⁰ + G y)) (M = I − P_f G), accelerated by GMRES
    over the reals ([Re; Im] of the L·m unknowns): (I − M⁻¹P_m G) y = M⁻¹ P X⁰.  Returns (y, products,
    relative residual of the unpreconditioned equation y = P(X⁰ + G y))."""
    L, m = y0.shape
    N = L * m
    G = lines.G
    X0E = lines.X0[:, lines.E]
    count = [0]

    def as_c(v):
        return (v[:N] + 1j * v[N:]).reshape(L, m)

    def real(y):
        return np.concatenate([y.real.ravel(), y.imag.ravel()])

    def matvec(v):
        count[0] += 1
        y = as_c(v)
        return real(y - Mp.solve(op.apply_meshes((G @ y[..., None])[..., 0])))

    b0 = op.apply(X0E)
    nb = np.linalg.norm(b0)
    if nb == 0:
        return np.zeros_like(y0), 0, 0.0
    rhs = real(Mp.solve(b0))
    A = spla.LinearOperator((2 * N, 2 * N), matvec=matvec, dtype=float)
    x, _ = spla.gmres(A, rhs, x0=real(y0), rtol=0.1 * tol, atol=0.0, restart=40,
                      maxiter=max(1, max_products // 40 + 1))
    y = as_c(x)
    res = np.linalg.norm(y - op.apply(X0E + (G @ y[..., None])[..., 0])) / nb
    return y, count[0], float(res)
