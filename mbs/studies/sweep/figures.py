"""Sweep figures in the style of the paper's Figs 9–14, from the combined Dataset.

For every swept numeric dimension: RMS resultant bearing force of the input and output
shafts (Figs 9, 12), of each encased-stage planet bearing (Figs 10, 13) and the stage load
sharing coefficients Bp (differential) and Bm (encased) (Figs 11, 14) against it.  Isolator
stiffness is drawn in N/µm on a log axis (any field swept with ``scale = "log"`` gets one).
Other swept dimensions give one curve per value (up to 8).
"""
from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ...post.metrics import FORCE_METRICS, STAGE_METRICS, STAGES
from ...post.plot_style import legend_outside

_DISPLAY = {"stiffness": (1e-6, "N/µm"), "damping": (1e-3, "N·s/mm"), "length": (1e6, "µm"),
            "angular_velocity": (60 / (2 * np.pi), "r/min"), "torque": (1.0, "N·m")}
_UNITS_KIND = {"N/m": "stiffness", "N*s/m": "damping", "m": "length", "rad/s": "angular_velocity", "N*m": "torque"}
_SHORT = {"case.n_isolators": "number of vibration isolators", "case.isolator_stiffness": "isolator stiffness"}


def _axis(ds, dim: str):
    field = dim if dim in ds.coords else None
    x = np.asarray(ds[dim].values if field else np.arange(ds.sizes[dim]), dtype=float)
    units = ds[dim].attrs.get("units", "") if field else ""
    scale, label = ds[dim].attrs.get("scale", "list") if field else "list", _SHORT.get(dim, dim)
    f, u = _DISPLAY.get(_UNITS_KIND.get(units, ""), (1.0, units))
    log = scale == "log" or dim == "case.isolator_stiffness"
    return x * f, f"{label} [{u}]" if u else label, log


def _numeric_dims(ds):
    out = []
    for d in ds["status"].dims:
        if d in ds.coords and np.issubdtype(ds[d].dtype, np.number) and ds.sizes[d] > 1:
            out.append(d)
    return out


def _curves(da, dim):
    """(label, 1-D array along dim) for each combination of the other dims (≤ 8)."""
    others = [d for d in da.dims if d != dim]
    if not others:
        yield "", da.values
        return
    for combo in itertools.islice(itertools.product(*[range(da.sizes[d]) for d in others]), 8):
        sel = dict(zip(others, combo))
        lab = ", ".join(f"{d.split('.')[-1]}={da[d].values[i]:.4g}" if d in da.coords and np.issubdtype(da[d].dtype, np.number)
                        else f"{d}={i}" for d, i in sel.items())
        yield lab, da.isel(sel).values


def _plot(ax, ds, var, dim, x, log, **sel):
    da = ds[var].sel(**sel)
    for lab, y in _curves(da, dim):
        ax.plot(x, y, "o-", ms=3.5, lw=1.1, label=lab or None)
    if log:
        ax.set_xscale("log")
    elif dim in ds.coords and ds[dim].dtype.kind in "iu":     # isolator count: integer ticks
        from matplotlib.ticker import MaxNLocator
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(alpha=0.3, which="both")


def sweep_figures(ds, out_dir) -> list[Path]:
    """The figures of every metric of :mod:`mbs.post.metrics` against every swept numeric dimension (a bar
    chart of the cases when no dimension is numeric) -> the PNG paths in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for dim in _numeric_dims(ds):
        axis = _axis(ds, dim)
        tag = dim.split(".")[-1]
        multi = len(ds["status"].dims) > 1
        for m in FORCE_METRICS:
            if m.name in ds and np.isfinite(ds[m.name].values).any():
                paths += _force_figures(ds, m, dim, axis, tag, multi, out)
        for m in STAGE_METRICS:
            paths.append(_stage_figure(ds, m, dim, axis, multi, out / f"{m.figure}_vs_{tag}.png"))
    if not _numeric_dims(ds) and ds["status"].size:  # a table of cases: bars per case
        fig, ax = plt.subplots(figsize=(7, 3.4), constrained_layout=True)
        flat = ds["rms_resultant"].stack(_c=ds["status"].dims) if ds["status"].dims else ds["rms_resultant"]
        for b in [b for b in ("input", "output") if b in list(ds["bearing"].values)]:
            ax.plot(np.arange(flat.sizes["_c"]), flat.sel(bearing=b).values, "o-", label=b)
        ax.set_xlabel("case")
        ax.set_ylabel("RMS resultant force [N]")
        legend_outside(ax)
        paths.append(_save(fig, out / "bearing_shafts_by_case.png"))
    return paths


def _force_figures(ds, m, dim, axis, tag, multi, out) -> list[Path]:
    """Figs 9 / 12 (input and output shafts) and 10 / 13 (encased planets) of force metric ``m``."""
    x, xlabel, log = axis
    bearings = list(ds["bearing"].values)
    shafts = [b for b in ("input", "output") if b in bearings]
    enc = [b for b in bearings if b.startswith("planet_enc_")]
    paths = []
    if shafts:
        fig, axs = plt.subplots(1, len(shafts), figsize=(4.2 * len(shafts), 3.4), constrained_layout=True, squeeze=False)
        for ax, b in zip(axs[0], shafts):
            _plot(ax, ds, m.name, dim, x, log, bearing=b)
            ax.set_title(f"bearing force of {b} shaft")
            ax.set_xlabel(xlabel)
            ax.set_ylabel(m.axis_label)
            if multi:
                legend_outside(ax, fontsize=6)
        paths.append(_save(fig, out / f"bearing_shafts{m.figure_suffix}_vs_{tag}.png"))
    if enc:
        fig, axs = plt.subplots(1, len(enc), figsize=(2.9 * len(enc), 3.2), constrained_layout=True, squeeze=False)
        for ax, b in zip(axs[0], enc):
            _plot(ax, ds, m.name, dim, x, log, bearing=b)
            ax.set_title(f"planet bearing {b.rsplit('_', 1)[-1]} (encased)", fontsize=9)
            ax.set_xlabel(xlabel, fontsize=8)
        axs[0][0].set_ylabel(m.axis_label)
        if multi:
            legend_outside(axs[0][-1], fontsize=6)
        paths.append(_save(fig, out / f"bearing_planets_encased{m.figure_suffix}_vs_{tag}.png"))
    return paths


def _stage_figure(ds, m, dim, axis, multi, path: Path) -> Path:
    """Figs 11 / 14: stage metric ``m`` (the LSC Bp and Bm) of both stages."""
    x, xlabel, log = axis
    fig, axs = plt.subplots(1, len(STAGES), figsize=(8.4, 3.4), constrained_layout=True)
    for ax, st, symbol in zip(axs, STAGES, m.symbols):
        _plot(ax, ds, m.name, dim, x, log, stage=st)
        ax.set_title(f"{st} stage")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(m.axis_label.format(symbol=symbol))
        ax.ticklabel_format(axis="y", useOffset=False)
        if multi:
            legend_outside(ax, fontsize=6)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
