"""The in-process loop over a one-dimensional parameter grid: evaluate each value in order, with
progress when asked.  The Campbell diagram (speeds) and the isolator map (stiffness, count) use it;
``gearbox sweep`` runs its cases through an executor into a store instead (:mod:`mbs.studies.sweep.runner`), because
its cases are independent configs worth keeping, while these share one case superelement and one
set of bearing loads in this process.
"""
from __future__ import annotations

from typing import Callable, Iterable

import numpy as np

from gearbox_base.progress import track
from ..solvers.modal import run_modal


def evaluate_grid(values: Iterable, evaluate: Callable, description: str, progress: bool = False) -> list:
    """``[evaluate(v) for v in values]``, in order; a progress bar (or log lines) titled ``description``."""
    return [evaluate(v) for v in (track(values, description) if progress else values)]


def modal_grid(values: Iterable, system_of: Callable, n_modes: int, description: str,
               progress: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies [Hz] and damping ratios [-] of ``system_of(v)`` at each grid value, the lowest
    ``n_modes`` (fewer where some value has fewer oscillatory modes), each (P, modes)."""
    def modes(v):
        md = run_modal(system_of(v))
        return md.natural_frequencies_Hz[:n_modes], md.damping_ratios[:n_modes]

    F, Z = zip(*evaluate_grid(values, modes, description, progress))
    m = min(len(f) for f in F)
    return np.array([f[:m] for f in F]), np.array([z[:m] for z in Z])
