"""Verdict rules of the reproduction: one function per kind of claim, each returning a :class:`Judgement`.

Words: ``reproduced`` / ``partly`` / ``not reproduced``.  The rules (also written into the report):

* trend over a range ("falls", "rises"): the curve's scatter σ is estimated from the whole study curve
  as 1.4826 × the median absolute deviation of each interior point from the median of it and its two
  neighbours (a local, outlier-robust noise level), floored at ``floor`` (relative to the mean).  On the
  claim's range the change Δ = y_last − y_first is *significant* if |Δ| > 2√2 σ; the curve is
  *monotone within the scatter* if no step goes against Δ by more than 2σ.  Same direction, significant
  and monotone: reproduced; same direction and significant but not monotone: partly; not significant
  (flat within the scatter) or the opposite direction: not reproduced.
* "levels off" over a range: |Δ| ≤ max(2√2 σ, 0.25 |Δ_before|) reproduced, ≤ 0.5 |Δ_before| partly, else not
  (Δ_before: the change over the preceding range of the same claim family).
* force range [lo, hi] against the paper's: peak-to-peak within ±20 % and the centre within 20 % of the
  paper's peak-to-peak reproduced; peak-to-peak within a factor 2 partly; else not reproduced.
* value range [lo, hi] against the paper's: both ends within ``tol`` reproduced, within ``3 tol`` partly.
* floors: a force trend smaller than 0.28 % of the force (σ ≥ 1e-3 of it) is flat — the paper's figures
  show changes of percent; an LSC trend is judged down to 3e-6 (σ ≥ 1e-6: the paper quotes B to 1e-6).
* comparison a > b: holds with a margin > 5 % of |b| reproduced, holds within 5 % partly, fails not.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

WORDS = ("reproduced", "partly", "not reproduced")


@dataclass
class Judgement:
    verdict: str
    ours: dict = field(default_factory=dict)
    why: str = ""

    def __post_init__(self):
        if self.verdict not in WORDS:
            raise ValueError(f"verdict {self.verdict!r} is not one of {WORDS}")


def scatter(y: np.ndarray, floor: float = 1e-6) -> float:
    """Noise level σ of a study curve (see the module docstring)."""
    y = np.asarray(y, float)
    base = floor * max(abs(float(np.nanmean(y))), 1e-300)
    if len(y) < 3:
        return base
    med = np.array([np.median(y[i - 1:i + 2]) for i in range(1, len(y) - 1)])
    return max(1.4826 * float(np.median(np.abs(y[1:-1] - med))), base)


def _pct(a, b):
    return 100.0 * (b - a) / abs(a) if a else float("nan")


def trend(x, y, lo: float, hi: float, paper: str, floor: float = 1e-6, sigma: float | None = None) -> Judgement:
    """Does y(x) fall / rise over lo <= x <= hi, as the paper says (``paper`` in {"falls", "rises"})?"""
    x, y = np.asarray(x, float), np.asarray(y, float)
    s = scatter(y, floor) if sigma is None else sigma
    sel = (x >= lo * (1 - 1e-9)) & (x <= hi * (1 + 1e-9)) & np.isfinite(y)
    xs, ys = x[sel], y[sel]
    if len(ys) < 2:
        return Judgement("not reproduced", {"points": int(len(ys))}, f"fewer than 2 points in {lo:g}–{hi:g}")
    d = ys[-1] - ys[0]
    steps = np.diff(ys)
    significant = abs(d) > 2 * math.sqrt(2) * s
    direction = "rises" if d > 0 else "falls"
    against = float(np.max(-np.sign(d) * steps)) if len(steps) else 0.0
    monotone = against <= 2 * s
    ours = {"first": float(ys[0]), "last": float(ys[-1]), "change_pct": _pct(ys[0], ys[-1]), "scatter": s,
            "direction": direction if significant else "flat", "monotone_within_scatter": bool(monotone),
            "x": [float(v) for v in xs], "y": [float(v) for v in ys]}
    desc = (f"{ours['change_pct']:+.3g} % over {lo:g}–{hi:g} (σ = {s:.3g}: scatter or floor, "
            f"{'monotone' if monotone else f'a step of {against:.3g} against it'})")
    if not significant:
        return Judgement("not reproduced", ours, f"flat within the scatter: {desc}")
    if direction != paper:
        return Judgement("not reproduced", ours, f"{direction}, the paper says {paper}: {desc}")
    if not monotone:
        return Judgement("partly", ours, f"{direction} overall but not monotone within the scatter: {desc}")
    return Judgement("reproduced", ours, desc)


def levels_off(x, y, lo: float, hi: float, before: tuple[float, float], floor: float = 1e-6) -> Judgement:
    """Does y level off over lo..hi compared with its change over ``before`` = (lo0, hi0)?"""
    x, y = np.asarray(x, float), np.asarray(y, float)
    s = scatter(y, floor)

    def change(a, b):
        sel = (x >= a * (1 - 1e-9)) & (x <= b * (1 + 1e-9))
        return (y[sel][-1] - y[sel][0]) if sel.sum() >= 2 else float("nan")
    d, d0 = change(lo, hi), change(*before)
    ours = {"change": float(d), "change_before": float(d0), "scatter": s,
            "change_pct": _pct(y[(x >= lo * (1 - 1e-9))][0], y[(x >= lo * (1 - 1e-9))][0] + d)}
    desc = f"change {d:+.3g} over {lo:g}–{hi:g} vs {d0:+.3g} over {before[0]:g}–{before[1]:g} (σ = {s:.3g})"
    if abs(d) <= max(2 * math.sqrt(2) * s, 0.25 * abs(d0)):
        return Judgement("reproduced", ours, desc)
    if abs(d) <= 0.5 * abs(d0):
        return Judgement("partly", ours, f"levels off only partly: {desc}")
    return Judgement("not reproduced", ours, f"does not level off: {desc}")


def value_range(ours_lo: float, ours_hi: float, paper_lo: float, paper_hi: float, tol: float, unit: str = "") -> Judgement:
    d = max(abs(ours_lo - paper_lo), abs(ours_hi - paper_hi))
    ours = {"min": float(ours_lo), "max": float(ours_hi), "largest_end_difference": float(d)}
    desc = f"{ours_lo:.4g} … {ours_hi:.4g}{unit} vs {paper_lo:.4g} … {paper_hi:.4g}{unit}"
    if d <= tol:
        return Judgement("reproduced", ours, desc)
    if d <= 3 * tol:
        return Judgement("partly", ours, f"ends off by up to {d:.3g}{unit} (tolerance {tol:g}): {desc}")
    return Judgement("not reproduced", ours, f"ends off by up to {d:.3g}{unit} (tolerance {tol:g}): {desc}")


def force_range(lo: float, hi: float, paper_lo: float, paper_hi: float) -> Judgement:
    ptp, pptp = hi - lo, paper_hi - paper_lo
    mid, pmid = 0.5 * (hi + lo), 0.5 * (paper_hi + paper_lo)
    ours = {"min": float(lo), "max": float(hi), "ptp_ratio": float(ptp / pptp), "centre_N": float(mid)}
    desc = (f"{lo:.4g} … {hi:.4g} N vs {paper_lo:.4g} … {paper_hi:.4g} N (peak-to-peak ratio {ptp / pptp:.2f}, "
            f"centre {mid:+.0f} N vs {pmid:+.0f} N)")
    if abs(ptp / pptp - 1) <= 0.2 and abs(mid - pmid) <= 0.2 * pptp:
        return Judgement("reproduced", ours, desc)
    return Judgement("partly" if 0.5 <= ptp / pptp <= 2 else "not reproduced", ours, desc)


def greater(a: float, b: float, what: str) -> Judgement:
    ours = {"a": float(a), "b": float(b), "ratio": float(a / b) if b else float("nan")}
    desc = f"{what}: {a:.4g} vs {b:.4g}"
    if a > b * 1.05 if b > 0 else a > b:
        return Judgement("reproduced", ours, desc)
    if a > b * 0.95:
        return Judgement("partly", ours, f"only within 5 %: {desc}")
    return Judgement("not reproduced", ours, f"the opposite holds: {desc}")
