"""Exact periodic steady state of the linear periodically time-varying (LPTV) system.

What the paper's Eq. 27 drops, kept here:

* the parametric term ΔK_m(t)·ΔX(t) of every mesh (ΔK_m(t) = Σ_j Δk_j(t) w_j w_jᵀ);
* the periodic part of the bearing law of fixed-frame elements on carrier-frame bodies (the carrier
  journals: :class:`mbs.coupling.Coupling`, harmonics fH, 2fH), as the system carries it.

Method: multi-frequency harmonic balance on line spectra.  Write
``K(t) = K̄ + ΔK(t)``, ``D(t) = D̄ + ΔD(t)`` with K̄, D̄ the exact time averages; then
``X = H̄(ω)⁻¹ [F − ΔK(t)X − ΔD(t)Ẋ]`` is iterated line by line (products of line spectra are
exact; new sum/difference frequencies appear and lines below ``prune`` × the largest are
dropped), accelerated by Anderson mixing.  Convergence is checked on the line amplitudes and,
independently, by the time-domain residual of the full LPTV equation on a grid.  A run that does
not converge raises :class:`NotConverged` — it never returns an unconverged answer.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..lines import Lines
from ..response import Response
from ..system import LinearSystem
from .line_solver import LineSolver

class NotConverged(RuntimeError):
    pass


@dataclass
class PeriodicModel:
    """Mean matrices and the periodic parts of one LinearSystem (exact frame coupling)."""

    system: LinearSystem
    Kbar: np.ndarray
    Dbar: np.ndarray
    bearing_freqs: np.ndarray        # (B,) Hz: fH, 2fH
    bearing_K: np.ndarray            # (B, n, n) complex amplitudes of ΔK(t) from the carrier bearings
    bearing_D: np.ndarray            # (B, n, n)
    meshes: bool = True

    def __post_init__(self):
        # fluctuating stiffness lines Δk_j(t) of every mesh, built once
        self.dk = [m.stiffness_lines().split_dc()[1] for m in self.system.meshes]
        H = max((len(d.freqs) for d in self.dk), default=0)
        self._dk_f = np.zeros((len(self.dk), H))
        self._dk_a = np.zeros((len(self.dk), H), complex)
        for j, d in enumerate(self.dk):
            self._dk_f[j, :len(d.freqs)], self._dk_a[j, :len(d.freqs)] = d.freqs, d.amps
        self._W = np.array([m.w for m in self.system.meshes]) if self.system.meshes else np.zeros((0, self.system.n))
        self._solver = None   # LineSolver on (K̄, M, D̄), built on first use
        # the rows and columns the periodic terms touch (gear and carrier-journal DOFs): products and
        # merges run on those only, ~1/5 of the DOFs with the reduced case
        self._bK = _nonzero_pattern(self.bearing_K)
        self._bD = _nonzero_pattern(self.bearing_D)
        w_rows = np.flatnonzero(np.abs(self._W).sum(axis=0)) if self.meshes else np.zeros(0, int)
        self._rows = np.union1d(w_rows, np.union1d(self._bK[0], self._bD[0])).astype(int)

    @classmethod
    def of(cls, system: LinearSystem, meshes: bool = True, bearings: bool = True) -> "PeriodicModel":
        """The system's mean matrices and the harmonics of its periodic bearing law (``bearings=False``:
        the law at its time average)."""
        harm = list(system.frame_harmonics) if bearings else []
        n = system.n
        return cls(system, system.K.copy(), system.D.copy(), np.array([h.frequency for h in harm]),
                   np.array([h.K for h in harm]).reshape(len(harm), n, n),
                   np.array([h.C for h in harm]).reshape(len(harm), n, n), meshes)

    # -- operators on line spectra ---------------------------------------------------------
    def periodic_force(self, X: Lines) -> Lines:
        """−ΔK(t)X(t) − ΔD(t)Ẋ(t) as lines (exact products)."""
        n = self.system.n
        R = self._rows
        at = np.full(n, -1)
        at[R] = np.arange(len(R))
        fs, amps = [np.zeros(0)], [np.zeros((0, len(R)), complex)]
        if self.meshes and self.system.meshes:
            f_m, a_m = self._mesh_force(X, R)
            fs.append(f_m)
            amps.append(a_m)
        if len(self.bearing_freqs):
            for (rows, cols), A, Y in ((self._bK, -self.bearing_K, X), (self._bD, -self.bearing_D, X.derivative())):
                if len(rows):
                    f, a = _matrix_pairs(self.bearing_freqs, A, Y, rows, cols)
                    full = np.zeros((len(f), len(R)), complex)
                    full[:, at[rows]] = a
                    fs.append(f)
                    amps.append(full)
        merged = Lines.from_pairs(np.concatenate(fs), np.concatenate(amps), (len(R),))
        out = np.zeros((len(merged.freqs), n), complex)
        out[:, R] = merged.amps
        return Lines(merged.freqs, out)

    def _mesh_force(self, X: Lines, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Σ_j −w_j·Δk_j(t)·(w_j·X(t)): scalar products per mesh, merged by frequency, then one
        (lines × meshes) @ (meshes × n) product (never an array of all pairs × n)."""
        from scipy.sparse import coo_matrix
        W = np.array([m.w for m in self.system.meshes])          # (J, n)
        S = X.amps @ W.T                                          # (L, J) scalar mesh deflections
        fs, vals, cols = [], [], []
        for j, dk in enumerate(self.dk):
            if len(dk.freqs) == 0:
                continue
            f, a = Lines(X.freqs, S[:, j]).product_pairs(dk)
            fs.append(f)
            vals.append(a)
            cols.append(np.full(len(f), j))
        if not fs:
            return np.zeros(0), np.zeros((0, len(rows)), complex)
        f, a, c = np.concatenate(fs), np.concatenate(vals), np.concatenate(cols)
        a = np.where(f < 0, np.conj(a), a)
        key = np.round(np.abs(f), 9)
        uniq, inv = np.unique(key, return_inverse=True)
        shape = (len(uniq), len(self.system.meshes))
        Sm = coo_matrix((a.real, (inv, c)), shape=shape).toarray() + 1j * coo_matrix((a.imag, (inv, c)), shape=shape).toarray()
        return uniq, -Sm @ W[:, rows]

    def line_solver(self) -> LineSolver:
        """The solver of H̄(ω) = K̄ − ω²M + iωD̄ (built on first use)."""
        if self._solver is None:
            self._solver = LineSolver.for_system(self.Kbar, self.system.M, self.Dbar, self.system)
        return self._solver

    def solve_lines(self, F: Lines, interior: bool = True) -> Lines:
        """H̄(ω)⁻¹F line by line; ``interior=False`` skips the condensed case interior, which no
        periodic term reads (only the final solution needs it)."""
        X = self.line_solver().solve(F.freqs, F.amps, interior=interior, cache=True)
        X[F.freqs == 0] = X[F.freqs == 0].real
        return Lines(F.freqs.copy(), X)

    def stiffness_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Full K(t), D(t) (for residual checks and Floquet analysis)."""
        K = self.Kbar.copy()
        D = self.Dbar.copy()
        if self.meshes and len(self._W):
            dk = (self._dk_a * np.exp(2j * math.pi * self._dk_f * t)).real.sum(axis=1)
            K += self._W.T @ (dk[:, None] * self._W)
        for f, AK, AD in zip(self.bearing_freqs, self.bearing_K, self.bearing_D):
            e = np.exp(2j * math.pi * f * t)
            K += (AK * e).real
            D += (AD * e).real
        return K, D


def _nonzero_pattern(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) where some matrix line A_l (A: (L, n, n)) is nonzero."""
    if A.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    nz = np.abs(A).sum(axis=0) != 0
    return np.flatnonzero(nz.any(axis=1)), np.flatnonzero(nz.any(axis=0))


