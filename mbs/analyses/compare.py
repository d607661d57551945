"""Transient against the steady states of one config: compare.json, compare.md and overlay plots.

References: ``exact`` (the periodic steady state, :func:`mbs.solvers.exact.run_periodic`: keeps
ΔK·ΔX, so a settled transient must agree with it) and ``fourier`` (the paper's method, Eq. 27, which
drops ΔK·ΔX).  Every solution goes through the one results path (:class:`mbs.post.results.Results`) on
the SAME time grid (the transient's recording window; the steady states are evaluated there), so
bearing forces, LSC and spectra are computed identically and the spectral bins coincide.

``rel_diff = (transient − reference) / scale``: for a force, the reference value (a component's extreme:
at least a tenth of that bearing's RMS, so an extreme near zero is not blown up); for load sharing, the
quantity B − 1 (b − 1 for the per-period extremes) of the reference with the floor
:data:`mbs.post.metrics.LSC_FLOOR`.  Each reference's block carries a verdict over the RMS, the Z/Y minima and
maxima and the peak |F| of every bearing and B − 1 of every stage (the per-period extremes of b are
tabulated, not judged) against :data:`TOLERANCE`: ``agree``, ``differ``, or ``not settled`` when the transient did
not reach its steady state (then the rows say nothing yet about the model).
"""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..post.metrics import DIRECTIONS, lsc_rel_diff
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


def _pair(a: float, b: float, ref: str, scale: float | None = None) -> dict:
    """``scale`` [same unit] the difference is measured against (default |b|)."""
    rel = _rel(a, b) if scale is None else float((a - b) / scale)
    return {"transient": float(a), ref: float(b), "rel_diff": rel}


def _lsc_pair(a: float, b: float, ref: str) -> dict:
    return {"transient": float(a), ref: float(b), "rel_diff": lsc_rel_diff(a, b), "relative_to": "b - 1"}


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
        rms = ref.rms_resultant(name)
        row = {"rms_resultant_N": _pair(tr.rms_resultant(name), rms, name_ref),
               "peak_N": _pair(np.hypot(*Ft).max(), np.hypot(*Fr).max(), name_ref)}
        for k, d in enumerate(DIRECTIONS):
            for what, f in (("min", np.min), ("max", np.max)):
                a, b = f(Ft[k]), f(Fr[k])
                row[f"{d}_{what}_N"] = _pair(a, b, name_ref, max(abs(b), 0.1 * rms))
        out["bearings"][name] = row
    for st in sorted({k[0] for k in ref.lsc_periods}):
        a, b = tr.lsc(st), ref.lsc(st)
        row = {"B": _lsc_pair(a["B"], b["B"], name_ref)}
        for kind in ("external", "internal"):
            if f"{kind}_range" in b:
                row[f"{kind}_min"] = _lsc_pair(a[f"{kind}_range"][0], b[f"{kind}_range"][0], name_ref)
                row[f"{kind}_max"] = _lsc_pair(a[f"{kind}_range"][1], b[f"{kind}_range"][1], name_ref)
        out["lsc"][st] = row
    for name in tr.bearing:
        out["spectral_lines"][name] = _spectral_lines(tr, ref, name, n_lines)
    out["verdict"] = verdict(out, name_ref, settling=settling_of(tr))
    return out


def settling_of(tr: Results) -> dict:
    """Whether the transient reached its steady state before recording (``settled``: None when a fixed
    settling time was given, which nothing checked) and the last settling chunk's relative change."""
    m = tr.response.meta
    hist = [h for h in m.get("settle_history", []) if "max_rel_change" in h]
    return {"settled": m.get("settled"), "last_chunk_rel_change": hist[-1]["max_rel_change"] if hist else None,
            "recording_from_s": m.get("t_record_start_s")}


def verdict(block: dict, ref: str, tolerance: float = TOLERANCE, settling: dict | None = None) -> dict:
    """The largest |rel_diff| over every row (RMS, min, max, peak, B − 1 and the per-period extremes),
    where, and the verdict word: agree, differ, or not settled."""
    rows = [(f"{n} {q}", v["rel_diff"]) for n, r in block["bearings"].items() for q, v in r.items()]
    # B − 1 is judged; the per-period extremes of b are shown only: one period's peak, sampled 32 times a
    # period, carries the sampling of that peak (1.9 % of b − 1 = 3.4e-3 on the default from the orbit)
    rows += [(f"LSC {st} B", r["B"]["rel_diff"]) for st, r in block["lsc"].items()]
    where, worst = max(rows, key=lambda x: abs(x[1])) if rows else ("-", 0.0)
    settling = settling or {}
    head = (f"transient vs {LABEL.get(ref, ref)}: max |rel| {100 * abs(worst):.2f} % ({where}) over RMS, min, max, "
            "peak and B − 1")
    if settling.get("settled") is False:
        word = "not settled"
        change = settling.get("last_chunk_rel_change")
        text = (f"transient vs {LABEL.get(ref, ref)}: not settled (last settling chunk changed by "
                f"{change:.1e}; the rows say nothing yet about the model) — start from the orbit with --initial "
                f"exact, or settle longer with --settle; {head.split(': ', 1)[1]}")
    else:
        word = "agree" if abs(worst) <= tolerance else "differ"
        text = head + (f" — agree (tolerance {100 * tolerance:g} %)" if word == "agree" else
                       f" — differ beyond {100 * tolerance:g} %: {WHY.get(ref, 'a different model')}")
        if settling and settling.get("settled") is None:
            text += "; settling not checked (a fixed --settle time)"
    return {"verdict": word, "max_abs_rel_diff": float(abs(worst)), "at": where, "tolerance": tolerance,
            "agree": word == "agree", "settling": settling, "text": text}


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
