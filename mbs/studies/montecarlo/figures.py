"""Histograms of the Monte-Carlo outputs and the convergence of their 95 % quantiles."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np



def _hist(ax, x, title, unit, q):
    ax.hist(x, bins=min(80, max(10, int(np.sqrt(len(x))))), color="0.6", edgecolor="0.4", lw=0.3)
    for p, ls in (("50", ":"), ("95", "--"), ("99", "-")):
        ax.axvline(q[p]["value"], color="C3", ls=ls, lw=1.0, label=f"{p} % {q[p]['value']:.5g}")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel(unit, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=6)


def _grid(items, s, path: Path, suptitle: str) -> Path:
    n = len(items)
    cols = min(4, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.6 * rows), constrained_layout=True, squeeze=False)
    for ax, (name, (x, unit)) in zip(axes.ravel(), items):
        _hist(ax, x, name, "[N]" if unit == "N" else "[-]", s["outputs"][name]["quantiles"])
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.suptitle(suptitle, fontsize=10)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_figures(res, s: dict, sr: dict, out: Path) -> list[Path]:
    """Histograms of the series ``sr`` (:func:`mbs.studies.montecarlo.report.series`) and the convergence plot."""
    files = []
    groups = (("hist_lsc_B.png", "B.", "load sharing coefficient B per stage (Eq. 30)"),
              ("hist_lsc_planets.png", "lsc.", "per-planet LSC (Eq. 28-30)"),
              ("hist_peak.png", "peak.", "largest resultant force over the window [N]"),
              ("hist_rms_dynamic.png", "rms_dynamic.", "dynamic RMS resultant (Eq. 31, mean removed) [N]"))
    for fname, prefix, title in groups:
        items = [(k, v) for k, v in sr.items() if k.startswith(prefix)]
        if items:
            files.append(_grid(items, s, out / fname, f"{title}: {res.n} samples"))
    conv = s["convergence_95"]
    if conv:
        fig, axes = plt.subplots(1, len(conv), figsize=(3.6 * len(conv), 3.0), constrained_layout=True, squeeze=False)
        for ax, (k, c) in zip(axes[0], conv.items()):
            n = np.array(c["n"])
            lo = np.array([np.nan if v is None else v for v in c["ci_low"]])
            hi = np.array([np.nan if v is None else v for v in c["ci_high"]])
            ax.fill_between(n, lo, hi, color="C0", alpha=0.25, lw=0, label="95 % CI")
            ax.semilogx(n, c["value"], "o-", ms=3, color="C0", label="95 % quantile")
            ax.set_xlabel("samples N")
            ax.set_title(k, fontsize=9)
            ax.tick_params(labelsize=7)
            ax.legend(fontsize=7)
        fig.suptitle("convergence of the 95 % quantile", fontsize=10)
        fig.savefig(out / "convergence_q95.png", dpi=100)
        plt.close(fig)
        files.append(out / "convergence_q95.png")
    return files
