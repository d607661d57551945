"""The paper's claims, each with the quantity of ours it is judged on (rules: :mod:`.judge`).

Every number the paper reports (Fig. 5 output-bearing Z/Y ranges, the LSC ranges of Figs 7–8, B_p and
B_m over 10–800 N/µm of Fig. 14) and every trend statement of its sections "Number of the Vibration
Isolator", "Stiffness of the Vibration Isolator" and the Conclusions.  Force claims are judged on both
RMS measures: ``total`` (Eq. 31 as written: RMS of the resultant of the whole force) and ``dynamic``
(the same of the force minus its mean); the report's verdict is on ``total``, ``dynamic`` beside it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import judge as J
from .judge import Judgement

PLANETS = tuple(f"planet_enc_{j}" for j in range(1, 6))
SHAFTS = ("input", "output")
KNEES = (10.0, 30.0, 200.0, 800.0)
FORCE_FLOOR = 1e-3      # relative: below 0.28 % of the force a change is no trend (module judge)
LSC_FLOOR = 1e-6


@dataclass(frozen=True)
class Claim:
    id: str
    section: str
    claim: str
    paper: str
    study: str                                  # "baseline", "count", "stiffness" (what it needs)
    evaluate: Callable                          # (data, solver, measure, variant) -> Judgement
    forces: bool = False                        # judged on both RMS measures


def _many(judgements: list[Judgement], names, need_all: str = "all") -> Judgement:
    """Combine per-bearing verdicts: all reproduced -> reproduced; at least half not 'not' -> partly."""
    words = [j.verdict for j in judgements]
    ours = {n: j.ours for n, j in zip(names, judgements)}
    why = "; ".join(f"{n}: {j.why}" for n, j in zip(names, judgements) if j.verdict != "reproduced")
    if all(w == "reproduced" for w in words):
        return Judgement("reproduced", ours, "; ".join(f"{n}: {j.why}" for n, j in zip(names, judgements)))
    good = sum(w != "not reproduced" for w in words)
    return Judgement("partly" if good * 2 >= len(words) else "not reproduced", ours, why)


# -- baseline claims (Figs 5-8) ---------------------------------------------------------------------
def _range(d, solver, bearing, direction, measure):
    b = d.baseline_summary(solver)["bearing_force_N"][bearing][direction]
    m = b["mean"] if measure == "dynamic" else 0.0
    return b["min"] - m, b["max"] - m


def _force_range(bearing, direction, lo, hi):
    def f(d, solver, measure, variant="baseline"):
        a, b = _range(d, solver, bearing, direction, measure)
        j = J.force_range(a, b, lo, hi)
        if j.verdict != "reproduced":
            s = d.baseline_summary(solver)["bearing_force_N"]
            other = "input" if bearing == "output" else "output"
            o = s[other][direction]
            j.why += (f"; the {other} journal's range is {o['min']:.0f} … {o['max']:.0f} N: the tilting carrier shares "
                      "its loads between the journals by the lever rule about its mass centre (on the differential "
                      "planets, next to the input journal), where the paper's Eq. 5 gives both the same force")
        return j
    return f


def _z_gt_y(bearing):
    def f(d, solver, measure, variant="baseline"):
        z, y = (np.subtract(*_range(d, solver, bearing, k, measure)[::-1]) for k in ("Z", "Y"))
        j = J.greater(z, y, f"{bearing} peak-to-peak Z vs Y [N]")
        if j.verdict != "reproduced" and bearing.startswith("planet_enc"):
            ratios = []
            for p in PLANETS:
                zp, yp = (np.subtract(*_range(d, solver, p, k, measure)[::-1]) for k in ("Z", "Y"))
                ratios.append(f"{p[-1]}: {zp / yp:.2f}")
            j.why += ("; its dynamic force is mostly the tangential mesh force, so the direction follows the planet's "
                      "position: planet 1 sits at ψ = 0 (on the horizontal Z axis, tangential = Y) in our model; "
                      "Z/Y peak-to-peak of planets 1–5 (ψ = 0, 72, 144, 216, 288°): " + ", ".join(ratios) +
                      "; the paper does not give its planets' angles")
        return j
    return f


def _groups(d, solver, bearing):
    g = dict(d.baseline_summary(solver).get("rms_by_line_N", {}).get(bearing, {}))
    g.pop("total", None)
    g.pop("static", None)
    return g


def _dominant(bearing, group):
    def f(d, solver, measure, variant="baseline"):
        g = _groups(d, solver, bearing)
        if not g:
            return Judgement("not reproduced", {}, "no line decomposition for this solver")
        order = sorted(g, key=g.get, reverse=True)
        ours = {"largest": order[0], "rms_N": {k: g[k] for k in order[:4]}}
        text = ", ".join(f"{k} {g[k]:.0f} N" for k in order[:4])
        if order[0] == group:
            return Judgement("reproduced", ours, f"largest dynamic line groups: {text}")
        return Judgement("partly" if group in order[:2] else "not reproduced", ours,
                         f"{order[0]} dominates, not {group}: {text}")
    return f


def _present(bearing, groups):
    def f(d, solver, measure, variant="baseline"):
        g = _groups(d, solver, bearing)
        top = max(g.values(), default=0.0)
        ok = {k: g.get(k, 0.0) > 0.01 * top for k in groups}
        ours = {k: g.get(k, 0.0) for k in groups}
        text = ", ".join(f"{k} {g.get(k, 0):.3g} N" for k in groups)
        if all(ok.values()):
            return Judgement("reproduced", ours, f"all above 1 % of the largest group: {text}")
        n = sum(ok.values())
        why = f"{len(groups) - n} of {len(groups)} below 1 % of the largest group: {text}"
        if not ok.get("fp", True):
            why += ("; fp (the differential planets' rotation in the carrier) reaches the encased stage only through "
                    "the ring r1's torsion, where the three planets' run-out lines cancel: equal run-out phases on "
                    "three equally spaced planets (cyclic symmetry); the paper gives no error phases")
        return Judgement("partly" if n * 2 >= len(groups) else "not reproduced", ours, why)
    return f


def _lsc_range(stage, kind, lo, hi):
    def f(d, solver, measure, variant="baseline"):
        a, b = d.baseline_summary(solver)["lsc"][stage][f"{kind}_range"]
        return J.value_range(a, b, lo, hi, tol=0.01)
    return f


# -- study claims ------------------------------------------------------------------------------------
def _trend(kind, bearings, lo, hi, paper):
    def f(d, solver, measure, variant="baseline"):
        x = d.x(kind, variant, solver)
        js = [J.trend(x, d.force(kind, b, measure, variant, solver), lo, hi, paper, floor=FORCE_FLOOR) for b in bearings]
        return js[0] if len(js) == 1 else _many(js, bearings)
    return f


def _level(kind, bearings, lo, hi, before):
    def f(d, solver, measure, variant="baseline"):
        x = d.x(kind, variant, solver)
        js = [J.levels_off(x, d.force(kind, b, measure, variant, solver), lo, hi, before, floor=FORCE_FLOOR)
              for b in bearings]
        return js[0] if len(js) == 1 else _many(js, bearings)
    return f


def _lsc_trend(kind, stage, lo, hi, paper):
    def f(d, solver, measure, variant="baseline"):
        return J.trend(d.x(kind, variant, solver), d.lsc(kind, stage, variant, solver), lo, hi, paper, floor=LSC_FLOOR)
    return f


def _lsc_values(stage, first, last):
    def f(d, solver, measure, variant="baseline"):
        y = d.lsc("stiffness", stage, variant, solver)
        lo_, hi_ = sorted((first, last))
        return J.value_range(min(y), max(y), lo_, hi_, tol=0.01)
    return f


def _more_sensitive(kind):
    def f(d, solver, measure, variant="baseline"):
        span = {s: float(np.ptp(d.lsc(kind, s, variant, solver))) for s in ("encased", "differential")}
        return J.greater(span["encased"], span["differential"], "span of B over the study, encased vs differential")
    return f


def _input_lt_output(d, solver, measure, variant="baseline"):
    a, b = d.force("count", "input", measure, variant, solver), d.force("count", "output", measure, variant, solver)
    frac = float(np.mean(a < b))
    ours = {"fraction_of_counts": frac, "input_mean_N": float(a.mean()), "output_mean_N": float(b.mean())}
    why = f"input < output at {100 * frac:.0f} % of the counts (input {a.mean():.0f} N, output {b.mean():.0f} N on average)"
    return Judgement("reproduced" if frac >= 0.75 else "partly" if frac >= 0.5 else "not reproduced", ours, why)


def _inflection(d, solver, measure, variant="baseline"):
    x = d.x("stiffness", variant, solver)
    y = d.force("stiffness", "input", measure, variant, solver)
    a = J.trend(x, y, 10, 30, "falls", floor=FORCE_FLOOR)
    b = J.trend(x, y, 30, 200, "rises", floor=FORCE_FLOOR)
    ours = {"10-30": a.ours.get("direction"), "30-200": b.ours.get("direction")}
    if a.verdict == "reproduced" and b.verdict == "reproduced":
        return Judgement("reproduced", ours, f"falls then rises: {a.why}; {b.why}")
    word = "partly" if "reproduced" in (a.verdict, b.verdict) else "not reproduced"
    return Judgement(word, ours, f"10–30 N/µm: {a.why}; 30–200 N/µm: {b.why}")


def _same_as_input(d, solver, measure, variant="baseline"):
    x = d.x("stiffness", variant, solver)
    dirs = {}
    for b in SHAFTS:
        y = d.force("stiffness", b, measure, variant, solver)
        dirs[b] = [J.trend(x, y, lo, hi, "falls", floor=FORCE_FLOOR).ours.get("direction")
                   for lo, hi in zip(KNEES[:-1], KNEES[1:])]
    same = sum(p == q for p, q in zip(dirs["input"], dirs["output"]))
    why = f"directions over 10–30, 30–200, 200–800 N/µm: input {dirs['input']}, output {dirs['output']}"
    return Judgement("reproduced" if same == 3 else "partly" if same >= 2 else "not reproduced", dirs, why)


def _significant_below_200(d, solver, measure, variant="baseline"):
    x = d.x("stiffness", variant, solver)
    js = []
    for b in PLANETS:
        y = d.force("stiffness", b, measure, variant, solver)
        sel = x <= 200
        change = abs(y[sel][-1] / y[sel][0] - 1)
        word = "reproduced" if change > 0.01 else "partly" if change > 1e-3 else "not reproduced"
        js.append(Judgement(word, {"change_pct": 100 * change}, f"|change| {100 * change:.3g} % over 10–200 N/µm"))
    return _many(js, PLANETS)


def _little_above_200(d, solver, measure, variant="baseline"):
    x = d.x("stiffness", variant, solver)
    sel = x >= 200
    forces = {b: float(abs(np.ptp(d.force("stiffness", b, measure, variant, solver)[sel]))
                       / d.force("stiffness", b, measure, variant, solver)[sel].mean()) for b in SHAFTS + PLANETS}
    lscs = {s: float(np.ptp(d.lsc("stiffness", s, variant, solver)[sel])) for s in ("differential", "encased")}
    worst_f, worst_l = max(forces.values()), max(lscs.values())
    ours = {"force_span_rel": forces, "lsc_span": lscs}
    why = (f"over 200–800 N/µm the largest relative span of a bearing force is {100 * worst_f:.3g} %, of an LSC "
           f"{worst_l:.3g}")
    word = "reproduced" if worst_f < 0.01 and worst_l < 1e-3 else "partly" if worst_f < 0.05 else "not reproduced"
    return Judgement(word, ours, why)


def catalogue() -> list[Claim]:
    C = Claim
    return [
        C("fig5.output_Z_range", "Fig. 5", "output-shaft bearing force in Z ranges −2300 … 2440 N", "−2300 … 2440 N",
          "baseline", _force_range("output", "Z", -2300, 2440), True),
        C("fig5.output_Y_range", "Fig. 5", "output-shaft bearing force in Y ranges −2109 … 1770 N", "−2109 … 1770 N",
          "baseline", _force_range("output", "Y", -2109, 1770), True),
        C("fig5.output_Z_exceeds_Y", "Fig. 5", "the output-shaft force amplitude in Z exceeds that in Y", "Z > Y",
          "baseline", _z_gt_y("output"), True),
        C("fig5.output_dominated_by_f1", "Fig. 5", "the output-shaft force spectra are dominated by f1", "f1 dominates",
          "baseline", _dominant("output", "1xf1")),
        C("fig6.enc1_Z_exceeds_Y", "Fig. 6", "planet-1 (encased) bearing force amplitude in Z exceeds that in Y", "Z > Y",
          "baseline", _z_gt_y("planet_enc_1"), True),
        C("fig6.enc1_lines", "Fig. 6", "planet-1 (encased) force spectrum shows fm, fp, fs2, fr2 (= fH) and f2",
          "all present", "baseline", _present("planet_enc_1", ("fm", "fp", "fs2", "fH", "1xf2"))),
        C("fig7.diff_external_range", "Fig. 7", "differential sun–planet LSC 0.974 … 1.032", "0.974 … 1.032",
          "baseline", _lsc_range("differential", "external", 0.974, 1.032)),
        C("fig7.diff_internal_range", "Fig. 7", "differential ring–planet LSC 0.917 … 1.133", "0.917 … 1.133",
          "baseline", _lsc_range("differential", "internal", 0.917, 1.133)),
        C("fig8.enc_external_range", "Fig. 8", "encased sun–planet LSC 0.957 … 1.029", "0.957 … 1.029",
          "baseline", _lsc_range("encased", "external", 0.957, 1.029)),
        C("fig8.enc_internal_range", "Fig. 8", "encased ring–planet LSC 0.966 … 1.018", "0.966 … 1.018",
          "baseline", _lsc_range("encased", "internal", 0.966, 1.018)),
        C("count.input_falls", "Number of isolators", "more isolators (3 → 18): the input-shaft force falls", "falls",
          "count", _trend("count", ("input",), 3, 18, "falls"), True),
        C("count.output_falls", "Number of isolators", "more isolators: the output-shaft force falls", "falls",
          "count", _trend("count", ("output",), 3, 18, "falls"), True),
        C("count.input_below_output", "Number of isolators", "the input-shaft force is generally smaller than the output's",
          "input < output", "count", _input_lt_output, True),
        C("count.planets_fall", "Number of isolators", "more isolators: the encased planet-bearing forces fall",
          "falls (all five)", "count", _trend("count", PLANETS, 3, 18, "falls"), True),
        C("count.Bp_rises", "Number of isolators", "more isolators enhance the differential-stage LSC", "B_p rises",
          "count", _lsc_trend("count", "differential", 3, 18, "rises")),
        C("count.Bm_falls", "Number of isolators", "more isolators: the encased-stage LSC decreases", "B_m falls",
          "count", _lsc_trend("count", "encased", 3, 18, "falls")),
        C("count.encased_more_sensitive", "Number of isolators", "the encased LSC is more sensitive to the count",
          "span B_m > span B_p", "count", _more_sensitive("count")),
        C("stiffness.shafts_fall_below_30", "Stiffness", "shaft forces fall with stiffness below 30 N/µm",
          "falls 10–30", "stiffness", _trend("stiffness", SHAFTS, 10, 30, "falls"), True),
        C("stiffness.shafts_rise_30_200", "Stiffness", "shaft forces rise with stiffness from 30 to 200 N/µm",
          "rises 30–200", "stiffness", _trend("stiffness", SHAFTS, 30, 200, "rises"), True),
        C("stiffness.shafts_level_above_200", "Stiffness", "shaft forces level off above 200 N/µm",
          "levels off 200–800", "stiffness", _level("stiffness", SHAFTS, 200, 800, (30, 200)), True),
        C("stiffness.planets_fall_10_200", "Stiffness", "encased planet forces fall from 10 to 200 N/µm",
          "falls 10–200", "stiffness", _trend("stiffness", PLANETS, 10, 200, "falls"), True),
        C("stiffness.planets_level_above_200", "Stiffness", "encased planet forces level off above 200 N/µm",
          "levels off 200–800", "stiffness", _level("stiffness", PLANETS, 200, 800, (10, 200)), True),
        C("stiffness.Bp_rises", "Stiffness", "B_p rises with the stiffness (1.133082 → 1.133143)", "rises",
          "stiffness", _lsc_trend("stiffness", "differential", 10, 800, "rises")),
        C("stiffness.Bp_values", "Fig. 14", "B_p from 1.133082 to 1.133143 over 10–800 N/µm", "1.133082 … 1.133143",
          "stiffness", _lsc_values("differential", 1.133082, 1.133143)),
        C("stiffness.Bm_falls", "Stiffness", "B_m falls with the stiffness (1.04336 → 1.04256)", "falls",
          "stiffness", _lsc_trend("stiffness", "encased", 10, 800, "falls")),
        C("stiffness.Bm_values", "Fig. 14", "B_m from 1.04336 to 1.04256 over 10–800 N/µm", "1.04256 … 1.04336",
          "stiffness", _lsc_values("encased", 1.04336, 1.04256)),
        C("stiffness.encased_more_sensitive", "Stiffness", "the encased LSC is more sensitive to the stiffness",
          "span B_m > span B_p", "stiffness", _more_sensitive("stiffness")),
        C("conclusions.input_inflection_30", "Conclusions", "the input-shaft force curve has an inflection at 30 N/µm",
          "falls then rises at 30", "stiffness", _inflection, True),
        C("conclusions.output_like_input", "Conclusions", "the output-shaft force varies like the input's",
          "same directions", "stiffness", _same_as_input, True),
        C("conclusions.planets_sensitive_below_200", "Conclusions",
          "below 200 N/µm the stiffness has a significant effect on the planet bearings", "> 1 % over 10–200",
          "stiffness", _significant_below_200, True),
        C("conclusions.little_effect_above_200", "Conclusions",
          "above 200 N/µm the stiffness has little effect on the bearing forces and LSCs", "< 1 %, < 1e-3",
          "stiffness", _little_above_200, True),
    ]
