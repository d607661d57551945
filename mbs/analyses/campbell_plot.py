"""The Campbell figure: natural frequencies against input speed with the excitation orders."""
from __future__ import annotations

import numpy as np

from ..post.plot_style import colours, legend_outside

MESH_ORDERS = ("f1", "2f1", "f2", "2f2", "3f2")


def _modes(ax, res, fmin: float, fmax: float, light: float):
    F, Z = res.frequencies_Hz, res.damping_ratios
    for k in range(F.shape[1]):
        f = F[:, k]
        if f.max() < fmin or f.min() > fmax:
            continue
        damped = np.median(Z[:, k]) >= light
        ax.plot(res.speeds_rpm, f, "-", color="0.82" if damped else "0.25", lw=0.5 if damped else 0.9, zorder=1)


def _same_lines(res, names) -> list[list[str]]:
    """Orders grouped when their lines coincide (fH = fr2: the output carrier turns with the encased ring)."""
    groups: list[list[str]] = []
    for n in names:
        for g in groups:
            if np.allclose(res.excitations_Hz[g[0]], res.excitations_Hz[n], rtol=1e-6):
                g.append(n)
                break
        else:
            groups.append([n])
    return groups


def _orders(ax, res, names, fmax: float, cmap: dict, light: float):
    for group in _same_lines(res, names):
        name = group[0]
        f = res.excitations_Hz[name]
        if f.min() > fmax:
            continue
        hits = [c for c in res.crossings if c["order"] == name and c["frequency_Hz"] <= fmax
                and c.get("damping_ratio", 0.0) < light]
        ax.plot(res.speeds_rpm, f, "--", lw=1.2, color=cmap[name], zorder=2,
                label=f"{' = '.join(group)} ({len(hits)} crossing{'s' if len(hits) != 1 else ''})")
        if hits:
            ax.plot([c["speed_rpm"] for c in hits], [c["frequency_Hz"] for c in hits], "o", ms=5, mfc="none",
                    mec=cmap[name], mew=1.2, zorder=3)


def campbell_figure(res, light_damping: float, fmax_Hz: float | None = None, ax=None):
    """Left: mesh orders (linear, up to 1.2·f1); right: rotation orders (log, 1 Hz to 1.5× the fastest);
    modes damped more than ``light_damping`` [-] faint.  ``ax``: draw only the left panel into it."""
    import matplotlib.pyplot as plt
    names = list(res.excitations_Hz)
    cmap = dict(zip(names, colours(len(names))))
    mesh = [n for n in names if n in MESH_ORDERS]
    rot = [n for n in names if n not in MESH_ORDERS]
    fmax = fmax_Hz or 1.2 * float(np.max(res.excitations_Hz["f1"]))
    if ax is None:
        fig, axs = plt.subplots(1, 2, figsize=(13, 5.5), constrained_layout=True,
                                gridspec_kw={"width_ratios": [1.25, 1]})
    else:
        axs = [ax]
    _modes(axs[0], res, 0.0, fmax, light_damping)
    _orders(axs[0], res, mesh, fmax, cmap, light_damping)
    axs[0].set_ylim(0, fmax)
    axs[0].set_title("mesh orders", fontsize=10)
    if len(axs) > 1 and rot:
        rmax = 1.5 * max(float(np.max(res.excitations_Hz[n])) for n in rot)
        _modes(axs[1], res, 0.5, rmax, light_damping)
        _orders(axs[1], res, rot, rmax, cmap, light_damping)
        axs[1].set_yscale("log")
        axs[1].set_ylim(max(0.05, 0.5 * min(float(np.min(res.excitations_Hz[n])) for n in rot)), rmax)
        axs[1].set_title("rotation orders (log)", fontsize=10)
    for a in axs:
        a.set_xlabel("input speed [r/min]")
        a.set_ylabel("frequency [Hz]")
        a.grid(alpha=0.25, which="both")
        legend_outside(a)
    axs[0].figure.suptitle(f"Campbell diagram: natural frequencies (dark: ζ < {light_damping:g}, faint: more damped), "
                           f"orders dashed, o: crossings with lightly damped modes", fontsize=10)
    return axs[0]
