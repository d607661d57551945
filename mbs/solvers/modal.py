"""Damped, gyroscopic modal analysis of the LTI system ``M q̈ + D q̇ + K q = 0``.

Rigid-body (zero) modes are recognised, not left to round-off: a free rotation is a double zero of
the state matrix (a Jordan pair), which LAPACK splits into two real roots of either sign at about
√ε times the stiffness scale.  A root counts as zero when |λ| ≤ ``ZERO_TOL``·ω_K (ω_K = √ of the
largest singular value of L⁻¹KL⁻ᵀ, M = LLᵀ: the stiffness scale, untouched by the fast damper roots)
*and* K has a null space at that scale to hold it; the null space gives the mode count and the
freedoms each mode moves.  Growth is judged against the round-off of the roots (``growth_tolerance``):
Re λ > ``GROWTH_REL``·|λ| + ``GROWTH_FLOOR``·ε·‖A‖ (A the balanced state matrix), stated in every report.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg as sla

from ..model.system import LinearSystem

# |λ| ≤ ZERO_TOL·ω_K is a zero root: 1000× the √ε splitting of a double zero seen (6.1e-5 at ω_K 7.4e4
# 1/s), and 1e-6 of the stiffness scale is far below any physical mode of a gearbox
ZERO_TOL = 1e-6
# growth: Re λ above 1e-9 of the root's own magnitude plus 1000 round-off units of the state matrix
# (room for a root condition number up to 1e3); the reduced default's floor is 1.4e-4 1/s
GROWTH_REL = 1e-9
GROWTH_FLOOR = 1e3


@dataclass
class ModalResults:
    """Modes of the state matrix, one per mode: rigid-body modes first (λ = 0), then one root per
    conjugate pair (ω ≥ 0) and each real root once.

    Attributes
    ----------
    eigenvalues : complex array [1/s]; exactly 0 for the rigid-body modes
    natural_frequencies_Hz : |λ|/2π; 0 for the rigid-body modes, ascending after them
    damped_frequencies_Hz : Im λ / 2π
    damping_ratios : −Re λ / |λ| (0 for the rigid-body modes by convention)
    shapes : (n_dof, n_modes) complex displacement shapes, normalised to max |·| = 1
    dof_names : names of the rows of ``shapes``
    n_rigid : number of rigid-body modes (the dimension of K's null space)
    stiffness_scale_1_s : ω_K [1/s], the scale of the zero-root tolerance
    growth_floor_1_s : the absolute part of the growth tolerance [1/s] (GROWTH_FLOOR·ε·‖A‖)
    rigid_roots : the roots taken as the rigid-body zeros (their round-off values) [1/s]
    """

    eigenvalues: np.ndarray
    natural_frequencies_Hz: np.ndarray
    damped_frequencies_Hz: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray
    dof_names: tuple
    n_rigid: int = 0
    stiffness_scale_1_s: float = 0.0
    growth_floor_1_s: float = 0.0
    rigid_roots: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))

    @property
    def growth_rule(self) -> str:
        return (f"Re λ > {GROWTH_REL:g}·|λ| + {self.growth_floor_1_s:.2g} 1/s ({GROWTH_FLOOR:g} round-off units "
                "of the balanced state matrix); rigid-body zeros excluded")

    @property
    def rigid_body(self) -> np.ndarray:
        """Indices of the rigid-body (zero) modes."""
        return np.arange(self.n_rigid)

    @property
    def unstable(self) -> list[dict]:
        """Modes with Re λ above the growth tolerance, named by their dominant DOF (never a rigid-body mode)."""
        out = []
        lam = self.eigenvalues
        grow = lam.real > GROWTH_REL * np.abs(lam) + self.growth_floor_1_s
        grow[: self.n_rigid] = False
        for k in np.flatnonzero(grow):
            out.append({"mode": int(k + 1), "eigenvalue_real_1_s": float(self.eigenvalues[k].real),
                        "frequency_Hz": float(self.natural_frequencies_Hz[k]),
                        "dominant_dofs": self.dominant_dofs(k)})
        return out

    @property
    def overdamped(self) -> np.ndarray:
        """Indices of the real non-zero eigenvalues (ζ ≥ 1: decaying without oscillation, e.g. oil-film and
        isolator-damper roots); they have a decay rate, not a natural frequency."""
        lam = self.eigenvalues
        real = np.abs(lam.imag) <= 1e-9 * np.maximum(1.0, np.abs(lam))
        real[: self.n_rigid] = False
        return np.flatnonzero(real)

    @property
    def oscillatory(self) -> np.ndarray:
        """Indices of the complex eigenvalue pairs (the natural frequencies proper)."""
        return np.setdiff1d(np.arange(self.n_rigid, len(self.eigenvalues)), self.overdamped)

    def dominant_dofs(self, k: int, count: int = 3) -> list[str]:
        amp = np.abs(self.shapes[:, k])
        keep = [i for i in np.argsort(amp)[::-1][:count] if amp[i] > 1e-6 * amp.max()]
        return [self.dof_names[i] for i in keep]

    def rigid_body_modes(self) -> dict:
        """Count, tolerance and the freedoms each rigid-body mode moves (its DOFs with ≥ 1 % of the largest)."""
        modes = []
        for k in self.rigid_body:
            amp = np.abs(self.shapes[:, k])
            moved = [self.dof_names[i] for i in np.argsort(amp)[::-1] if amp[i] >= 0.01]
            modes.append({"mode": int(k + 1), "moves": moved})
        return {"count": self.n_rigid, "zero_tolerance_1_s": ZERO_TOL * self.stiffness_scale_1_s,
                "round_off_roots_1_s": [complex_pair(z) for z in self.rigid_roots], "modes": modes}

    def to_json(self, path: str | Path | None = None) -> dict:
        d = {
            "natural_frequencies_Hz": self.natural_frequencies_Hz.tolist(),
            "damped_frequencies_Hz": self.damped_frequencies_Hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "eigenvalues_real_1_s": self.eigenvalues.real.tolist(),
            "eigenvalues_imag_rad_s": self.eigenvalues.imag.tolist(),
            "dominant_dofs": [self.dominant_dofs(k) for k in range(len(self.eigenvalues))],
            "unstable": self.unstable,
            "growth_tolerance": {"relative": GROWTH_REL, "floor_1_s": self.growth_floor_1_s, "rule": self.growth_rule},
            "rigid_body_modes": self.rigid_body_modes(),
            "oscillatory_modes": (self.oscillatory + 1).tolist(),
            "overdamped_roots": [{"mode": int(k + 1), "decay_rate_1_s": float(-self.eigenvalues[k].real),
                                  "dominant_dofs": self.dominant_dofs(k)} for k in self.overdamped],
            "dof_names": list(self.dof_names),
        }
        if path is not None:
            Path(path).write_text(json.dumps(d, indent=1))
        return d

    def plot(self, ax=None, fmax_Hz: float | None = None):
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        f = self.natural_frequencies_Hz
        sel = f <= (fmax_Hz or f.max() + 1)
        ax.semilogy(f[sel], np.maximum(self.damping_ratios[sel], 1e-6), "o")
        ax.set_xlabel("natural frequency [Hz]")
        ax.set_ylabel("damping ratio [-]")
        ax.grid(True, which="both", alpha=0.3)
        return ax


def complex_pair(z: complex) -> list[float]:
    return [float(z.real), float(z.imag)]


def state_matrix(M: np.ndarray, D: np.ndarray, K: np.ndarray) -> np.ndarray:
    n = M.shape[0]
    Minv_K = np.linalg.solve(M, K)
    Minv_D = np.linalg.solve(M, D)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv_K, -Minv_D]])


def rigid_body_basis(M: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, float]:
    """(n, r) basis of K's null space and the stiffness scale ω_K [1/s].

    Found in the mass metric: singular values of L⁻¹KL⁻ᵀ (M = LLᵀ) at most ZERO_TOL² of the largest
    (ω ≤ ZERO_TOL·ω_K, the zero-root test's scale); each column rotated onto its own pivot DOF so that a
    mode reads as the freedom it moves."""
    L = np.linalg.cholesky(0.5 * (M + M.T))
    Kt = sla.solve_triangular(L, sla.solve_triangular(L, K.T, lower=True).T, lower=True)
    _, s, vh = np.linalg.svd(Kt)
    omega_K = float(np.sqrt(s[0])) if s.size else 0.0
    r = int(np.sum(s <= ZERO_TOL ** 2 * max(s[0], 1e-300))) if s.size else 0
    if r == 0:
        return np.zeros((M.shape[0], 0)), omega_K
    V = sla.solve_triangular(L.T, vh[-r:].T, lower=False)           # v = L⁻ᵀ u
    _, _, piv = sla.qr(V.T, pivoting=True)
    V = V @ np.linalg.inv(V[piv[:r]])                               # V[pivots] = I
    return V / np.abs(V).max(axis=0), omega_K


def zero_roots(lam: np.ndarray, n_rigid: int, omega_K: float) -> np.ndarray:
    """Indices of the roots that are the rigid-body zeros: at most 2 per null vector of K (a Jordan pair
    when no damper acts on that motion), the smallest ones with |λ| ≤ ZERO_TOL·ω_K."""
    if n_rigid == 0 or not lam.size:
        return np.zeros(0, int)
    mag = np.abs(lam)
    small = np.flatnonzero(mag <= ZERO_TOL * omega_K)
    return small[np.argsort(mag[small])][: 2 * n_rigid]


def growth_floor(A: np.ndarray) -> float:
    """GROWTH_FLOOR·ε·‖A‖_F of the balanced state matrix [1/s]: the absolute round-off level of its roots."""
    Ab, _ = sla.matrix_balance(A)
    return GROWTH_FLOOR * np.finfo(float).eps * float(np.linalg.norm(Ab))


def run_modal(system: LinearSystem, damped: bool = True) -> ModalResults:
    """Eigen-analysis of the mean LTI system (``damped=False``: D = ΩG only, gyroscopic but undamped)."""
    D = system.D if damped else system.Omega * system.G
    return modes_of(system.M, D, system.K, system.dof_names)


def modes_of(M, D, K, dof_names) -> ModalResults:
    n = M.shape[0]
    A = state_matrix(M, D, K)
    lam, vec = sla.eig(A)
    rigid, omega_K = rigid_body_basis(M, K)
    zero = zero_roots(lam, rigid.shape[1], omega_K)
    rigid_roots = lam[zero]
    rest = np.setdiff1d(np.arange(lam.size), zero)
    lam, vec = lam[rest], vec[:n, rest]
    keep = lam.imag > -1e-9 * np.maximum(1.0, np.abs(lam))
    # real (overdamped) eigenvalues come once each; oscillatory ones once per conjugate pair
    lam, vec = lam[keep], vec[:, keep]
    wn = np.abs(lam)
    order = np.argsort(wn)
    lam, vec, wn = lam[order], vec[:, order], wn[order]
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(wn > 0, -lam.real / np.where(wn > 0, wn, 1.0), 0.0)
    r = rigid.shape[1]
    lam = np.concatenate([np.zeros(r, complex), lam])
    wn = np.concatenate([np.zeros(r), wn])
    zeta = np.concatenate([np.zeros(r), zeta])
    vec = np.hstack([rigid.astype(complex), vec])
    shapes = vec / np.maximum(np.abs(vec).max(axis=0), 1e-300)
    return ModalResults(lam, wn / (2 * math.pi), np.abs(lam.imag) / (2 * math.pi), zeta, shapes, tuple(dof_names),
                        n_rigid=r, stiffness_scale_1_s=omega_K, growth_floor_1_s=growth_floor(A),
                        rigid_roots=rigid_roots)


def growing_roots(M, D, K) -> tuple[np.ndarray, float]:
    """Eigenvalues (no vectors, ~3× cheaper) whose real part exceeds the growth tolerance, rigid-body
    zeros excluded; and the tolerance's floor [1/s]."""
    A = state_matrix(M, D, K)
    lam = sla.eigvals(A)
    floor = growth_floor(A)
    grow = lam.real > GROWTH_REL * np.abs(lam) + floor
    if np.any(grow):
        rigid, omega_K = rigid_body_basis(M, K)
        grow[zero_roots(lam, rigid.shape[1], omega_K)] = False
    return lam[grow], floor