def _matrix_pairs(freqs: np.ndarray, A: np.ndarray, X: Lines, rows: np.ndarray, cols: np.ndarray):
    """Unmerged lines of (Re Σ_l A_l e^{iω_l t})·X(t) for matrix lines A (L, n, n) and vector lines X,
    on ``rows`` only (the rows where some A_l is nonzero; ``cols`` likewise): (freqs, amps (·, len(rows)))."""
    Xc = X.amps[:, cols]
    fs, amps = [], []
    for f, Al in zip(freqs, A):
        At = Al[np.ix_(rows, cols)].T
        for fl, al in ((f + X.freqs, Xc), (f - X.freqs, np.conj(Xc))):
            fs.append(fl)
            amps.append(0.5 * al @ At)
    return np.concatenate(fs), np.concatenate(amps)


def _prune(L: Lines, rel: float, support: np.ndarray | None = None, frozen: bool = False) -> tuple[Lines, np.ndarray]:
    """Drop lines below ``rel`` × the largest, except those already in ``support`` (frequency keys
    admitted earlier): the kept set only grows, so the fixed-point iteration runs on a settling
    set of lines and converges to round-off instead of stalling at the pruning level.  With
    ``frozen`` no new line is admitted (the last iterations run on a fixed set)."""
    if len(L.freqs) == 0:
        return L, np.zeros(0) if support is None else support
    mag = np.abs(L.amps).max(axis=1)
    keep = mag >= rel * mag.max()
    key = np.round(L.freqs, 9)
    if support is not None and len(support):
        keep = (keep & (not frozen)) | np.isin(key, support)
    support = np.union1d(key[keep], support if support is not None else np.zeros(0))
    return Lines(L.freqs[keep], L.amps[keep]), support


