"""Figures in the style of the paper's Figs 5–8, from a results object (:class:`~mbs.post.view.ResultsView`:
computed or re-opened).  Pyplot in the caller's backend: the library never chooses one."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .plot_style import colours, legend_outside, mark_frequencies, mean_dwarfs, stem_spectrum, window_note

# labels of the characteristic frequencies drawn on spectra
_MARKS = ("f1", "f2", "fH", "fp", "fr1", "fs2", "fm", "fr2")
_STYLE = {"Z": ("C0", "-"), "Y": ("C3", "--")}


def _time_axes(ax, res, name, sel, dynamic: bool):
    t = res.t
    for d in ("Z", "Y"):
        F = res.bearing_force(name, d)
        c, ls = _STYLE[d]
        y = F[sel] - F.mean() if dynamic else F[sel]
        lab = f"{d} − mean ({F.mean():.0f} N)" if dynamic else d
        ax.plot((t[sel] - t[0]) * 1e3, y, ls, color=c, lw=0.8, label=lab)
    ax.set_ylabel("dynamic force [N]" if dynamic else "force [N]")
    ax.grid(alpha=0.25)
    legend_outside(ax)


def bearing_figure(res, name: str, fmax_Hz: float | None = None, t_span_s: float = 0.02):
    """Time response (Z, Y) and line spectra of one bearing force (paper Figs 5–6).

    The time plot names the part of the window it shows; when the mean dwarfs the dynamic part (the
    encased planets) the dynamic part gets an axis of its own.  Spectra: the lines as stems on
    log-log axes, characteristic frequencies marked (coinciding ones share a label)."""
    freqs = res.frequencies_Hz
    fmax = fmax_Hz or 1.2 * max(freqs.get("f1", 1.0), 1.0) * 1.5
    F = res.bearing[name]
    split = mean_dwarfs(F)
    n_time = 2 if split else 1
    fig, axs = plt.subplots(n_time + 2, 1, figsize=(8.2, 3.0 * (n_time + 2)), constrained_layout=True)
    sel = res.t <= res.t[0] + t_span_s
    _time_axes(axs[0], res, name, sel, dynamic=False)
    if split:
        _time_axes(axs[1], res, name, sel, dynamic=True)
    axs[n_time - 1].set_xlabel("time from the window's start [ms]")
    axs[0].set_title(f"bearing {name} ({res.solver}): {window_note(res.t, t_span_s)}", fontsize=9)
    for ax, d in zip(axs[n_time:], ("Z", "Y")):
        f, a = res.spectrum(name, d)
        df = f[1] - f[0] if len(f) > 1 else 1.0
        stem_spectrum(ax, f, a, max(df, 0.5), fmax, colour=_STYLE[d][0])
        ax.set_xlabel("frequency [Hz] (log)")
        ax.set_ylabel(f"amplitude {d} [N] (log)")
        mark_frequencies(ax, freqs, _MARKS, max(df, 0.5), fmax)
    return fig


def lsc_figure(res, stage: str):
    """b_i(k) per mesh period for every planet, external and internal (paper Figs 7–8)."""
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6), constrained_layout=True, sharey=True)
    for ax, kind in zip(axs, ("external", "internal")):
        b = res.lsc_periods.get((stage, kind))
        if b is None:
            continue
        for i, (row, c) in enumerate(zip(b, colours(len(b))), 1):
            ax.plot(np.arange(1, len(row) + 1), row, lw=0.7, color=c, label=f"planet {i}")
        ax.set_title(f"{stage} stage, {kind} meshes", fontsize=10)
        ax.set_xlabel("mesh period k")
        ax.grid(alpha=0.3)
    axs[0].set_ylabel("LSC b_i(k) [-]")
    legend_outside(axs[1])
    return fig


def standard_figures(res, out_dir) -> list[Path]:
    out = Path(out_dir)
    paths = []
    names = [n for n in ("output", "input", "planet_enc_1") if n in res.bearing] or list(res.bearing)[:2]
    for name in names:
        fig = bearing_figure(res, name)
        p = out / f"bearing_{name}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    for st in sorted({k[0] for k in res.lsc_periods}):
        fig = lsc_figure(res, st)
        p = out / f"lsc_{st}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths
