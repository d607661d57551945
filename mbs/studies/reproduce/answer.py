"""The report's answer to "which assumptions, if any, produce the paper's knees at 30 and 200 N/µm and its
count trends", with the numbers it rests on: per variant the change of the shaft and planet bearing RMS over
each of the paper's ranges, the verdicts of the claim groups, and the isolator roots per damping."""
from __future__ import annotations

import math

import numpy as np

from .claims import FORCE_FLOOR
from .physics import nearest_approach
from .plan import VARIANTS

KNEE_CLAIMS = ("stiffness.shafts_fall_below_30", "stiffness.shafts_rise_30_200", "stiffness.shafts_level_above_200",
               "conclusions.input_inflection_30", "stiffness.planets_level_above_200")
COUNT_CLAIMS = ("count.input_falls", "count.output_falls", "count.planets_fall", "count.Bp_rises", "count.Bm_falls")
RANGES = {"stiffness": ((10.0, 30.0), (30.0, 200.0), (200.0, 800.0)), "count": ((3.0, 18.0),)}
BEARINGS = ("input", "output", "planet_enc_1")
#: a change is a trend above 2√2 of the force floor (0.28 %); below it the rule calls the curve flat
TREND_PCT = 100 * 2 * math.sqrt(2) * FORCE_FLOOR


def _changes(x, y, ranges) -> list[float]:
    out = []
    for lo, hi in ranges:
        sel = (x >= lo * (1 - 1e-9)) & (x <= hi * (1 + 1e-9))
        out.append(100 * (y[sel][-1] / y[sel][0] - 1) if sel.sum() >= 2 else float("nan"))
    return out


def _peak(x, y) -> dict:
    """The largest deviation of a curve from its first point [%] and where it is (a resonance shows here)."""
    dev = 100 * (y / y[0] - 1)
    i = int(np.argmax(np.abs(dev)))
    return {"pct": float(dev[i]), "at": float(x[i])}


def variant_numbers(data, solver: str) -> dict:
    """{variant: {kind: {bearing: {measure: {"changes_pct": [...], "peak": {...}}}}}} for the computed studies."""
    out = {}
    for v in VARIANTS:
        per = {}
        for kind, ranges in RANGES.items():
            if not data.has(kind, v, solver):
                continue
            x = data.x(kind, v, solver)
            per[kind] = {b: {m: {"changes_pct": _changes(x, y, ranges), "peak": _peak(x, y)}
                             for m in ("total", "dynamic") for y in [data.force(kind, b, m, v, solver)]}
                         for b in BEARINGS}
        if per:
            out[v] = per
    return out


def group_verdicts(rows: list[dict], sens: list[dict]) -> dict:
    """Per claim group: the baseline verdicts, and the variants under which all / some of its claims are at
    least partly reproduced (on either RMS measure)."""
    out = {}
    for name, ids in (("knees (Figs 12-13)", KNEE_CLAIMS), ("count trends (Figs 9-11)", COUNT_CLAIMS)):
        by_v = {}
        for r in sens:
            if r["claim"] in ids:
                by_v.setdefault(r["variant"], []).append(r["verdict"] != "not reproduced" or
                                                         (r["verdict_dynamic"] or "not reproduced") != "not reproduced")
        base = [rw for rw in rows if rw["id"] in ids]
        solvers = list(base[0]["verdict"]) if base else []
        out[name] = {"baseline": {s: [rw["verdict"][s] for rw in base] for s in solvers},
                     "variants_reproducing_all": sorted(v for v, ok in by_v.items() if ok and all(ok)),
                     "variants_reproducing_some": sorted(v for v, ok in by_v.items() if any(ok)),
                     "claims_at_least_partly": {v: f"{sum(ok)} of {len(ok)}" for v, ok in sorted(by_v.items())}}
    return out


def answer(rows: list[dict], sens: list[dict], physics: dict, freqs: dict, data=None, solver: str = "fourier") -> dict:
    out = group_verdicts(rows, sens)
    out["isolator_roots"] = {f"{c:g} N·s/m": nearest_approach(t, freqs) for c, t in physics.items()}
    nums = variant_numbers(data, solver) if data is not None else {}
    out["numbers"] = nums
    out["statement"] = " ".join(p for p in (_knee_text(out, nums), _roots_text(physics, freqs, nums),
                                            _count_text(out, nums)) if p)
    return out


def _fmt(c):
    return "/".join(f"{v:+.2f}" for v in c) + " %"


def _knee_text(out, nums) -> str:
    knees = out["knees (Figs 12-13)"]["variants_reproducing_all"]
    head = ("The paper's knees (shaft forces falling below 30 N/µm, rising to 200 and levelling off above) are "
            + ("(at least partly) reproduced under: " + ", ".join(knees) + "." if knees else
               "reproduced under none of the variants."))
    base = nums.get("baseline", {}).get("stiffness")
    if not base:
        return head
    d = base["input"]["dynamic"]["changes_pct"]
    t = base["input"]["total"]["changes_pct"]
    text = (f" Baseline input-shaft RMS over 10–30 / 30–200 / 200–800 N/µm: total {_fmt(t)}, dynamic part {_fmt(d)} "
            f"(a trend needs more than {TREND_PCT:.2f} %).")
    falls = {v: n["stiffness"]["input"]["dynamic"]["changes_pct"][0] for v, n in nums.items() if "stiffness" in n}
    rises = {v: n["stiffness"]["input"]["dynamic"]["changes_pct"][1] for v, n in nums.items() if "stiffness" in n}
    vf, vr = min(falls, key=falls.get), max(rises, key=rises.get)
    text += (f" Of all variants, the input's dynamic RMS falls most over 10–30 N/µm by {falls[vf]:+.2f} % ({vf}) "
             f"and rises most over 30–200 N/µm by {rises[vr]:+.2f} % ({vr}); the paper's curves have visible knees "
             "there (it prints no values).")
    return head + text


def _roots_text(physics, freqs, nums) -> str:
    parts = []
    for c, table in sorted(physics.items(), reverse=True):
        a = nearest_approach(table, freqs)
        if a.get("line") is None:
            pts = [p for p in table["points"] if 30 <= p["k_N_per_um"] <= 200]
            if pts:
                parts.append(f"at {c:.3g} N·s/m every isolator-dependent root is overdamped for 30–200 N/µm (corner "
                             f"k/(2πc) {min(p['corner_Hz'] for p in pts):.3g}–{max(p['corner_Hz'] for p in pts):.3g} "
                             f"Hz; the damper force cω is {min(p['damper_to_spring_at_f2'] for p in pts):.3g}–"
                             f"{max(p['damper_to_spring_at_f2'] for p in pts):.3g}× the spring's at f2)")
            continue
        v = next((name for name, ov in VARIANTS.items() if ov.get("case.isolator_damping") == c), None)
        res = ""
        if v and v in nums and "stiffness" in nums[v]:
            pk = nums[v]["stiffness"]["planet_enc_1"]["dynamic"]["peak"]
            ip = nums[v]["stiffness"]["input"]["dynamic"]["peak"]
            res = (f": the encased planet-1 dynamic RMS peaks at {pk['pct']:+.0f} % at {pk['at']:.0f} N/µm, the input's "
                   f"at {ip['pct']:+.0f} % at {ip['at']:.0f} N/µm")
        parts.append(f"at {c:.3g} N·s/m a root at {a['root_Hz']:.4g} Hz (ζ = {a['zeta']:.2g}) meets {a['line']} = "
                     f"{a['line_Hz']:.4g} Hz at {a['k_N_per_um']:.0f} N/µm{res}")
    if not parts:
        return ""
    return ("Isolator roots (case alone): " + "; ".join(parts) + ". A lighter isolator damping thus gives a resonance "
            "of the isolated case at the encased mesh frequency, a peak, not the paper's fall-rise-plateau.")


def _count_text(out, nums) -> str:
    g = out["count trends (Figs 9-11)"]
    head = ("The count trends (input, output and planet forces fall, B_p rises, B_m falls with more isolators) are "
            + ("all at least partly reproduced under: " + ", ".join(g["variants_reproducing_all"]) + "."
               if g["variants_reproducing_all"] else "all reproduced under none of the variants."))
    falls = {v: n["count"]["input"]["dynamic"]["changes_pct"][0] for v, n in nums.items() if "count" in n}
    if not falls:
        return head
    v = min(falls, key=falls.get)
    base = nums.get("baseline", {}).get("count", {}).get("input", {})
    b = f" On the baseline the input's RMS changes by {base['total']['changes_pct'][0]:+.2f} % (total) and " \
        f"{base['dynamic']['changes_pct'][0]:+.2f} % (dynamic) from 3 to 18 isolators;" if base else ""
    return head + b + f" the largest fall of its dynamic part is {falls[v]:+.1f} % ({v})."
