"""The per-sample nonlinear step, vectorised: load sharing, peaks and RMS of a chunk of samples.

Given superposition coefficients ``C`` (n, U1) (first column 1), every output equals what
:class:`mbs.post.results.Results` computes from the direct steady state of that sample:

* ``lsc.<stage>.<kind>`` (n, N): per planet ``max_k |b_i(k) − 1| + 1`` with
  ``b_i(k) = N·max_k P_i / Σ_j max_k P_j`` over the complete mesh periods (Eq. 28-30);
  ``B.<stage>`` (n,): the largest over the stage's planets and both mesh kinds;
* ``peak`` (n, Q): the largest resultant ``√(F_Z² + F_Y²)`` over the window [N] of every reported
  bearing and of the foundation force;
* ``rms_total``, ``rms_dynamic`` (n, Q): Eq. 31 on the force and on the force minus its mean [N].

The time histories are formed block by block (``C·H`` for a few thousand columns, 256 samples at a
time) and reduced at once, so no history of a sample is ever stored.  ``precision = "single"``
forms them in float32; the RMS are always double.  Its stated accuracy (``ACCURACY``, asserted by
``tests/test_montecarlo.py`` against the double evaluation of the same samples) covers any machine and
any split of the samples into products, since float32 products are not bit-equal across either.
"""
from __future__ import annotations

import numpy as np

from .tables import DTYPES, Tables

ROWS = 256     # samples per product

# how far an output may sit from its float64 evaluation: LSC and B absolute (8 float32 ulps at 1;
# measured 4.2e-7 on 2000 samples of the test study), peaks relative (measured 6.3e-7), RMS exact
ACCURACY = {"single": {"lsc_abs": 1e-6, "peak_rel": 2e-6, "rms_rel": 1e-12},
            "double": {"lsc_abs": 1e-12, "peak_rel": 1e-12, "rms_rel": 1e-12}}


def _lsc(group, C: np.ndarray) -> np.ndarray:
    """(n, N) per-planet LSC of one stage and mesh kind from the coefficients C (n, U1)."""
    Ct = np.ascontiguousarray((C @ group.basis).T)                     # (r, n)
    n, N = Ct.shape[1], len(group.planets)
    dev = np.zeros((N, n))
    L, per = group.period_len, group.per_block
    out = np.empty((group.blocks.shape[1], n), Ct.dtype)
    for j, block in enumerate(group.blocks):
        np.matmul(block, Ct, out=out)                                  # (L * N * per, n)
        M = out.reshape(L, N, per, n).max(axis=0)                      # per period: its largest mesh force
        k = min(per, group.n_periods - j * per)                        # the padding of the last block repeats a period
        M = M[:, :k].astype(np.float64)
        b = N * M / M.sum(axis=0, keepdims=True)
        np.maximum(dev, np.abs(b - 1.0).max(axis=1), out=dev)
    return dev.T + 1.0


def _peaks(tables: Tables, C: np.ndarray) -> np.ndarray:
    """(n, Q) largest |F| over the window [N]."""
    n, per = len(C), tables.peak_per_block
    best = np.zeros((len(tables.quantities), n), C.dtype)
    for q, (W, blocks) in enumerate(zip(tables.peak_bases, tables.peak_blocks)):
        Ct = np.ascontiguousarray((C @ W).T)
        out = np.empty((blocks.shape[1], n), C.dtype)
        sq = np.empty((per, n), C.dtype)
        for block in blocks:
            np.matmul(block, Ct, out=out)
            np.multiply(out, out, out=out)
            np.add(out[:per], out[per:], out=sq)
            np.maximum(best[q], sq.max(axis=0), out=best[q])
    return np.sqrt(best.T.astype(np.float64))


def _rms(G: np.ndarray, C: np.ndarray) -> np.ndarray:
    """(n, Q) √(cᵀ G_q c) [N]."""
    return np.sqrt(np.maximum(np.einsum("su,quv,sv->sq", C, G, C, optimize=True), 0.0))


def evaluate(tables: Tables, C: np.ndarray) -> dict[str, np.ndarray]:
    """Outputs of the samples with coefficients ``C`` (n, U1); see the module docstring."""
    C64 = np.asarray(C, np.float64)
    out = {}
    parts = {f"lsc.{g.stage}.{g.kind}": [] for g in tables.lsc}
    peaks = []
    Cd = C64.astype(DTYPES[tables.precision])
    for s in range(0, len(C64), ROWS):
        c = Cd[s:s + ROWS]
        for g in tables.lsc:
            parts[f"lsc.{g.stage}.{g.kind}"].append(_lsc(g, c))
        peaks.append(_peaks(tables, c))
    for k, v in parts.items():
        out[k] = np.concatenate(v) if v else np.zeros((0, 0))
    for st in sorted({g.stage for g in tables.lsc}):
        out[f"B.{st}"] = np.max([out[f"lsc.{st}.{g.kind}"].max(axis=1) for g in tables.lsc if g.stage == st], axis=0)
    out["peak"] = np.concatenate(peaks) if peaks else np.zeros((0, len(tables.quantities)))
    out["rms_total"] = _rms(tables.gram_total, C64)
    out["rms_dynamic"] = _rms(tables.gram_dynamic, C64)
    return out
