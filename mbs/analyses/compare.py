"""Transient against the steady states of one config: compare.json, compare.md and overlay plots.

References: ``exact`` (the periodic steady state, :func:`mbs.solvers.exact.run_periodic`: keeps
ΔK·ΔX, so a settled transient must agree with it) and ``fourier`` (the paper's method, Eq. 27, which
drops ΔK·ΔX).  Every solution goes through the one results path (:class:`mbs.post.results.Results`) on
the SAME time grid (the transient's recording window; the steady states are evaluated there), so
bearing forces, LSC and spectra are computed identically and the spectral bins coincide.

``rel_diff = (transient − reference) / |reference|`` everywhere.  Each reference's block carries a
verdict: the largest |rel_diff| over the bearings' RMS resultant and the stages' LSC B, against
:data:`TOLERANCE`.
"""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..post.metrics import DIRECTIONS
from ..post.results import Results
from .. import api
from .compare_plots import overlay_figures
from ..solvers.exact import run_periodic
from ..solvers.fourier import run_fourier
from ..solvers.transient import options_from_config, run_transient

REFERENCES = ("exact", "fourier")
TOLERANCE = 0.01          # transient vs a steady state on RMS and LSC: "agree" within 1 %
LABEL = {"exact": "exact", "fourier": "paper Fourier"}
WHY = {"exact": "the transient has not settled or its step is too coarse",
       "fourier": "the paper's approximation drops ΔK·ΔX"}


def _rel(a: float, b: float) -> float:
    return float((a - b) / abs(b)) if b != 0 else (0.0 if a == 0 else float("inf"))


def _pair(a: float, b: float, ref: str) -> dict:
    return {"transient": float(a), ref: float(b), "rel_diff": _rel(a, b)}


def _spectral_lines(tr: Results, ref: Results, name: str, n_lines: int) -> dict:
    out = {}
    for d in DIRECTIONS:
        f, at = tr.spectrum(name, d)
        _, af = ref.spectrum(name, d)
        lines = []
        # with the paper's Eq. 5 law the carrier-journal lines of a steady state sit at carrier-frame
        # frequencies, physically at f ± fH: the largest transient line within fH of f is given too
        fH = tr.response.system.frequencies_Hz.get("fH", 0.0)
        df = f[1] - f[0] if len(f) > 1 else 0.0
        for ln in ref.leading_lines(name, d, n_lines):
            i = int(np.argmin(np.abs(f - ln["frequency_Hz"])))
            near = np.abs(f - f[i]) <= fH + df
            lines.append({"frequency_Hz": float(f[i]), **_pair(at[i], af[i], ref.response.solver),
                          "transient_within_fH": float(at[near].max())})
        out[d] = lines
    return out


def compare_results(tr: Results, ref: Results, n_lines: int = 5) -> dict:
    """One reference's block: bearings, LSC, spectral lines (pairs keyed by the reference's solver name)
    and the verdict."""
    name_ref = ref.response.solver
    out = {"bearings": {}, "lsc": {}, "spectral_lines": {}, "time_window_s": [float(tr.t[0]), float(tr.t[-1])]}
    for name in tr.bearing:
        Ft, Fr = tr.bearing[name], ref.bearing[name]
        row = {"rms_resultant_N": _pair(tr.rms_resultant(name), ref.rms_resultant(name), name_ref)}
        for k, d in enumerate(DIRECTIONS):
            row[f"{d}_min_N"] = _pair(Ft[k].min(), Fr[k].min(), name_ref)
            row[f"{d}_max_N"] = _pair(Ft[k].max(), Fr[k].max(), name_ref)
        out["bearings"][name] = row
    for st in sorted({k[0] for k in ref.lsc_periods}):
        a, b = tr.lsc(st), ref.lsc(st)
        row = {"B": _pair(a["B"], b["B"], name_ref)}
        for kind in ("external", "internal"):
            if f"{kind}_range" in b:
                row[f"{kind}_min"] = _pair(a[f"{kind}_range"][0], b[f"{kind}_range"][0], name_ref)
                row[f"{kind}_max"] = _pair(a[f"{kind}_range"][1], b[f"{kind}_range"][1], name_ref)
        out["lsc"][st] = row
    for name in tr.bearing:
        out["spectral_lines"][name] = _spectral_lines(tr, ref, name, n_lines)
    out["verdict"] = verdict(out, name_ref)
    return out


