"""Campbell diagram: natural frequencies against input speed, with excitation orders.

At every speed the whole system is rebuilt (so the journal-bearing coefficients follow the speed
and the static loads) and its damped gyroscopic eigenvalues are computed (Ω·G and Ω²·Kω scale
with the carrier speed).  Excitation lines are the mesh orders h·f1, h·f2 and the rotation
frequencies of both stages, all proportional to speed.  A crossing is reported where a natural
frequency (taken in ascending order at each speed) meets an excitation line between two speeds.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import api
from .campbell_plot import campbell_figure
from ..model.config import GearboxConfig
from ..model.kinematics import compound_kinematics
from .grid import modal_grid
from gearbox_base.units import ConfigError

ORDERS = ("f1", "2f1", "f2", "2f2", "3f2", "fH", "fp", "fs1", "fr1", "fs2", "fm", "fr2")


def excitation(cfg: GearboxConfig) -> dict[str, float]:
    """Excitation frequencies [Hz] of ``cfg`` by name (``2f1`` = second mesh harmonic, ...)."""
    f = compound_kinematics(cfg).frequencies_Hz
    out = {}
    for name in ORDERS:
        k = int(name[0]) if name[0].isdigit() else 1
        out[name] = k * f[name.lstrip("0123456789")]
    return out


@dataclass
class CampbellResults:
    speeds_rpm: np.ndarray            # (S,)
    frequencies_Hz: np.ndarray        # (S, modes) ascending natural frequencies
    damping_ratios: np.ndarray        # (S, modes)
    excitations_Hz: dict              # name -> (S,)
    crossings: list                   # [{"order", "mode", "speed_rpm", "frequency_Hz"}]

    def to_json(self, path=None) -> dict:
        d = {"speeds_rpm": self.speeds_rpm.tolist(), "natural_frequencies_Hz": self.frequencies_Hz.tolist(),
             "damping_ratios": self.damping_ratios.tolist(),
             "excitations_Hz": {k: v.tolist() for k, v in self.excitations_Hz.items()}, "crossings": self.crossings}
        if path is not None:
            Path(path).write_text(json.dumps(d, indent=1))
        return d

    def plot(self, fmax_Hz: float | None = None, ax=None):
        """Two panels: the mesh orders on a linear axis up to 1.2·f1, the rotation orders on a log axis;
        lightly damped modes dark, heavily damped ones (ζ ≥ :data:`LIGHT_DAMPING`) faint; crossings with
        lightly damped modes only, in the colour of their order."""
        return campbell_figure(self, LIGHT_DAMPING, fmax_Hz, ax)


LIGHT_DAMPING = 0.3     # modes damped more than this cannot build a resonance worth marking


def run_campbell(cfg: GearboxConfig, speeds_rpm, n_modes: int = 40, theory: str | None = None,
                 progress: bool = False, case=None) -> CampbellResults:
    """Natural frequencies at each input speed (bearings recomputed at each speed)."""
    speeds = np.asarray(speeds_rpm, float)
    if np.any(speeds <= 0):
        raise ConfigError("campbell --speeds: speeds must be > 0 r/min (journal bearings need rotation)")
    if case is None:
        case = api.load_case(cfg)
    bearings = cfg.bearings if theory is None else dataclasses.replace(cfg.bearings, theory=theory)

    def config_at(n):
        return dataclasses.replace(cfg, operating=dataclasses.replace(cfg.operating, input_speed=n * 2 * math.pi / 60),
                                   bearings=bearings)

    F, Z = modal_grid(speeds, lambda n: api.build_system(config_at(n), case=case), n_modes, "Campbell: speeds",
                      progress)
    lines = [excitation(config_at(n)) for n in speeds]
    exc = {k: np.array([ln[k] for ln in lines]) for k in ORDERS}
    return CampbellResults(speeds, F, Z, exc, find_crossings(speeds, F, exc, Z))


def find_crossings(speeds, F, exc, Z=None) -> list[dict]:
    """Where each natural frequency meets each excitation line (linear interpolation between speeds),
    with the mode's damping ratio there when ``Z`` is given."""
    out = []
    for name, line in exc.items():
        d = F - line[:, None]
        for k in range(F.shape[1]):
            s = np.sign(d[:, k])
            for i in np.where(s[:-1] * s[1:] < 0)[0]:
                a = d[i, k] / (d[i, k] - d[i + 1, k])
                c = {"order": name, "mode": int(k + 1),
                     "speed_rpm": float(speeds[i] + a * (speeds[i + 1] - speeds[i])),
                     "frequency_Hz": float(F[i, k] + a * (F[i + 1, k] - F[i, k]))}
                if Z is not None:
                    c["damping_ratio"] = float(Z[i, k] + a * (Z[i + 1, k] - Z[i, k]))
                out.append(c)
    return sorted(out, key=lambda c: (c["speed_rpm"], c["frequency_Hz"]))
