"""Transient vs Fourier on one config: compare.json, compare.md and overlay plots.

Both solutions go through the one results path (:class:`mbs.results.Results`) on the SAME time
grid (the transient's recording window; the Fourier solution is evaluated there), so bearing
forces, LSC and spectra are computed identically and the spectral bins coincide.

``rel_diff = (transient − fourier) / |fourier|`` everywhere.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .results import DIRECTIONS, Results


def _rel(a: float, b: float) -> float:
    return float((a - b) / abs(b)) if b != 0 else (0.0 if a == 0 else float("inf"))


def _pair(a: float, b: float) -> dict:
    return {"transient": float(a), "fourier": float(b), "rel_diff": _rel(a, b)}


def compare_results(tr: Results, fo: Results, n_lines: int = 5) -> dict:
    """The comparison table as a dict (see module docstring)."""
    out = {"bearings": {}, "lsc": {}, "spectral_lines": {}, "time_window_s": [float(tr.t[0]), float(tr.t[-1])]}
    for name in tr.bearing:
        Ft, Ff = tr.bearing[name], fo.bearing[name]
        row = {"rms_resultant_N": _pair(tr.rms_resultant(name), fo.rms_resultant(name))}
        for k, d in enumerate(DIRECTIONS):
            row[f"{d}_min_N"] = _pair(Ft[k].min(), Ff[k].min())
            row[f"{d}_max_N"] = _pair(Ft[k].max(), Ff[k].max())
        out["bearings"][name] = row
    for st in sorted({k[0] for k in fo.lsc_periods}):
        a, b = tr.lsc(st), fo.lsc(st)
        row = {"B": _pair(a["B"], b["B"])}
        for kind in ("external", "internal"):
            if f"{kind}_range" in b:
                row[f"{kind}_min"] = _pair(a[f"{kind}_range"][0], b[f"{kind}_range"][0])
                row[f"{kind}_max"] = _pair(a[f"{kind}_range"][1], b[f"{kind}_range"][1])
        out["lsc"][st] = row
    for name in tr.bearing:
        out["spectral_lines"][name] = {}
        for d in DIRECTIONS:
            f, at = tr.spectrum(name, d)
            _, af = fo.spectrum(name, d)
            lines = []
            # with the paper's Eq. 5 law the carrier-journal lines of the Fourier solution sit at carrier-frame
            # frequencies, physically at f ± fH: the largest transient line within fH of f is given too
            fH = tr.response.system.frequencies_Hz.get("fH", 0.0)
            df = f[1] - f[0] if len(f) > 1 else 0.0
            for ln in fo.leading_lines(name, d, n_lines):
                i = int(np.argmin(np.abs(f - ln["frequency_Hz"])))
                near = np.abs(f - f[i]) <= fH + df
                lines.append({"frequency_Hz": float(f[i]), **_pair(at[i], af[i]),
                              "transient_within_fH": float(at[near].max())})
            out["spectral_lines"][name][d] = lines
    return out


def markdown_table(cmp: dict, meta: dict | None = None) -> str:
    L = ["# Transient (Exudyn, inertial frame) vs Fourier (paper Eq. 27)", ""]
    if meta:
        L += [f"- {k}: {v}" for k, v in meta.items()] + [""]
    L += ["## Bearing forces [N]", "", "| bearing | quantity | transient | Fourier | rel. diff |", "|---|---|---:|---:|---:|"]
    for name, row in cmp["bearings"].items():
        for q, v in row.items():
            L.append(f"| {name} | {q} | {v['transient']:.1f} | {v['fourier']:.1f} | {100 * v['rel_diff']:+.2f} % |")
    L += ["", "## Load sharing (Eq. 28–30)", "", "| stage | quantity | transient | Fourier | rel. diff |", "|---|---|---:|---:|---:|"]
    for st, row in cmp["lsc"].items():
        for q, v in row.items():
            L.append(f"| {st} | {q} | {v['transient']:.4f} | {v['fourier']:.4f} | {100 * v['rel_diff']:+.2f} % |")
    L += ["", "## Leading spectral lines (Fourier's, amplitude [N])", "",
          "| bearing | dir | f [Hz] | transient | Fourier | rel. diff | transient within ±fH |",
          "|---|---|---:|---:|---:|---:|---:|"]
    for name, dd in cmp["spectral_lines"].items():
        for d, lines in dd.items():
            for ln in lines:
                L.append(f"| {name} | {d} | {ln['frequency_Hz']:.2f} | {ln['transient']:.2f} | {ln['fourier']:.2f} | "
                         f"{100 * ln['rel_diff']:+.1f} % | {ln.get('transient_within_fH', float('nan')):.2f} |")
    return "\n".join(L) + "\n"


def overlay_figures(tr: Results, fo: Results, out_dir, names=None, t_span_s: float = 0.01) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(out_dir)
    paths = []
    names = names or [n for n in ("output", "input", "planet_diff_1", "planet_enc_1") if n in tr.bearing]
    for name in names:
        fig, axs = plt.subplots(3, 1, figsize=(7.5, 8), constrained_layout=True)
        t = tr.t
        sel = t <= t[0] + t_span_s
        for k, d in enumerate(DIRECTIONS):
            axs[0].plot((t[sel] - t[0]) * 1e3, tr.bearing[name][k][sel], lw=0.9, label=f"{d} transient")
            axs[0].plot((t[sel] - t[0]) * 1e3, fo.bearing[name][k][sel], "--", lw=0.9, label=f"{d} Fourier")
        axs[0].set_xlabel("time in window [ms]")
        axs[0].set_ylabel("force [N]")
        axs[0].legend(fontsize=7, ncol=2)
        axs[0].set_title(f"bearing {name}: transient vs Fourier")
        fmax = 1.5 * max(tr.response.system.frequencies_Hz.get("f1", 1.0), 1.0) * 1.2
        for ax, d in zip(axs[1:], DIRECTIONS):
            for res, lab, ls in ((tr, "transient", "-"), (fo, "Fourier", "--")):
                f, a = res.spectrum(name, d)
                m = f <= fmax
                ax.semilogy(f[m], np.maximum(a[m], 1e-3), ls, lw=0.7, label=lab)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel(f"amplitude {d} [N]")
            ax.legend(fontsize=7)
        p = out / f"compare_bearing_{name}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    for st in sorted({k[0] for k in fo.lsc_periods}):
        fig, axs = plt.subplots(1, 2, figsize=(9, 3.5), constrained_layout=True, sharey=True)
        for ax, kind in zip(axs, ("external", "internal")):
            for res, ls in ((tr, "-"), (fo, "--")):
                b = res.lsc_periods.get((st, kind))
                if b is None:
                    continue
                for i, row in enumerate(b, 1):
                    ax.plot(np.arange(1, len(row) + 1), row, ls, lw=0.7,
                            label=f"p{i} {'transient' if res is tr else 'Fourier'}")
            ax.set_title(f"{st}, {kind}")
            ax.set_xlabel("mesh period k")
        axs[0].set_ylabel("b_i(k)")
        axs[1].legend(fontsize=6, ncol=2)
        p = out / f"compare_lsc_{st}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def run_compare(cfg, system=None, options=None, progress=None):
    """(transient Results, Fourier Results, comparison dict) for one config."""
    from . import api
    from .solvers.fourier import run_fourier
    from .solvers.transient import options_from_config, run_transient, transient_results
    system = system or api.build_system(cfg)
    opts = options or options_from_config(cfg)
    resp = run_transient(system, opts, progress=progress)
    tr = transient_results(resp, cfg.as_dict())
    fo = Results.from_response(run_fourier(system, t=resp.t), cfg.as_dict())
    return tr, fo, compare_results(tr, fo)


def write_compare(tr: Results, fo: Results, cmp: dict, out_dir, figures: bool = True) -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    m = tr.response.meta
    meta = {k: m[k] for k in ("integrator", "coupling", "step_s", "us_per_step", "steps", "t_record_start_s",
                              "settled", "initial", "bearing_law") if k in m}
    hist = [h for h in m.get("settle_history", []) if "max_rel_change" in h]
    if hist:
        meta["last_chunk_rel_change"] = hist[-1]["max_rel_change"]
    doc = {"meta": meta, **cmp}
    (out / "compare.json").write_text(json.dumps(doc, indent=1))
    (out / "compare.md").write_text(markdown_table(cmp, meta))
    if figures:
        overlay_figures(tr, fo, out)
    return out
