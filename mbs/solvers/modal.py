"""Damped, gyroscopic modal analysis of the LTI system ``M q̈ + D q̇ + K q = 0``.

Rigid-body (zero) modes are recognised, not left to round-off: a free rotation is a double zero of
the state matrix (a Jordan pair), which LAPACK splits into two real roots of either sign at about
√ε·max|λ|.  A root counts as zero when |λ| ≤ ``ZERO_TOL``·max|λ| *and* K has a null space (in the
mass metric) to hold it; the null space gives the mode count and the freedoms each mode moves.
Stability verdicts carry the tolerance ``STABILITY_TOL``·max|λ| on Re λ, stated in every report.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg as sla

from ..system import LinearSystem

# |λ| ≤ ZERO_TOL·max|λ| is a zero root: 100× the √ε splitting of a double zero, and 1e-6 of the
# fastest root is far below any physical mode of a gearbox (0.02 Hz at a 14 kHz top root)
ZERO_TOL = 1e-6
# Re λ > STABILITY_TOL·max|λ| is growth: ~10× the round-off of Re λ for a simple root (ε·‖A‖·κ)
STABILITY_TOL = 1e-8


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
    scale_1_s : max|λ| [1/s], the scale of the zero and stability tolerances
    """

    eigenvalues: np.ndarray
    natural_frequencies_Hz: np.ndarray
    damped_frequencies_Hz: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray
    dof_names: tuple
    n_rigid: int = 0
    scale_1_s: float = 0.0
    rigid_roots: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))

    @property
    def growth_tolerance_1_s(self) -> float:
        """Re λ above this is growth [1/s] (STABILITY_TOL·max|λ|)."""
        return STABILITY_TOL * self.scale_1_s

    @property
    def rigid_body(self) -> np.ndarray:
        """Indices of the rigid-body (zero) modes."""
        return np.arange(self.n_rigid)

    @property
    def unstable(self) -> list[dict]:
        """Modes with Re λ above the growth tolerance, named by their dominant DOF (never a rigid-body mode)."""
        out = []
        for k in np.flatnonzero(self.eigenvalues.real > self.growth_tolerance_1_s):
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
        return {"count": self.n_rigid, "zero_tolerance_1_s": ZERO_TOL * self.scale_1_s,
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
            "growth_tolerance_1_s": self.growth_tolerance_1_s,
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


def rigid_body_basis(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(n, r) basis of K's null space, found in the mass metric (singular values of L⁻¹KL⁻ᵀ, M = LLᵀ,
    at most ZERO_TOL² of the largest: the same ω-scale as the zero-root test), each column rotated onto
    its own pivot DOF so that a mode reads as the freedom it moves."""
    L = np.linalg.cholesky(0.5 * (M + M.T))
    Kt = sla.solve_triangular(L, sla.solve_triangular(L, K.T, lower=True).T, lower=True)
    _, s, vh = np.linalg.svd(Kt)
    r = int(np.sum(s <= ZERO_TOL ** 2 * max(s[0], 1e-300)))
    if r == 0:
        return np.zeros((M.shape[0], 0))
    V = sla.solve_triangular(L.T, vh[-r:].T, lower=False)           # v = L⁻ᵀ u
    _, _, piv = sla.qr(V.T, pivoting=True)
    V = V @ np.linalg.inv(V[piv[:r]])                               # V[pivots] = I
    return V / np.abs(V).max(axis=0)


def zero_roots(lam: np.ndarray, n_rigid: int) -> np.ndarray:
    """Indices of the roots that are the rigid-body zeros: at most 2 per null vector of K (a Jordan pair
    when no damper acts on that motion), the smallest ones with |λ| ≤ ZERO_TOL·max|λ|."""
    if n_rigid == 0 or not lam.size:
        return np.zeros(0, int)
    mag = np.abs(lam)
    small = np.flatnonzero(mag <= ZERO_TOL * mag.max())
    return small[np.argsort(mag[small])][: 2 * n_rigid]


def run_modal(system: LinearSystem, damped: bool = True) -> ModalResults:
    """Eigen-analysis of the mean LTI system (``damped=False``: D = ΩG only, gyroscopic but undamped)."""
    D = system.D if damped else system.Omega * system.G
    return modes_of(system.M, D, system.K, system.dof_names)


def modes_of(M, D, K, dof_names) -> ModalResults:
    n = M.shape[0]
    lam, vec = sla.eig(state_matrix(M, D, K))
    scale = float(np.abs(lam).max()) if lam.size else 0.0
    rigid = rigid_body_basis(M, K)
    zero = zero_roots(lam, rigid.shape[1])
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
                        n_rigid=r, scale_1_s=scale, rigid_roots=rigid_roots)


def growing_roots(M, D, K) -> tuple[np.ndarray, float]:
    """Eigenvalues (no vectors, ~3× cheaper) whose real part exceeds the growth tolerance, rigid-body
    zeros excluded; and that tolerance [1/s]."""
    lam = sla.eigvals(state_matrix(M, D, K))
    tol = STABILITY_TOL * float(np.abs(lam).max()) if lam.size else 0.0
    grow = lam.real > tol
    if np.any(grow):
        zero = zero_roots(lam, rigid_body_basis(M, K).shape[1])
        grow[zero] = False
    return lam[grow], tol
