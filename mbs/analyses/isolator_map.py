"""Isolator resonance map: natural frequencies of the coupled system vs isolator stiffness and count.

The paper explains its bearing-force knees (≈30 and ≈200 N/µm) by natural frequencies approaching
the excitation.  This module computes the coupled eigenvalues over the isolator parameters (the
case is re-assembled at the reduced level for each isolator set, the gear train is not rebuilt:
the bearing loads barely depend on the isolators, so the film coefficients of the baseline are
kept) and reports, per parameter value, the natural frequency nearest to each excitation line.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from .. import api
from ..model.config import GearboxConfig
from .grid import modal_grid
from ..model.system import assemble
from ..model.train import build_train
from gearbox_base.units import ConfigError
from ..post.plot_style import colours, legend_outside, merged_marks

EXCITATIONS = ("f1", "f2", "fH", "fp", "fr1", "fs2", "fm")


@dataclass
class IsolatorMap:
    parameter: str                 # "isolator_stiffness_N_m" or "n_isolators"
    values: np.ndarray             # (P,)
    frequencies_Hz: np.ndarray     # (P, modes)
    damping_ratios: np.ndarray     # (P, modes)
    excitations_Hz: dict           # name -> Hz (independent of the isolators)
    nearest: dict                  # name -> (P,) natural frequency nearest to that line [Hz]

    def to_json(self, path=None) -> dict:
        d = {"parameter": self.parameter, "values": self.values.tolist(),
             "natural_frequencies_Hz": self.frequencies_Hz.tolist(), "damping_ratios": self.damping_ratios.tolist(),
             "excitations_Hz": self.excitations_Hz, "nearest_natural_frequency_Hz": {k: v.tolist() for k, v in self.nearest.items()}}
        if path is not None:
            Path(path).write_text(json.dumps(d, indent=1))
        return d

    def plot(self, ax=None, fmax_Hz: float | None = None):
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots(figsize=(8, 5.5), constrained_layout=True)
        x = self.values / (1e6 if self.parameter == "isolator_stiffness_N_m" else 1.0)
        fmax = fmax_Hz or 1.3 * self.excitations_Hz["f1"]
        for k in range(self.frequencies_Hz.shape[1]):
            f = self.frequencies_Hz[:, k]
            if f.min() <= fmax:     # heavily damped modes (ζ ≥ 0.3) faint: they cannot build a resonance
                damped = np.median(self.damping_ratios[:, k]) >= 0.3
                ax.plot(x, f, ".-", color="0.8" if damped else "0.3", lw=0.5 if damped else 0.8, ms=2 if damped else 3)
        groups = merged_marks(self.excitations_Hz, list(self.excitations_Hz), 0.0, fmax)
        for (_, names, fs), c in zip(groups, colours(len(groups))):
            for f in sorted(set(fs)):   # close lines (fr1, fm) share a colour and one legend entry
                ax.axhline(f, ls="--", lw=1.0, color=c, label=" / ".join(names) if f == min(fs) else None)
        if self.parameter == "isolator_stiffness_N_m":
            ax.set_xscale("log")
            ax.set_xlabel("isolator stiffness [N/µm]")
            for knee in (30, 200):
                ax.axvline(knee, color="r", lw=0.6, alpha=0.5)
        else:
            ax.set_xlabel("number of isolators")
        ax.set_yscale("log")
        ax.set_ylim(0.5, fmax)
        ax.set_ylabel("natural frequency [Hz]")
        ax.set_title("isolator resonance map" + (" (red: the paper's knees at 30 and 200 N/µm)"
                                                 if self.parameter == "isolator_stiffness_N_m" else "")
                     + "; faint: modes with ζ ≥ 0.3", fontsize=10)
        ax.grid(alpha=0.25, which="both")
        legend_outside(ax)
        return ax


def run_isolator_map(cfg: GearboxConfig, parameter: str, values, case_factory: Callable | None = None,
                     n_modes: int = 60, progress: bool = False) -> IsolatorMap:
    """Eigen-analysis for each isolator stiffness [N/m] (at cfg's count) or count (at cfg's stiffness).

    ``case_factory(cfg) -> case`` builds the case of a config; default :func:`mbs.api.load_case`, the one
    route from a config to its case, so every ``[case]`` field (seat layout, rows, mass scale, a user's
    ``case.file``) acts on the map.
    """
    if parameter not in ("isolator_stiffness_N_m", "n_isolators"):
        raise ConfigError("isolator-map: parameter must be isolator_stiffness_N_m or n_isolators")
    values = np.asarray(values, float)
    if parameter == "n_isolators" and (np.any(values < 3) or np.any(values > 18) or np.any(values % 1)):
        raise ConfigError("isolator-map --counts: isolator counts must be integers in [3, 18]")
    if parameter == "isolator_stiffness_N_m" and np.any(values <= 0):
        raise ConfigError("isolator-map --stiffness: isolator stiffness must be > 0")
    if cfg.case.file:
        raise ConfigError("isolator-map: case.file fixes the isolators of its superelement; map a case the config "
                          "reduces (its [case] fields), or reduce the file's mesh with the isolators to map")
    case_factory = case_factory or api.load_case
    base = api.build_system(cfg, case=case_factory(cfg))
    loads = {b.name: b.info.get("load_N") for b in base.bearings if b.info.get("load_N") is not None}
    loads = {k: np.asarray(v) for k, v in loads.items()}

    def system_at(v):
        field = {"n_isolators": int(v)} if parameter == "n_isolators" else {"isolator_stiffness": float(v)}
        cfg_v = cfg.with_changes(case=replace(cfg.case, **field))
        return assemble(build_train(cfg_v, case_factory(cfg_v), loads))

    F, Z = modal_grid(values, system_at, n_modes, f"isolator map: {parameter}", progress)
    exc = {k: float(base.frequencies_Hz[k]) for k in EXCITATIONS if k in base.frequencies_Hz}
    nearest = {k: F[np.arange(len(values)), np.abs(F - f).argmin(axis=1)] for k, f in exc.items()}
    return IsolatorMap(parameter, values, F, Z, exc, nearest)