def _align(a: Lines, b: Lines) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Amplitude arrays of a and b on the union of their frequencies."""
    key_a, key_b = np.round(a.freqs, 9), np.round(b.freqs, 9)
    union = np.union1d(key_a, key_b)
    A = np.zeros((len(union),) + a.amps.shape[1:], complex)
    B = np.zeros_like(A)
    A[np.searchsorted(union, key_a)] = a.amps
    B[np.searchsorted(union, key_b)] = b.amps
    return union, A, B


@dataclass
class PeriodicSolution:
    X: Lines
    iterations: int
    change: float
    residual: float


def solve_periodic(system: LinearSystem, tol: float = 1e-9, max_iter: int = 200, prune: float = 1e-10,
                   meshes: bool = True, bearings: bool = True, anderson: int = 5,
                   admit_iterations: int = 30, gmres_products: int = 600) -> PeriodicSolution:
    """Harmonic-balance solution of the LPTV system; see module docstring.

    Two phases.  (1) Fixed-point iteration ``X ← H̄⁻¹(F − ΔK X − ΔD Ẋ)`` with Anderson mixing,
    which also discovers the lines: force lines below ``prune`` × the largest are not admitted,
    a line once admitted stays, and after ``admit_iterations`` the line set is frozen.  (2) If
    that has not converged after ``max_iter`` iterations (a parametric component near a lightly
    damped case resonance makes the fixed-point map contract slowly), the same LINEAR equation
    on the frozen set, ``(I − H̄⁻¹P)X = H̄⁻¹F``, is solved by GMRES (at most ``gmres_products``
    operator products) to ``tol`` — the exact answer on that set.
    What the pruning leaves out is measured independently by the time-domain residual of the
    full LPTV equation (``PeriodicSolution.residual``).  ``prune = 1e-10`` keeps every line that
    can matter at the 1e-6 level of the bearing forces even through a case resonance (gain ~1e3).
    """
    pm = PeriodicModel.of(system, meshes=meshes, bearings=bearings)
    F = system.forces + system.mesh_rhs_lines(None)
    X = pm.solve_lines(F, interior=False)
    hist_x, hist_g = [], []
    change = math.inf
    support = None
    it = 0
    for it in range(1, max_iter + 1):
        R, support = _prune(F + pm.periodic_force(X), prune, support, frozen=it > admit_iterations)
        G = pm.solve_lines(R, interior=False)           # fixed-point map g(X)
        freqs, Xa, Ga = _align(X, G)
        change = np.abs(Ga - Xa).max() / max(np.abs(Ga).max(), 1e-300)
        if change < tol:
            X = pm.solve_lines(R)        # the same last step, with the case interior recovered
            return PeriodicSolution(X, it, float(change), time_domain_residual(pm, X))
        # Anderson mixing over the last iterates (on the union of lines)
        hist_x.append((freqs, Xa))
        hist_g.append((freqs, Ga))
        hist_x, hist_g = hist_x[-anderson - 1:], hist_g[-anderson - 1:]
        X = _anderson(hist_x, hist_g) if len(hist_x) > 1 else G
    X, n_mv, change = _gmres_on_lines(pm, F, support, X, tol, gmres_products)
    if not change < tol:
        raise NotConverged(f"exact periodic solver: no convergence after {it} fixed-point iterations and {n_mv} "
                           f"GMRES products (relative residual {change:.2e} > {tol:.0e}); check stability: "
                           "`gearbox modes`, Floquet")
    return PeriodicSolution(X, it + n_mv, float(change), time_domain_residual(pm, X))


def _gmres_on_lines(pm: PeriodicModel, F: Lines, support: np.ndarray, X0: Lines, tol: float, max_products: int):
    """Solve ``X − P_S H̄⁻¹ p(X) = P_S H̄⁻¹ F`` on the frozen line set S by GMRES (complex).

    The unknowns are the amplitudes of the DOFs the line solver retains (the condensed case
    interior is read by no periodic term and is recovered by one final solve)."""
    import scipy.sparse.linalg as spla

    n = pm.system.n
    keys = np.asarray(support, float)
    L = len(keys)
    ls = pm.line_solver()
    nb = ls.n_retained

    def restrict(lines: Lines) -> np.ndarray:
        out = np.zeros((L, n), complex)
        if len(lines.freqs):
            k = np.round(lines.freqs, 9)
            pos = np.searchsorted(keys, k)
            ok = (pos < L) & (keys[np.minimum(pos, L - 1)] == k)
            out[pos[ok]] = lines.amps[ok]
        return out

    def as_lines(v: np.ndarray) -> Lines:
        return Lines(keys, ls.from_retained(v.reshape(L, nb)))

    def solve_on_support(force: Lines) -> np.ndarray:
        return ls.to_retained(pm.solve_lines(Lines(keys, restrict(force)), interior=False).amps)

    count = [0]
    N = L * nb
    # the map is real-linear, not complex-linear (negative frequencies fold by conjugation), so
    # GMRES runs on [Re; Im]
    def matvec(v):
        count[0] += 1
        c = v[:N] + 1j * v[N:]
        y = c - solve_on_support(pm.periodic_force(as_lines(c))).ravel()
        return np.concatenate([y.real, y.imag])

    r = solve_on_support(F).ravel()
    rhs = np.concatenate([r.real, r.imag])
    c0 = ls.to_retained(restrict(X0)).ravel()
    op = spla.LinearOperator((2 * N, 2 * N), matvec=matvec, dtype=float)
    x, _info = spla.gmres(op, rhs, x0=np.concatenate([c0.real, c0.imag]), rtol=0.3 * tol, atol=0.0, restart=60,
                          maxiter=max(1, max_products // 60 + 1))
    res = np.linalg.norm(matvec(x) - rhs) / max(np.linalg.norm(rhs), 1e-300)
    x = x[:N] + 1j * x[N:]
    # final: the same equation solved once more with the case interior recovered
    Xl = as_lines(x)
    R = Lines(keys, restrict(F) + restrict(pm.periodic_force(Xl)))
    X = pm.solve_lines(R)
    X.amps[X.freqs == 0] = X.amps[X.freqs == 0].real
    return X, count[0], res


def _anderson(hx, hg) -> Lines:
    union = hx[-1][0]
    for fr, _ in hx + hg:
        union = np.union1d(union, fr)

    def on_union(fr, A):
        out = np.zeros((len(union),) + A.shape[1:], complex)
        out[np.searchsorted(union, fr)] = A
        return out.ravel()

    Xs = [on_union(*h) for h in hx]
    Gs = [on_union(*h) for h in hg]
    Fs = [g - x for g, x in zip(Gs, Xs)]
    dF = np.array([Fs[i + 1] - Fs[i] for i in range(len(Fs) - 1)]).T
    dG = np.array([Gs[i + 1] - Gs[i] for i in range(len(Gs) - 1)]).T
    gamma, *_ = np.linalg.lstsq(dF, Fs[-1], rcond=None)
    Xn = Gs[-1] - dG @ gamma
    n = hx[-1][1].shape[1]
    A = Xn.reshape(len(union), n)
    A[union == 0] = A[union == 0].real
    return Lines(union, A)


def time_domain_residual(pm: PeriodicModel, X: Lines, n_t: int = 24) -> float:
    """max_t ‖M q̈ + D(t) q̇ + K(t) q − F(t)‖ / max_t ‖K̄ q‖ on a sample of times."""
    sysm = pm.system
    F = sysm.forces + sysm.mesh_rhs_lines(None)
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(0, 1.0, n_t)) / max(min(m.f_mesh for m in sysm.meshes if m.f_mesh) if sysm.meshes else 1.0, 1e-9)
    q, qd = X.evaluate(t), X.derivative().evaluate(t)
    qdd = X.derivative().derivative().evaluate(t)
    Ft = F.evaluate(t)
    num, den = 0.0, 0.0
    for k, tk in enumerate(t):
        K, D = pm.stiffness_at(tk)
        r = sysm.M @ qdd[:, k] + D @ qd[:, k] + K @ q[:, k] - Ft[:, k]
        num = max(num, np.linalg.norm(r))
        den = max(den, np.linalg.norm(pm.Kbar @ q[:, k]))
    return num / den


def run_periodic(system: LinearSystem, t: np.ndarray | None = None, n_periods: int = 800,
                 samples_per_period: int = 32, **kw) -> Response:
    from .fourier import time_grid
    sol = solve_periodic(system, **kw)
    dc, _ = sol.X.split_dc()
    if t is None:
        t = time_grid(system, n_periods, samples_per_period)
    return Response(system, t, None, None, dc, "exact",
                    meta={"n_lines": int(len(sol.X.freqs)), "iterations": sol.iterations,
                          "relative_change": sol.change, "time_domain_residual": sol.residual,
                          "bearing_law": system.train.frame_coupling if system.train is not None else "exact"},
                    lines=sol.X)


# ---------------------------------------------------------------------------------------------
# stability
def floquet_multipliers(system: LinearSystem, family: str, n_steps: int = 64) -> np.ndarray:
    """Floquet multipliers of one periodic family with the others at their mean.

    ``family``: ``"differential_mesh"`` (period 1/f1), ``"encased_mesh"`` (1/f2) or
    ``"carrier_bearings"`` (1/fH).  The incommensurate families cannot share one period, so each
    is checked on its own (the usual practice for multi-mesh gear trains).  The monodromy matrix is
    the product of exp(A(t_k)·h) over ``n_steps`` sub-intervals (midpoint rule in the parametric
    terms; exact for the stiff, heavily damped film modes).
    """
    import scipy.linalg as sla
    from .modal import state_matrix
    stage = {"differential_mesh": "differential", "encased_mesh": "encased"}.get(family)
    if family == "carrier_bearings":
        pm = PeriodicModel.of(system, meshes=False)
        if not len(pm.bearing_freqs):
            return np.ones(0)
        T = 1.0 / pm.bearing_freqs.min()
    elif stage is not None:
        pm = PeriodicModel.of(system, bearings=False)
        keep = [j for j, m in enumerate(system.meshes) if m.stage == stage]
        if not keep:
            return np.ones(0)
        for j in range(len(pm.dk)):
            if j not in keep:
                pm._dk_a[j] = 0
        T = 1.0 / system.meshes[keep[0]].f_mesh     # the other families at their mean (the system's K, D)
    else:
        raise ValueError(f"family: {family!r} is not one of differential_mesh, encased_mesh, carrier_bearings")
    h = T / n_steps
    Phi = np.eye(2 * system.n)
    for k in range(n_steps):
        K, D = pm.stiffness_at((k + 0.5) * h)
        Phi = sla.expm(state_matrix(system.M, D, K) * h) @ Phi
    return np.linalg.eigvals(Phi)


def stability_report(system: LinearSystem) -> dict:
    """LTI eigenvalues of the paper's model and of the exact-mean model, and Floquet multipliers."""
    from .modal import modes_of
    lti = modes_of(system.M, system.D, system.K, system.dof_names)
    pm = PeriodicModel.of(system)
    mean = modes_of(system.M, pm.Dbar, pm.Kbar, system.dof_names)
    out = {"lti_max_real_1_s": float(lti.eigenvalues.real.max()),
           "exact_mean_max_real_1_s": float(mean.eigenvalues.real.max()),
           "lti_unstable": lti.unstable, "exact_mean_unstable": mean.unstable, "floquet_max_abs": {}}
    for fam in ("differential_mesh", "encased_mesh", "carrier_bearings"):
        mu = floquet_multipliers(system, fam)
        out["floquet_max_abs"][fam] = float(np.abs(mu).max()) if mu.size else None
    out["stable"] = (not lti.unstable and not mean.unstable and
                     all(v is None or v < 1.0 for v in out["floquet_max_abs"].values()))
    return out
