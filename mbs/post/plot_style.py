"""Shared pieces of every figure: line spectra as stems, merged frequency markers, legends off the
traces, the part of the window a time plot shows, distinct colours for many curves."""
from __future__ import annotations

import math

import numpy as np

# markers closer than this (ratio of frequencies) share one label: fH = fr2 exactly, fr1 and fm are 7 % apart
MERGE_RATIO = 1.12
# stems below this fraction of the largest line are not drawn (leakage and round-off)
STEM_FLOOR = 1e-4


def colours(n: int) -> list:
    """``n`` distinct colours (tab10, then tab20's lighter halves)."""
    import matplotlib.pyplot as plt
    base = list(plt.get_cmap("tab10").colors) + list(plt.get_cmap("tab20").colors[1::2])
    return [base[k % len(base)] for k in range(n)]


def line_peaks(f: np.ndarray, a: np.ndarray, floor: float = STEM_FLOOR, width: int = 3) -> np.ndarray:
    """Indices of the spectral lines of an amplitude spectrum: local maxima over ±``width`` bins above
    ``floor`` × the largest (a Hann window spreads one line over three bins)."""
    if a.size == 0 or not np.isfinite(a).any() or a.max() <= 0:
        return np.zeros(0, int)
    pad = np.pad(a, width, constant_values=-np.inf)
    win = np.lib.stride_tricks.sliding_window_view(pad, 2 * width + 1)
    is_max = (a >= win.max(axis=1)) & (a > floor * a.max())
    return np.flatnonzero(is_max)


def stem_spectrum(ax, f, a, fmin: float, fmax: float, label: str | None = None, colour=None, marker: str = "o",
                  offset: float = 1.0):
    """The lines of spectrum (f, a) as stems on log-log axes; ``offset`` shifts them sideways (ratio) so
    that two spectra on one axis stay apart."""
    m = (f >= fmin) & (f <= fmax)
    f, a = f[m], a[m]
    k = line_peaks(f, a)
    if not len(k):
        return None
    lo = max(a[k].max() * STEM_FLOOR, 1e-12)
    x = f[k] * offset
    ax.vlines(x, lo, a[k], colors=[colour or "C0"], lw=1.1)
    h = ax.plot(x, a[k], marker, ms=3.5, color=colour or "C0", ls="none", label=label)[0]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(fmin, fmax)
    bottom = ax.get_ylim()[0]
    ax.set_ylim(max(bottom, lo * 0.8) if bottom > 0 else lo * 0.8, None)
    ax.grid(alpha=0.25, which="major")
    return h


def merged_marks(freqs: dict, names, fmin: float, fmax: float) -> list[tuple[float, list[str], list[float]]]:
    """Characteristic frequencies in (fmin, fmax) grouped when within :data:`MERGE_RATIO`:
    ``[(label position, names, frequencies)]``."""
    pts = sorted((float(freqs[n]), n) for n in names if freqs.get(n) and fmin < freqs[n] < fmax)
    groups: list[list[tuple[float, str]]] = []
    for f, n in pts:
        if groups and f / groups[-1][0][0] < MERGE_RATIO:
            groups[-1].append((f, n))
        else:
            groups.append([(f, n)])
    return [(math.exp(np.mean([math.log(f) for f, _ in g])), [n for _, n in g], [f for f, _ in g]) for g in groups]


def mark_frequencies(ax, freqs: dict, names, fmin: float, fmax: float, label: bool = True):
    """Dashed lines at the characteristic frequencies; coinciding ones share one label (``fH = fr2``
    when equal, ``fr1 / fm`` when close), labels on top of the axes, off the data."""
    for pos, ns, fs in merged_marks(freqs, names, fmin, fmax):
        for f in sorted(set(fs)):
            ax.axvline(f, color="0.6", lw=0.6, ls="--", zorder=0)
        if label:
            equal = max(fs) / min(fs) < 1.001
            text = (" = " if equal else " / ").join(ns)
            ax.annotate(text, (pos, 1.0), xycoords=("data", "axes fraction"), xytext=(0, 2),
                        textcoords="offset points", rotation=90, ha="center", va="bottom", fontsize=7, color="0.3")


def legend_outside(ax, **kw):
    """Legend to the right of the axes (never on the traces)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=kw.pop("fontsize", 7),
                     frameon=False, **kw)


def window_note(t: np.ndarray, t_span_s: float) -> str:
    """'first 20.0 ms of the 822.9 ms window' (what part of the analysed window a time plot shows)."""
    dt = t[1] - t[0] if len(t) > 1 else 0.0
    total = t[-1] - t[0] + dt
    shown = min(t_span_s, total)
    if shown >= total * 0.999:
        return f"the whole {1e3 * total:.1f} ms window"
    return f"first {1e3 * shown:.1f} ms of the {1e3 * total:.1f} ms window (t = {1e3 * t[0]:.1f} ms at its start)"


def mean_dwarfs(F: np.ndarray, ratio: float = 5.0) -> bool:
    """Whether the mean of a (2, T) force is so large against its dynamic range that a common axis hides
    the dynamic part (the encased planets: ~60 kN mean, ~1 kN dynamic)."""
    mean = np.abs(F.mean(axis=1)).max()
    span = max(float(np.ptp(F[0])), float(np.ptp(F[1])), 1e-30)
    return mean > ratio * span
