"""The ``exact`` solver: periodic steady state of the linear periodically time-varying (LPTV) system.

What the paper's Eq. 27 drops, kept here:

* the parametric term ΔK_m(t)·ΔX(t) of every mesh (ΔK_m(t) = Σ_j Δk_j(t) w_j w_jᵀ);
* the periodic part of the bearing law of fixed-frame elements on carrier-frame bodies (the carrier
  journals: :class:`mbs.model.coupling.Coupling`, harmonics fH, 2fH), as the system carries it.

Method: multi-frequency harmonic balance on line spectra (:mod:`.harmonic`).  Write
``K(t) = K̄ + ΔK(t)``, ``D(t) = D̄ + ΔD(t)`` with K̄, D̄ the exact time averages; the steady state
solves ``H̄(ω) X = F − ΔK(t)X − ΔD(t)Ẋ`` on a set of lines (products of line spectra are exact; new
sum/difference frequencies are admitted while they exceed ``prune`` × the largest forcing).  The
residual of that equation is driven below ``tol`` by GMRES and checked, independently, by the
time-domain residual of the full LPTV equation on a grid.  A run that does not converge raises
:class:`NotConverged` — it never returns an unconverged answer.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..model.lines import Lines
from .response import Response
from ..model.system import LinearSystem
from .fourier import time_grid
from .harmonic import MAX_LINES, LineSetGrowth, solve_harmonic_balance
from .line_solver import LineSolver
from .modal import modes_of, rigid_body_basis, state_matrix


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

    @classmethod
    def of(cls, system: LinearSystem, meshes: bool = True, bearings: bool = True) -> "PeriodicModel":
        """The system's mean matrices and the harmonics of its periodic bearing law (``bearings=False``:
        the law at its time average)."""
        harm = list(system.frame_harmonics) if bearings else []
        n = system.n
        return cls(system, system.K.copy(), system.D.copy(), np.array([h.frequency for h in harm]),
                   np.array([h.K for h in harm]).reshape(len(harm), n, n),
                   np.array([h.C for h in harm]).reshape(len(harm), n, n), meshes)

    def line_solver(self) -> LineSolver:
        """The solver of H̄(ω) = K̄ − ω²M + iωD̄ (built on first use)."""
        if self._solver is None:
            extra = list(self.bearing_K) + list(self.bearing_D)    # their case columns stay in the interface
            self._solver = LineSolver.for_system(self.Kbar, self.system.M, self.Dbar, self.system, extra=extra)
        return self._solver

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


@dataclass
class PeriodicSolution:
    X: Lines
    iterations: int
    change: float
    residual: float


def solve_periodic(system: LinearSystem, tol: float = 1e-9, prune: float = 1e-9, meshes: bool = True,
                   bearings: bool = True, admit_iterations: int = 40, gmres_products: int = 600,
                   max_lines: int = MAX_LINES) -> PeriodicSolution:
    """Harmonic-balance solution of the LPTV system (:mod:`.harmonic`): lines admitted by fixed-point
    steps while any product line exceeds ``prune`` × the largest forcing (at most ``admit_iterations``
    steps), then GMRES on the frozen line set to a relative residual ``tol`` (at most ``gmres_products``
    operator products), with a final check that no line above the threshold is missing; a line set that
    outgrows ``max_lines`` is refused (:class:`NotConverged`) before it exhausts the memory.  What the
    pruning leaves out is measured independently by the time-domain residual of the full LPTV equation
    (``PeriodicSolution.residual``)."""
    pm = PeriodicModel.of(system, meshes=meshes, bearings=bearings)
    F = system.forces + system.mesh_rhs_lines(None)
    try:
        X, work, res = solve_harmonic_balance(pm, F, tol=tol, prune=prune, max_products=gmres_products,
                                              admit_rounds=admit_iterations, max_lines=max_lines)
    except LineSetGrowth as e:
        raise NotConverged(f"exact periodic solver: the line set grew to {e.n_lines} lines in {e.rounds} admission "
                           f"steps (the paper's gearbox needs ~800): the products of the mesh stiffness and the "
                           f"response do not fall below {prune:.0e} of the forcing within that budget; use the "
                           f"fourier solver here, or a coarser [solver] "
                           f"exact_tolerance (pruning more lines, with the time-domain residual it leaves)") from None
    if not res < tol:
        raise NotConverged(f"exact periodic solver: no convergence after {work['rounds']} admission steps and "
                           f"{work['products']} GMRES products (relative residual {res:.2e} > {tol:.0e}); check "
                           "stability: `gearbox modes`, Floquet")
    return PeriodicSolution(X, work["rounds"] + work["products"], float(res), time_domain_residual(pm, X))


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
def floquet_multipliers(system: LinearSystem, family: str, n_steps: int = 64) -> tuple[np.ndarray, float]:
    """Floquet multipliers of one periodic family with the others at their mean, and its period T [s].

    ``family``: ``"differential_mesh"`` (period 1/f1), ``"encased_mesh"`` (1/f2) or
    ``"carrier_bearings"`` (1/fH).  The incommensurate families cannot share one period, so each
    is checked on its own (the usual practice for multi-mesh gear trains).  The monodromy matrix is
    the product of exp(A(t_k)·h) over ``n_steps`` sub-intervals (midpoint rule in the parametric
    terms; exact for the stiff, heavily damped film modes).  The rigid-body zeros of the system
    (2 per null vector of K) are μ = 1 exactly and are left out: the multipliers nearest 1.
    """
    stage = {"differential_mesh": "differential", "encased_mesh": "encased"}.get(family)
    if family == "carrier_bearings":
        pm = PeriodicModel.of(system, meshes=False)
        if not len(pm.bearing_freqs):
            return np.ones(0), 0.0
        T = 1.0 / pm.bearing_freqs.min()
    elif stage is not None:
        pm = PeriodicModel.of(system, bearings=False)
        keep = [j for j, m in enumerate(system.meshes) if m.stage == stage]
        if not keep:
            return np.ones(0), 0.0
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
    mu = np.linalg.eigvals(Phi)
    n_zero = 2 * rigid_body_basis(system.M, system.K)[0].shape[1]
    if n_zero:
        mu = mu[np.argsort(np.abs(mu - 1.0))[n_zero:]]
    return mu, T


def stability_report(system: LinearSystem) -> dict:
    """LTI eigenvalues of the paper's model and of the exact-mean model, and Floquet multipliers.

    The verdict's tolerance is tied to the eigenvalue scale (:mod:`.modal`): growth is Re λ above
    GROWTH_REL·|λ| plus the round-off floor of the state matrix, and a multiplier grows when
    |μ| > exp(floor·T) for its family's period T; rigid-body modes (zero roots, μ = 1) are counted
    apart, never as growth."""
    lti = modes_of(system.M, system.D, system.K, system.dof_names)
    pm = PeriodicModel.of(system)
    mean = modes_of(system.M, pm.Dbar, pm.Kbar, system.dof_names)
    floor = max(lti.growth_floor_1_s, mean.growth_floor_1_s)
    out = {"lti_max_real_1_s": _max_real(lti), "exact_mean_max_real_1_s": _max_real(mean),
           "growth_floor_1_s": floor, "rigid_body_modes": lti.n_rigid,
           "lti_unstable": lti.unstable, "exact_mean_unstable": mean.unstable,
           "floquet_max_abs": {}, "floquet_limit": {}}
    for fam in ("differential_mesh", "encased_mesh", "carrier_bearings"):
        mu, T = floquet_multipliers(system, fam)
        out["floquet_max_abs"][fam] = float(np.abs(mu).max()) if mu.size else None
        out["floquet_limit"][fam] = math.exp(floor * T) if mu.size else None
    out["stable"] = (not lti.unstable and not mean.unstable and
                     all(v is None or v <= out["floquet_limit"][f] for f, v in out["floquet_max_abs"].items()))
    out["tolerance_rule"] = f"{lti.growth_rule}; a multiplier grows when |μ| > exp({floor:.2g}·T)"
    return out


def _max_real(md) -> float:
    """The largest Re λ of the non-rigid modes [1/s]."""
    return float(md.eigenvalues.real[md.n_rigid:].max(initial=-np.inf))
