"""Figures of the reproduction: each study's curves with the paper's claimed directions beside them, and
the line decomposition of the shaft and planet forces along the studies."""
from __future__ import annotations

from pathlib import Path

import numpy as np

PAPER_DIRECTIONS = {   # (study, quantity): [(lo, hi, "falls" | "rises" | "levels off")]
    ("count", "shafts"): [(3, 18, "falls")], ("count", "planets"): [(3, 18, "falls")],
    ("count", "B_p"): [(3, 18, "rises")], ("count", "B_m"): [(3, 18, "falls")],
    ("stiffness", "shafts"): [(10, 30, "falls"), (30, 200, "rises"), (200, 800, "levels off")],
    ("stiffness", "planets"): [(10, 200, "falls"), (200, 800, "levels off")],
    ("stiffness", "B_p"): [(10, 800, "rises")], ("stiffness", "B_m"): [(10, 800, "falls")],
}


def _arrows(ax, key, y):
    """The paper's claimed direction per range, drawn as grey segments above the curves."""
    lo_y, hi_y = np.nanmin(y), np.nanmax(y)
    span = hi_y - lo_y or abs(hi_y) * 1e-3 or 1.0
    base = hi_y + 0.08 * span
    for lo, hi, word in PAPER_DIRECTIONS.get(key, []):
        dy = {"falls": -0.06, "rises": 0.06, "levels off": 0.0}[word] * span
        ax.annotate("", xy=(hi, base + dy), xytext=(lo, base - dy),
                    arrowprops=dict(arrowstyle="->", color="0.45", lw=1.4))
        ax.text(np.sqrt(lo * hi) if key[0] == "stiffness" else 0.5 * (lo + hi), base + 0.1 * span,
                f"paper: {word}", ha="center", fontsize=7, color="0.35")


def study_figures(data, solvers, out_dir: Path) -> list[Path]:
    import matplotlib.pyplot as plt
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for kind in ("count", "stiffness"):
        fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
        for s, ls in zip(solvers, ("-", "--")):
            x = data.x(kind, "baseline", s)
            for col, measure in enumerate(("total", "dynamic")):
                ax = axes[0, col]
                for b, c in (("input", "C0"), ("output", "C1")):
                    y = data.force(kind, b, measure, "baseline", s)
                    ax.plot(x, y, ls, color=c, marker=".", label=f"{b} ({s})")
                ax.set_title(f"shaft journals, {measure} RMS (Eq. 31)")
                ax = axes[1, col]
                for j in range(1, 6):
                    y = data.force(kind, f"planet_enc_{j}", measure, "baseline", s)
                    ax.plot(x, y, ls, color=f"C{j + 1}", marker=".", label=f"planet {j} ({s})" if col == 0 else None)
                ax.set_title(f"encased planets, {measure} RMS")
            for row, (st, lab) in enumerate((("differential", "B_p"), ("encased", "B_m"))):
                axes[row, 2].plot(x, data.lsc(kind, st, "baseline", s), ls, marker=".", color="k" if row else "0.4",
                                  label=f"{lab} ({s})")
                axes[row, 2].set_title(f"LSC {lab}")
        for (r, c), key in (((0, 0), "shafts"), ((0, 1), "shafts"), ((1, 0), "planets"), ((1, 1), "planets"),
                            ((0, 2), "B_p"), ((1, 2), "B_m")):
            ax = axes[r, c]
            lines = ax.get_lines()
            y = np.concatenate([ln.get_ydata() for ln in lines]) if lines else np.zeros(1)
            _arrows(ax, (kind, key), y)
            if kind == "stiffness":
                ax.set_xscale("log")
            ax.set_xlabel("isolators" if kind == "count" else "isolator stiffness [N/µm]")
            ax.set_ylabel("[N]" if c < 2 else "[-]")
            ax.grid(alpha=0.3)
            if any(not str(ln.get_label()).startswith("_") for ln in lines):
                ax.legend(fontsize=6, loc="lower left", framealpha=0.7)
        fig.suptitle(f"{kind} study: ours (solid {solvers[0]}" + (f", dashed {solvers[1]}" if len(solvers) > 1 else "")
                     + ") and the paper's claimed directions (grey arrows)")
        p = out_dir / f"reproduction_{kind}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    paths += _decomposition(data, solvers[0], out_dir)
    return paths


def _decomposition(data, solver, out_dir: Path) -> list[Path]:
    import matplotlib.pyplot as plt
    paths = []
    for kind in ("count", "stiffness"):
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
        x = data.x(kind, "baseline", solver)
        for ax, b in zip(axes, ("input", "planet_enc_1")):
            groups = data.by_line(kind, b, "baseline", solver)
            groups.pop("total", None)
            groups.pop("static", None)
            top = sorted(groups, key=lambda g: np.nanmax(groups[g]), reverse=True)[:6]
            for g in top:
                ax.plot(x, groups[g], marker=".", label=g)
            ax.set_title(f"{b}: dynamic RMS by line group ({solver})")
            ax.set_xlabel("isolators" if kind == "count" else "isolator stiffness [N/µm]")
            ax.set_ylabel("RMS contribution [N]")
            if kind == "stiffness":
                ax.set_xscale("log")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
        p = out_dir / f"reproduction_lines_{kind}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths
