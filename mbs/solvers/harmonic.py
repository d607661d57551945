"""Harmonic balance of the periodic system on its line set: the engine of the exact periodic solver.

Unknowns.  The periodic terms (mesh stiffness fluctuation Δk_j(t)·w_j w_jᵀ, the carrier-angle
harmonics of the bearing law) read and load only a few directions of the line solver's retained
coordinates: ``E`` (n_b × m, orthonormal), the rank of the bearing law's periodic part first (12 on the
reduced default: its factorised preconditioner works on those), then the mesh vectors beyond it (28 in
all; the coordinates they touch were ~50 of ~63).  With y the periodic force on E and
G_l = Eᵀ H̄(ω_l)⁻¹ E the mean system's receptance there, the steady state on a line set S is

    y = P(X⁰_E + G y),    X⁰ = H̄⁻¹F,

one real-linear equation for L·|E| complex unknowns (P folds negative frequencies by conjugation,
so it is linear over the reals, not over ℂ).  ``P`` is applied from index arrays built once per
line set (sums and differences of each line with every harmonic, mapped onto S), never by merging
line spectra, and G from receptances computed once per line.

Line set.  Starting from the forcing lines, ``discover`` runs fixed-point steps y ← P(X⁰ + G y) and
admits every product line above ``prune`` × the largest forcing amplitude (a line once admitted
stays) until a step admits nothing; GMRES then solves the equation on the frozen set, and a last
product at the solution checks that no line above the threshold is missing (if one is, it is
admitted and GMRES restarts from the solution).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from ..model.lines import Lines
from .harmonic_preconditioner import FramePreconditioner

KEY_DIGITS = 9
STEPS_PER_ROUND = 3     # preconditioned steps between admissions (each contracts the error by ~0.05)


def _keys(f):
    return np.round(np.asarray(f, float), KEY_DIGITS)


@dataclass
class PeriodicTerms:
    """The periodic parts of one system on the directions E of the retained coordinates."""

    E: np.ndarray             # (n_b, m) orthonormal: the bearing law's directions first, then the meshes'
    W: np.ndarray             # (J, m) mesh coupling vectors on E
    dk_f: list                # per mesh: harmonic frequencies [Hz]
    dk_a: list                # per mesh: complex amplitudes of Δk [N/m]
    bearing: list             # [(f_h [Hz], K_h (m, m), C_h (m, m))] complex, zero outside ef
    ef: np.ndarray = None     # positions in E that the bearing law's periodic part reads and loads

    @classmethod
    def of(cls, pm, ls) -> "PeriodicTerms":
        from .frame import periodic_basis
        sysm = pm.system
        W = ls.to_retained(np.array([m.w for m in sysm.meshes]).reshape(-1, sysm.n)).real if pm.meshes \
            and sysm.meshes else np.zeros((0, ls.n_retained))
        harm = [(f, ls.project(K), ls.project(C)) for f, K, C in zip(pm.bearing_freqs, pm.bearing_K, pm.bearing_D)]
        Bf = periodic_basis([A for _, K, C in harm for A in (K, C)], ls.n_retained)
        rest = W.T - Bf @ (Bf.T @ W.T)
        Wn = np.abs(W).max(initial=0.0)
        if len(W) and np.abs(rest).max(initial=0.0) > 1e-12 * Wn:
            U, sv, _ = np.linalg.svd(rest, full_matrices=False)
            rest = U[:, sv > 1e-12 * sv[0]]
        else:
            rest = np.zeros((ls.n_retained, 0))
        E = np.ascontiguousarray(np.hstack([Bf, rest]))
        r = Bf.shape[1]
        bearing = []
        for f, K, C in harm:
            Kb, Cb = np.zeros((E.shape[1],) * 2, complex), np.zeros((E.shape[1],) * 2, complex)
            Kb[:r, :r], Cb[:r, :r] = Bf.T @ K @ Bf, Bf.T @ C @ Bf      # exactly nothing on the mesh directions
            bearing.append((f, Kb, Cb))
        dk = [d for d in pm.dk] if pm.meshes else []
        return cls(E, W @ E, [d.freqs for d in dk], [d.amps for d in dk], bearing, np.arange(r))

    @property
    def m(self) -> int:
        return self.E.shape[1]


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
        # the bearing products on the coordinates they touch only (~12 of ~50): zeros elsewhere
        ef = terms.ef
        self.bear_ef = [(A[np.ix_(ef, ef)], B[np.ix_(ef, ef)]) for _, (A, B, _), _ in self.bear]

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
        mesh_out, bear_out = None, []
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
                mesh_out = (g["out_f"], g["out_j"], g["out_coef"] * np.where(g["out_conj"], np.conj(v), v))
        ef = self.t.ef
        for (g, (_, _, sgn), w), (A, B) in (zip(self.bear, self.bear_ef) if bearings else ()):
            for key in ("", "out_"):
                if key and not open:
                    continue
                src = g[key + "src"]
                if not len(src):
                    continue
                V = XE[src][:, ef]
                V = np.where(g[key + "conj"][:, None], np.conj(V), V)
                c = -0.5 * (V @ A.T + 1j * sgn * w[src][:, None] * (V @ B.T))
                if key:
                    bear_out.append((g["out_f"], c))
                else:
                    Y[np.ix_(g["dst"], ef)] += c          # one line lands on one line within a group
        Y[self.dc] = Y[self.dc].real
        if not open:
            return Y
        return (Y, *self._merge_open(mesh_out, bear_out))

    def _merge_open(self, mesh_out, bear_out):
        """(frequencies, amplitudes (·, m)) of the products outside the set, merged per frequency; the
        mesh products as scalars per (line, mesh) first, onto their coupling vectors once."""
        m, ef = self.t.m, self.t.ef
        fs = ([mesh_out[0]] if mesh_out is not None else []) + [f for f, _ in bear_out]
        if not fs:
            return np.zeros(0), np.zeros((0, m), complex)
        uniq, inv = np.unique(np.concatenate(fs), return_inverse=True)
        out = np.zeros((len(uniq), m), complex)
        k = 0
        if mesh_out is not None:
            _, j, v = mesh_out
            J = self.t.W.shape[0]
            idx = inv[:len(v)] * J + j
            n = len(uniq) * J
            out += (np.bincount(idx, v.real, n) + 1j * np.bincount(idx, v.imag, n)).reshape(-1, J) @ self.t.W
            k = len(v)
        for f, c in bear_out:
            rows = inv[k:k + len(f)]
            k += len(f)
            np.add.at(out, (rows[:, None], ef[None, :]), c)
        out[uniq == 0] = out[uniq == 0].real
        return uniq, out


class LineSet:
    """The growing set of lines with, per line, the mean system's receptance on E (Z = H̄⁻¹E) and
    the response to the forcing (X⁰ = H̄⁻¹F) on the retained coordinates."""

    BATCH = 512

    def __init__(self, ls, E, F):
        self.ls, self.E = ls, E
        self.F = F                                                # forcing lines on the DOFs
        self.keys = np.zeros(0)
        self.Z = np.zeros((0, ls.n_retained, E.shape[1]), complex)
        self.X0 = np.zeros((0, ls.n_retained), complex)
        self.add(F.freqs)

    def add(self, freqs) -> np.ndarray:
        """Admit lines (Hz); returns the order that maps the previous arrays into the new sorted set."""
        new = np.setdiff1d(_keys(freqs), self.keys)
        if not len(new):
            return np.arange(len(self.keys))
        Zs, X0s = [], []
        Fn = self.forcing_on_subset(new)
        m, ls = self.E.shape[1], self.ls
        I = np.zeros((ls.n_retained, m + 1), complex)
        I[:, :m] = self.E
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
            self._G, self._G_for = self.E.T[None] @ self.Z, self.Z
        return self._G

    def XE(self, y):
        return self.X0 @ self.E + (self.G @ y[..., None])[..., 0]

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


def _admit(f_out, a_out, scale, prune, E):
    """The product lines (amplitudes on E) whose largest retained-coordinate amplitude passes the
    threshold."""
    if not len(f_out):
        return np.zeros(0)
    mag = np.abs(a_out @ E.T).max(axis=1)
    return f_out[mag >= prune * scale]


class LineSetGrowth(RuntimeError):
    """The admitted line set outgrew its budget: the products do not decay below the pruning threshold."""

    def __init__(self, n_lines: int, rounds: int):
        super().__init__(f"{n_lines} lines after {rounds} admission steps")
        self.n_lines, self.rounds = n_lines, rounds


# lines the discovery may admit: 10 000 lines put the bearing-law preconditioner near 2.4e5 unknowns, far
# beyond the paper's gearbox (~800 lines) and within the memory of its factor on 24 GB
MAX_LINES = 10_000


def solve_harmonic_balance(pm, F, tol: float = 1e-9, prune: float = 1e-9, max_products: int = 600,
                           admit_rounds: int = 40, refinements: int = 3, max_lines: int = MAX_LINES):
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
        new = _admit(f_out, a_out, Fb_scale, prune, terms.E)
        if not len(new):
            break
        where = lines.add(new)
        if len(lines.keys) > max_lines:
            raise LineSetGrowth(len(lines.keys), rounds)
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
        if not np.array_equal(lines.keys, fact_keys):      # the set GMRES runs on, factorised once
            Mp, fact_keys = FramePreconditioner(op, lines.G), lines.keys.copy()
            factorizations += 1
        y, n_mv, res = _gmres(op, lines, y, tol, max_products - products, Mp)
        products += n_mv
        _, f_out, a_out = op.apply(lines.XE(y), open=True)
        new = _admit(f_out, a_out, Fb_scale, prune, terms.E)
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
    X0E = lines.X0 @ lines.E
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
