"""Damped, gyroscopic modal analysis of the LTI system ``M q̈ + D q̇ + K q = 0``."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg as sla

from ..system import LinearSystem


@dataclass
class ModalResults:
    """Eigenvalues λ = σ + iω of the state matrix, one per mode with ω ≥ 0 (conjugates dropped).

    Attributes
    ----------
    eigenvalues : complex array [1/s]
    natural_frequencies_Hz : |λ|/2π, ascending
    damped_frequencies_Hz : Im λ / 2π
    damping_ratios : −Re λ / |λ|
    shapes : (n_dof, n_modes) complex displacement shapes, normalised to max |·| = 1
    dof_names : names of the rows of ``shapes``
    """

    eigenvalues: np.ndarray
    natural_frequencies_Hz: np.ndarray
    damped_frequencies_Hz: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray
    dof_names: tuple

    @property
    def unstable(self) -> list[dict]:
        """Modes with Re λ > 0, named by their dominant DOF."""
        out = []
        for k in np.where(self.eigenvalues.real > 1e-9 * np.maximum(1.0, np.abs(self.eigenvalues)))[0]:
            out.append({"mode": int(k + 1), "eigenvalue_real_1_s": float(self.eigenvalues[k].real),
                        "frequency_Hz": float(self.natural_frequencies_Hz[k]),
                        "dominant_dofs": self.dominant_dofs(k)})
        return out

    @property
    def overdamped(self) -> np.ndarray:
        """Indices of the real eigenvalues (ζ ≥ 1: decaying without oscillation, e.g. oil-film and
        isolator-damper roots); they have a decay rate, not a natural frequency."""
        lam = self.eigenvalues
        return np.flatnonzero(np.abs(lam.imag) <= 1e-9 * np.maximum(1.0, np.abs(lam)))

    @property
    def oscillatory(self) -> np.ndarray:
        """Indices of the complex eigenvalue pairs (the natural frequencies proper)."""
        return np.setdiff1d(np.arange(len(self.eigenvalues)), self.overdamped)

    def dominant_dofs(self, k: int, count: int = 3) -> list[str]:
        amp = np.abs(self.shapes[:, k])
        return [self.dof_names[i] for i in np.argsort(amp)[::-1][:count]]

    def to_json(self, path: str | Path | None = None) -> dict:
        d = {
            "natural_frequencies_Hz": self.natural_frequencies_Hz.tolist(),
            "damped_frequencies_Hz": self.damped_frequencies_Hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "eigenvalues_real_1_s": self.eigenvalues.real.tolist(),
            "eigenvalues_imag_rad_s": self.eigenvalues.imag.tolist(),
            "dominant_dofs": [self.dominant_dofs(k) for k in range(len(self.eigenvalues))],
            "unstable": self.unstable,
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


def state_matrix(M: np.ndarray, D: np.ndarray, K: np.ndarray) -> np.ndarray:
    n = M.shape[0]
    Minv_K = np.linalg.solve(M, K)
    Minv_D = np.linalg.solve(M, D)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv_K, -Minv_D]])


def run_modal(system: LinearSystem, damped: bool = True) -> ModalResults:
    """Eigen-analysis of the mean LTI system (``damped=False``: D = ΩG only, gyroscopic but undamped)."""
    D = system.D if damped else system.Omega * system.G
    return modes_of(system.M, D, system.K, system.dof_names)


def modes_of(M, D, K, dof_names) -> ModalResults:
    n = M.shape[0]
    lam, vec = sla.eig(state_matrix(M, D, K))
    keep = lam.imag > -1e-9 * np.maximum(1.0, np.abs(lam))
    # real (overdamped / rigid) eigenvalues come once each; oscillatory ones once per conjugate pair
    lam, vec = lam[keep], vec[:n, keep]
    wn = np.abs(lam)
    order = np.argsort(wn)
    lam, vec, wn = lam[order], vec[:, order], wn[order]
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(wn > 0, -lam.real / np.where(wn > 0, wn, 1.0), 0.0)
    shapes = vec / np.maximum(np.abs(vec).max(axis=0), 1e-300)
    return ModalResults(lam, wn / (2 * math.pi), np.abs(lam.imag) / (2 * math.pi), zeta, shapes, tuple(dof_names))
