"""Overlay figures of ``gearbox compare``: the transient against each steady state it is compared with."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..post.plot_style import colours, legend_outside, mark_frequencies, mean_dwarfs, stem_spectrum, window_note
from ..post.metrics import DIRECTIONS

_MARKS = ("f1", "f2", "fH", "fp", "fr1", "fs2", "fm", "fr2")
_LS = {"transient": "-", "exact": "--", "fourier": ":"}
_LABEL = {"transient": "transient", "exact": "exact", "fourier": "paper Fourier"}


def _bearing_overlay(tr, refs: dict, name: str, t_span_s: float):
    import matplotlib.pyplot as plt
    runs = {"transient": tr, **refs}
    F = tr.bearing[name]
    dynamic = mean_dwarfs(F)
    fig, axs = plt.subplots(3, 1, figsize=(8.4, 9), constrained_layout=True)
    t = tr.t
    sel = t <= t[0] + t_span_s
    cols = dict(zip(DIRECTIONS, ("C0", "C3")))
    for k, d in enumerate(DIRECTIONS):
        for key, res in runs.items():
            y = res.bearing[name][k]
            y = y - y.mean() if dynamic else y
            axs[0].plot((t[sel] - t[0]) * 1e3, y[sel], _LS.get(key, "-."), color=cols[d], lw=0.9,
                        label=f"{d} {_LABEL.get(key, key)}")
    axs[0].set_xlabel("time from the window's start [ms]")
    axs[0].set_ylabel("dynamic force (mean removed) [N]" if dynamic else "force [N]")
    axs[0].set_title(f"bearing {name}: transient vs {', '.join(_LABEL.get(r, r) for r in refs)}\n"
                     f"{window_note(t, t_span_s)}", fontsize=9)
    axs[0].grid(alpha=0.25)
    legend_outside(axs[0])
    freqs = tr.response.system.frequencies_Hz
    fmax = 1.5 * max(freqs.get("f1", 1.0), 1.0) * 1.2
    shift = dict(zip(runs, (1.0, 1.02, 0.98, 1.04)))      # stems of the runs side by side, not on top
    for ax, d in zip(axs[1:], DIRECTIONS):
        fmin = 0.5
        for (key, res), c in zip(runs.items(), colours(len(runs))):
            f, a = res.spectrum(name, d)
            fmin = max(f[1] - f[0] if len(f) > 1 else 0.5, 0.5)
            stem_spectrum(ax, f, a, fmin, fmax, label=_LABEL.get(key, key), colour=c,
                          marker={"transient": "o", "exact": "s", "fourier": "^"}.get(key, "d"), offset=shift[key])
        mark_frequencies(ax, freqs, _MARKS, fmin, fmax)
        ax.set_xlabel("frequency [Hz] (log)")
        ax.set_ylabel(f"amplitude {d} [N] (log)")
        legend_outside(ax)
    return fig


def _lsc_overlay(tr, refs: dict, stage: str):
    import matplotlib.pyplot as plt
    runs = {"transient": tr, **refs}
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True, sharey=True)
    for ax, kind in zip(axs, ("external", "internal")):
        n = max((len(r.lsc_periods.get((stage, kind), [])) for r in runs.values()), default=0)
        cs = colours(n)
        for key, res in runs.items():
            b = res.lsc_periods.get((stage, kind))
            if b is None:
                continue
            for i, row in enumerate(b, 1):
                ax.plot(np.arange(1, len(row) + 1), row, _LS.get(key, "-."), lw=0.7, color=cs[i - 1],
                        label=f"p{i} {_LABEL.get(key, key)}")
        ax.set_title(f"{stage}, {kind} meshes", fontsize=10)
        ax.set_xlabel("mesh period k")
        ax.grid(alpha=0.25)
    axs[0].set_ylabel("b_i(k)")
    legend_outside(axs[1], ncol=len(runs), fontsize=6)
    return fig


def overlay_figures(tr, refs: dict, out_dir, names=None, t_span_s: float = 0.01) -> list[Path]:
    """``compare_bearing_<name>.png`` (time and line spectra) and ``compare_lsc_<stage>.png``."""
    import matplotlib.pyplot as plt
    out = Path(out_dir)
    paths = []
    names = names or [n for n in ("output", "input", "planet_diff_1", "planet_enc_1") if n in tr.bearing]
    for name in names:
        fig = _bearing_overlay(tr, refs, name, t_span_s)
        p = out / f"compare_bearing_{name}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    first = next(iter(refs.values()), tr)
    for st in sorted({k[0] for k in first.lsc_periods}):
        fig = _lsc_overlay(tr, refs, st)
        p = out / f"compare_lsc_{st}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths
