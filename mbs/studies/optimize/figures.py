"""Pareto plot (objective pairs) and history plot (best feasible per generation) of a design study."""
from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

LABELS = {"foundation": "foundation force, dynamic RMS [N]", "bearing": "largest bearing dynamic RMS [N]",
          "mass": "isolator mass [kg]"}


def _xy(scores, a, b):
    pts = np.array([[s["objectives"][a], s["objectives"][b]] for s in scores]).reshape(-1, 2)
    return pts[np.all(np.isfinite(pts), axis=1)]


def pareto_plot(result, chosen, path: Path) -> Path:
    st = result.study
    pairs = list(itertools.combinations(st.objectives, 2)) or [(st.objectives[0], st.objectives[0])]
    fig, axes = plt.subplots(1, len(pairs), figsize=(5.2 * len(pairs), 4.4), constrained_layout=True, squeeze=False)
    feas = [s for s in result.designs if s["feasible"]]
    infeas = [s for s in result.designs if not s["feasible"] and s["status"] == "done"]
    for ax, (a, b) in zip(axes[0], pairs):
        for group, kw in ((infeas, dict(marker="x", color="0.65", s=14, label="infeasible")),
                          (feas, dict(marker="o", color="C0", s=14, label="feasible")),
                          (result.front, dict(marker="o", facecolor="none", edgecolor="C3", s=46, lw=1.2,
                                              label="Pareto set"))):
            p = _xy(group, a, b)
            if len(p):
                ax.scatter(p[:, 0], p[:, 1], **kw)
        ref = _xy([s for _, s in result.references], a, b)
        if len(ref):
            ax.scatter(ref[:, 0], ref[:, 1], marker="^", color="k", s=22, label="paper sweeps (reference)")
        for name, s in chosen:
            ax.annotate(name, (s["objectives"][a], s["objectives"][b]), fontsize=7, xytext=(4, 4),
                        textcoords="offset points")
        ax.set_xlabel(LABELS[a])
        ax.set_ylabel(LABELS[b])
        if a == "foundation":
            from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter
            ax.set_xscale("log")
            ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{st.title or 'isolator design'}: {len(result.designs)} designs, {len(result.front)} on the front",
                 fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def history_plot(result, path: Path) -> Path:
    st = result.study
    gens = [h["generation"] for h in result.history]
    fig, axes = plt.subplots(1, len(st.objectives) + 1, figsize=(4.0 * (len(st.objectives) + 1), 3.4),
                             constrained_layout=True, squeeze=False)
    for ax, k in zip(axes[0], st.objectives):
        best = [h["best_feasible"].get(k, np.nan) for h in result.history]
        gen_vals = [[s["objectives"][k] for s in h["scores"] if s["feasible"]] for h in result.history]
        for g, vals in zip(gens, gen_vals):
            ax.scatter([g] * len(vals), vals, s=8, color="0.6")
        ax.plot(gens, best, "o-", color="C3", label="best feasible so far")
        refs = [s["objectives"][k] for _, s in result.references if s["feasible"] and np.isfinite(s["objectives"][k])]
        if refs:
            ax.axhline(min(refs), color="k", ls="--", lw=0.9, label="best feasible reference")
        ax.set_xlabel("generation")
        ax.set_ylabel(LABELS[k], fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    ax = axes[0][-1]
    ax.bar(gens, [sum(s["feasible"] for s in h["scores"]) for h in result.history], color="C0", label="feasible")
    ax.bar(gens, [h["computed"] for h in result.history], color="none", edgecolor="k", label="computed (not from store)")
    ax.set_xlabel("generation")
    ax.set_ylabel("designs")
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