def verdict(block: dict, ref: str, tolerance: float = TOLERANCE) -> dict:
    """The largest |rel_diff| on the bearings' RMS resultant and the stages' B, where, and the verdict."""
    rows = [(f"{n} RMS", r["rms_resultant_N"]["rel_diff"]) for n, r in block["bearings"].items()]
    rows += [(f"LSC {st} B", r["B"]["rel_diff"]) for st, r in block["lsc"].items()]
    where, worst = max(rows, key=lambda x: abs(x[1])) if rows else ("-", 0.0)
    agree = abs(worst) <= tolerance
    text = (f"transient vs {LABEL.get(ref, ref)}: max |rel| on RMS and LSC {100 * abs(worst):.2f} % ({where}) — "
            + (f"agree (tolerance {100 * tolerance:g} %)" if agree else
               f"differ beyond {100 * tolerance:g} %: {WHY.get(ref, 'a different model')}"))
    return {"max_abs_rel_diff": float(abs(worst)), "at": where, "tolerance": tolerance, "agree": bool(agree),
            "text": text}


def markdown_table(cmp: dict, meta: dict | None = None) -> str:
    L = ["# Transient (Exudyn, inertial frame) vs the steady states", ""]
    if meta:
        L += [f"- {k}: {v}" for k, v in meta.items()] + [""]
    for ref, blk in cmp.items():
        lab = LABEL.get(ref, ref)
        L += [f"## vs {lab}", "", f"**{blk['verdict']['text']}**", "",
              "### Bearing forces [N]", "", f"| bearing | quantity | transient | {lab} | rel. diff |", "|---|---|---:|---:|---:|"]
        for name, row in blk["bearings"].items():
            for q, v in row.items():
                L.append(f"| {name} | {q} | {v['transient']:.1f} | {v[ref]:.1f} | {100 * v['rel_diff']:+.2f} % |")
        L += ["", "### Load sharing (Eq. 28–30)", "", f"| stage | quantity | transient | {lab} | rel. diff |",
              "|---|---|---:|---:|---:|"]
        for st, row in blk["lsc"].items():
            for q, v in row.items():
                L.append(f"| {st} | {q} | {v['transient']:.4f} | {v[ref]:.4f} | {100 * v['rel_diff']:+.2f} % |")
        L += ["", f"### Leading spectral lines ({lab}'s, amplitude [N])", "",
              f"| bearing | dir | f [Hz] | transient | {lab} | rel. diff | transient within ±fH |",
              "|---|---|---:|---:|---:|---:|---:|"]
        for name, dd in blk["spectral_lines"].items():
            for d, lines in dd.items():
                for ln in lines:
                    L.append(f"| {name} | {d} | {ln['frequency_Hz']:.2f} | {ln['transient']:.2f} | {ln[ref]:.2f} | "
                             f"{100 * ln['rel_diff']:+.1f} % | {ln.get('transient_within_fH', float('nan')):.2f} |")
        L.append("")
    return "\n".join(L)


def run_compare(cfg, system=None, options=None, progress=None, against=REFERENCES, status=None):
    """(transient Results, {reference: Results}, {reference: block}) for one config.

    ``status(message)`` -> context manager around the steady-state solves (progress display)."""
    from contextlib import nullcontext

    status = status or (lambda msg: nullcontext())
    system = system or api.build_system(cfg)
    opts = options or options_from_config(cfg)
    exact = None
    if "exact" in against or opts.initial == "exact":
        with status("exact periodic steady state"):
            exact = run_periodic(system)
        if opts.initial == "exact" and opts.initial_lines is None:
            opts = replace(opts, initial_lines=exact.lines)      # one exact solve serves both
    resp = run_transient(system, opts, progress=progress)
    tr = Results.from_response(resp, cfg.as_dict())
    refs = {}
    for ref in against:
        if ref == "exact":
            refs[ref] = Results.from_response(replace(exact, t=resp.t, _phasors=None), cfg.as_dict())
        else:
            with status("Fourier steady state (paper Eq. 27)"):
                refs[ref] = Results.from_response(run_fourier(system, t=resp.t), cfg.as_dict())
    return tr, refs, {ref: compare_results(tr, res) for ref, res in refs.items()}


def write_compare(tr: Results, refs: dict, cmp: dict, out_dir, figures: bool = True) -> Path:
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
        overlay_figures(tr, refs, out)
    return out
