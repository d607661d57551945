"""Quantiles with distribution-free confidence intervals, and their convergence with the sample count.

The interval of the p-quantile is the pair of order statistics ``[X_(l), X_(u)]`` with
``l = F⁻¹(α/2)`` and ``u = F⁻¹(1 − α/2) + 1`` of the binomial distribution ``B(n, p)`` (1-based
ranks): it covers the true quantile with probability >= 1 − α whatever the distribution of X
(e.g. Hahn & Meeker, *Statistical Intervals*, 1991, sec. 5.2).  Too few samples for a bound give
an open (``None``) end.
"""
from __future__ import annotations

import numpy as np

QUANTILES = (0.50, 0.95, 0.99)
CONFIDENCE = 0.95


def quantile_ci(x: np.ndarray, p: float, confidence: float = CONFIDENCE, sorted_: bool = False) -> dict:
    """``{"value", "ci_low", "ci_high"}`` of the p-quantile of the samples ``x`` (same unit as x)."""
    from scipy.stats import binom
    xs = np.asarray(x, float) if sorted_ else np.sort(np.asarray(x, float))
    n = len(xs)
    a = 1.0 - confidence
    lo = int(binom.ppf(a / 2, n, p))              # rank l (1-based); 0 means no lower bound
    hi = int(binom.ppf(1 - a / 2, n, p)) + 1      # rank u; n + 1 means no upper bound
    return {"value": float(np.quantile(xs, p)),
            "ci_low": float(xs[lo - 1]) if lo >= 1 else None,
            "ci_high": float(xs[hi - 1]) if hi <= n else None}


def describe(x: np.ndarray) -> dict:
    """Mean, standard deviation, range and the 50/95/99 % quantiles with their intervals."""
    xs = np.sort(np.asarray(x, float))
    return {"mean": float(xs.mean()), "std": float(xs.std(ddof=1)) if len(xs) > 1 else 0.0,
            "min": float(xs[0]), "max": float(xs[-1]),
            "quantiles": {f"{round(100 * p)}": quantile_ci(xs, p, sorted_=True) for p in QUANTILES}}


def sample_counts(n: int, points: int = 24, start: int = 100) -> np.ndarray:
    """Geometrically spaced sample counts up to ``n`` for a convergence curve."""
    start = min(start, n)
    return np.unique(np.geomspace(start, n, points).round().astype(int))


def convergence(x: np.ndarray, p: float = 0.95, points: int = 24) -> dict:
    """The p-quantile and its interval from the first N samples, N geometric up to all."""
    ns = sample_counts(len(x), points)
    rows = [quantile_ci(x[:m], p) for m in ns]
    return {"n": ns.tolist(), "value": [r["value"] for r in rows], "ci_low": [r["ci_low"] for r in rows],
            "ci_high": [r["ci_high"] for r in rows], "p": p}
