"""The output metrics, each written once: name, unit, labels and how it is computed.

:class:`mbs.post.results.Results` puts them into ``summary.json``, the sweep store
(:meth:`mbs.studies.sweep.store.ResultStore.combined`) makes one variable and one curve of each, the sweep
figures draw each, and the ``gearbox run`` table prints each: a new metric is one entry here.

* :data:`FORCE_METRICS`: scalars of a global (Z, Y) force history [N], shape (2, T), reported for
  every bearing (``summary["bearing_force_N"][name]``) and for the foundation;
* :data:`STAGE_METRICS`: scalars of a stage's load-sharing block (``summary["lsc"][stage]``);
* :data:`RANGE_STATS`: the per-direction statistics of a force history (``{"Z": {min, max, mean}, ...}``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

DIRECTIONS = ("Z", "Y")
RANGE_STATS = ("min", "max", "mean")
STAGES = ("differential", "encased")


def rms_resultant(F: np.ndarray) -> float:
    """Paper Eq. 31: RMS of the resultant of a (2, T) force history [N]."""
    return float(np.sqrt(np.mean(F[0] ** 2 + F[1] ** 2)))


def rms_dynamic(F: np.ndarray) -> float:
    """Paper Eq. 31 on the dynamic part of a (2, T) force history, its mean removed [N].

    The paper's forces look dynamic only (Fig. 5: output shaft Z -2300...2440 N about a near-zero
    mean, although the shaft carries weight and gear reactions); the static part of the planet
    bearings (~50-70 kN here) would otherwise hide every dynamic trend of Figs 9-14."""
    return rms_resultant(F - F.mean(axis=1, keepdims=True))


# |B − 1| below this is perfect load sharing for every purpose: differences are measured against it there
LSC_FLOOR = 1e-4


def lsc_rel_diff(a: float, b: float, floor: float = LSC_FLOOR) -> float:
    """A difference of load-sharing values relative to the quantity, b − 1 of the reference ``b`` (B − 1
    for a stage), with an absolute floor: (a − b) / max(|b − 1|, floor).  B itself is the wrong scale: at
    B = 1.003 a 1 % tolerance on B is three times the whole signal B − 1."""
    return float((a - b) / max(abs(b - 1.0), floor))


@dataclass(frozen=True)
class ForceMetric:
    """A scalar of a global (Z, Y) force history (2, T) [N]."""
    name: str                            # key in the summary's force records; variable of sweep.nc
    label: str                           # long name (sweep.nc attribute)
    axis_label: str                      # y label of the sweep figures
    column: str                          # heading in the ``gearbox run`` table
    figure_suffix: str                   # file-name suffix of its sweep figures
    of: Callable[[np.ndarray], float]
    unit: str = "N"

    @property
    def curve(self) -> str:
        """Key of its curves in the sweep's summary.json."""
        return f"{self.name}_{self.unit}"


@dataclass(frozen=True)
class StageMetric:
    """A scalar of a stage's load-sharing block (:meth:`mbs.post.results.Results.lsc`)."""
    name: str                            # key in ``summary["lsc"][stage]``; variable of sweep.nc; its curve
    label: str
    axis_label: str                      # y label of the sweep figures; ``{symbol}`` is the stage's symbol
    figure: str                          # file-name stem of its sweep figure
    symbols: tuple = ("Bp", "Bm")        # per stage of :data:`STAGES`
    unit: str = "1"

    @property
    def curve(self) -> str:
        return self.name


FORCE_METRICS = (
    ForceMetric("rms_resultant", "RMS resultant bearing force (Eq. 31)", "RMS resultant force [N]", "RMS |F|", "",
                rms_resultant),
    ForceMetric("rms_dynamic", "RMS resultant of the dynamic bearing force (Eq. 31, mean removed)",
                "RMS dynamic resultant [N]", "RMS dyn", "_dynamic", rms_dynamic),
)

STAGE_METRICS = (
    StageMetric("B", "load sharing coefficient B of the stage (Eq. 30)", "LSC {symbol} [-]", "lsc"),
)


def force_ranges(F: np.ndarray) -> dict:
    """``{"Z": {min, max, mean}, "Y": {...}}`` of a (2, T) global force history [N]."""
    stat = {"min": np.min, "max": np.max, "mean": np.mean}
    return {d: {k: float(stat[k](F[i])) for k in RANGE_STATS} for i, d in enumerate(DIRECTIONS)}


def force_record(F: np.ndarray) -> dict:
    """The summary record of a (2, T) force history: its ranges, then every force metric [N]."""
    return {**force_ranges(F), **{m.name: m.of(F) for m in FORCE_METRICS}}
