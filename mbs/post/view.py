"""What a results object offers whether it was just computed or re-opened from disk.

:class:`ResultsView` holds the labelled accessors (bearing force, RMS, load sharing, spectra) and the
plots on the force histories alone; :class:`mbs.post.results.Results` (computed, with its
:class:`~mbs.solvers.response.Response`) and :class:`mbs.post.saved.SavedResults` (read back from a
``results.nc``) are the two kinds of it, so a notebook re-opens any ``--out`` and plots it the same way::

    >>> from mbs.post.results import Results
    >>> res = Results.load("out")          # gearbox run / gearbox transient output
    >>> res.summary()["lsc"]["encased"]["B"]
    >>> res.plot("bearing", "output")      # Fig. 5 style; res.plot("lsc", stage="encased"): Figs 7-8
"""
from __future__ import annotations

import numpy as np

from .metrics import DIRECTIONS, rms_dynamic, rms_resultant


def amplitude_spectrum(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies [Hz], single-sided amplitude) of the mean-removed signal(s) along the last axis."""
    x = np.asarray(x) - np.mean(x, axis=-1, keepdims=True)
    n = x.shape[-1]
    w = np.hanning(n)
    X = np.fft.rfft(x * w, axis=-1)
    amp = 2.0 * np.abs(X) / w.sum()
    return np.fft.rfftfreq(n, dt), amp


class ResultsView:
    """Accessors and plots of a results object.  Expects ``t`` (T,) [s], ``solver``, ``frequencies_Hz``,
    ``bearing`` {name: (2, T) global Z, Y [N]}, ``mesh`` {name: (T,) [N]}, ``lsc_periods``
    {(stage, kind): (N_planets, n_periods)} and ``foundation`` ((2, T) [N] or None)."""

    def bearing_force(self, name: str, direction: str) -> np.ndarray:
        return self.bearing[name][DIRECTIONS.index(direction)]

    def rms_resultant(self, name: str) -> float:
        """Paper Eq. 31 on the total bearing force (static load included) [N]."""
        return rms_resultant(self.bearing[name])

    def rms_dynamic(self, name: str) -> float:
        """Paper Eq. 31 on the dynamic bearing force, its mean removed [N] (:func:`mbs.post.metrics.rms_dynamic`)."""
        return rms_dynamic(self.bearing[name])

    def lsc(self, stage: str) -> dict:
        """Per-planet LSC of each mesh kind, their per-period ranges and the stage's B (Eq. 28-30) [-]."""
        out = {}
        B = 0.0
        for kind in ("external", "internal"):
            b = self.lsc_periods.get((stage, kind))
            if b is None:
                continue
            per_planet = (np.abs(b - 1.0).max(axis=1) + 1.0).tolist()
            out[kind] = per_planet
            out[f"{kind}_range"] = [float(b.min()), float(b.max())]
            B = max(B, max(per_planet))
        out["B"] = B
        return out

    def spectrum(self, name: str, direction: str) -> tuple[np.ndarray, np.ndarray]:
        """(frequencies [Hz], amplitude [N]) of one bearing force component, Hann window, mean removed."""
        return amplitude_spectrum(self.bearing_force(name, direction), self.t[1] - self.t[0])

    def leading_lines(self, name: str, direction: str, count: int = 5) -> list[dict]:
        f, a = self.spectrum(name, direction)
        idx = []
        for i in np.argsort(a)[::-1]:
            if all(abs(i - j) > 3 for j in idx):
                idx.append(i)
            if len(idx) == count:
                break
        return [{"frequency_Hz": float(f[i]), "amplitude_N": float(a[i])} for i in idx]

    def plot(self, what: str = "bearing", name: str | None = None, stage: str | None = None, **kw):
        """A figure (matplotlib, the caller's backend): ``"bearing"`` — the time history and line spectra
        of bearing ``name`` (default: the output journal; paper Figs 5-6); ``"lsc"`` — b_i(k) per mesh
        period of ``stage`` (default: the encased stage; Figs 7-8).  ``kw`` goes to the figure function."""
        from .plots import bearing_figure, lsc_figure
        if what == "bearing":
            name = name or ("output" if "output" in self.bearing else next(iter(self.bearing)))
            if name not in self.bearing:
                raise KeyError(f"no bearing {name!r}; the results have {', '.join(self.bearing)}")
            return bearing_figure(self, name, **kw)
        if what == "lsc":
            stages = sorted({k[0] for k in self.lsc_periods})
            stage = stage or ("encased" if "encased" in stages else stages[0])
            if stage not in stages:
                raise KeyError(f"no stage {stage!r}; the results have {', '.join(stages)}")
            return lsc_figure(self, stage)
        raise ValueError(f"plot: {what!r} is not one of 'bearing', 'lsc'")
