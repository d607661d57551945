"""Evaluation tables: the unit histories laid out for the per-sample nonlinear step.

A sample is a coefficient vector ``c = [1, c_1, ..., c_U]`` (error-free response first, then the
unit coefficients in µm); every history of the sample is ``c · H_u(t)``.  The nonlinear outputs
need the histories on the whole window, so the step is a matrix product per block of columns
followed by a reduction that stays in cache:

* load sharing (Eq. 28-30): per stage and mesh kind, the mesh forces of its planets arranged
  ``(period block) x (planet, sample in period, period)``; the reduction is the maximum over the
  samples of each complete mesh period (periods of unequal length are padded with their own last
  sample, which leaves the maximum unchanged);
* peaks: every reported bearing and the foundation, ``(time block) x (quantity, Z/Y, time)``; the
  reduction is the maximum of ``Z² + Y²``;
* RMS (Eq. 31, total and dynamic): quadratic forms ``cᵀ G c`` with the Gram matrices of the unit
  histories over the window -- exact, no histories per sample.

Each table is first factored, ``H = W B`` (:func:`factor`): the unit histories of one quantity span
fewer directions than there are units (29-33 of 41 on the default: units at the same frequencies
drive a bearing through the same few lines), so a product costs r instead of U1 operations.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

COLUMNS_PER_BLOCK = 512       # rows of a block product: with 256 samples its result (0.5 MB) stays in the 2 MB
                              # L2 cache of a core (rates per block size: tests/benchmarks/bench_montecarlo.py)
DTYPES = {"single": np.float32, "double": np.float64}
#: singular values kept, relative to the largest, when a table is factored: below float32 round-off for
#: "single"; for "double" only the exact null space (the units span fewer directions than there are
#: units: e.g. the 16 pin units drive one bearing through few force lines)
RANK_TOL = {"single": 1e-10, "double": 1e-14}


@dataclass
class LscGroup:
    """The meshes of one stage and kind (one per planet) in period blocks."""
    stage: str
    kind: str
    planets: list             # planet numbers, ascending
    n_periods: int
    period_len: int           # samples of the longest complete period
    per_block: int            # periods per block
    basis: np.ndarray         # (U1, r): the block rows live on coefficients C @ basis
    blocks: np.ndarray        # (n_blocks, period_len * N * per_block, r)


@dataclass
class Tables:
    """Everything a sample chunk needs (plain arrays: picklable, shipped once to every worker)."""
    n_units: int              # U1 = 1 + number of unit responses
    quantities: list          # bearing names, then "foundation" if recovered
    lsc: list                 # [LscGroup]
    peak_bases: list          # per quantity (U1, r_q)
    peak_blocks: list         # per quantity (n_blocks, 2 * per_block, r_q)
    peak_per_block: int
    gram_total: np.ndarray    # (Q, U1, U1), N² (mean over the window of |F|²)
    gram_dynamic: np.ndarray  # (Q, U1, U1), the same of F minus its window mean
    precision: str = "single"
    meta: dict = field(default_factory=dict)


def _period_index(t: np.ndarray, f_mesh: float) -> np.ndarray:
    """(K, L) sample indices of every complete mesh period (the rule of :func:`mbs.post.results.load_sharing`),
    short periods padded with their last sample."""
    k = np.floor((t - t[0]) * f_mesh + 1e-9).astype(int)
    n_full = int(k[-1])
    if n_full < 1:
        raise ValueError("load sharing needs at least one complete mesh period in the time window")
    starts = np.searchsorted(k, np.arange(n_full))
    ends = np.searchsorted(k, np.arange(1, n_full + 1))
    L = int((ends - starts).max())
    return starts[:, None] + np.minimum(np.arange(L)[None, :], (ends - starts - 1)[:, None])


def _blocks(A: np.ndarray, per_block: int) -> np.ndarray:
    """(U1, R, K, L) -> (n_blocks, L * R * per_block, U1): block j holds periods (or time samples)
    j·per_block ... as rows (sample in period, row, period), so that a block's product with the
    coefficients, (rows, samples), reduces over the period's samples as a maximum of contiguous slabs;
    the last block is padded with the last period."""
    U1, R, K, L = A.shape
    nb = -(-K // per_block)
    if nb * per_block > K:
        A = np.concatenate([A, np.repeat(A[:, :, -1:], nb * per_block - K, axis=2)], axis=2)
    A = A.reshape(U1, R, nb, per_block, L).transpose(2, 4, 1, 3, 0)
    return np.ascontiguousarray(A.reshape(nb, L * R * per_block, U1))


def build_tables(units: list[dict], layout: dict, precision: str = "single") -> Tables:
    """Tables from the unit histories (``units[0]`` the error-free response) and their layout."""
    dt = DTYPES[precision]
    t = np.asarray(layout["t"], float)
    U1 = len(units)
    mesh = np.stack([u["mesh"] for u in units])                          # (U1, meshes, T)
    groups = []
    for st in sorted({m["stage"] for m in layout["meshes"]}):
        for kind in ("external", "internal"):
            ms = sorted([(m["planet"], i, m["f_mesh"]) for i, m in enumerate(layout["meshes"])
                         if m["stage"] == st and m["kind"] == kind])
            if not ms:
                continue
            idx = _period_index(t, ms[0][2])
            W, A = factor(mesh[:, [i for _, i, _ in ms]][:, :, idx], RANK_TOL[precision])   # (r, N, K, L)
            per = max(1, COLUMNS_PER_BLOCK // (len(ms) * idx.shape[1]))
            groups.append(LscGroup(st, kind, [p for p, _, _ in ms], idx.shape[0], idx.shape[1], per,
                                   W.astype(dt), _blocks(A.astype(dt), per)))
    q = [u["bearing"] for u in units]
    names = list(layout["bearings"])
    if all(u["foundation"] is not None for u in units):
        q = [np.concatenate([b, u["foundation"][None]]) for b, u in zip(q, units)]
        names.append("foundation")
    F = np.stack(q)                                                        # (U1, Q, 2, T)
    per = max(1, COLUMNS_PER_BLOCK // 2)
    bases, peaks = [], []
    for j in range(F.shape[1]):                                            # rows (Z/Y, time), one sample a "period"
        W, A = factor(F[:, j, :, :, None], RANK_TOL[precision])
        bases.append(W.astype(dt))
        peaks.append(_blocks(A.astype(dt), per))
    G_tot, G_dyn = _grams(F)
    return Tables(U1, names, groups, bases, peaks, per, G_tot, G_dyn, precision,
                  {"n_samples_time": int(len(t)), "window_s": float(t[-1] - t[0] + (t[1] - t[0])),
                   "ranks": {"lsc": [g.basis.shape[1] for g in groups], "peak": [w.shape[1] for w in bases]}})


def factor(A: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (U1, ...) = W @ B with W (U1, r) orthonormal columns and r the number of singular values
    above ``tol`` times the largest: a sample's history ``c @ A`` is then ``(c @ W) @ B``, r instead of
    U1 products per value."""
    U1 = A.shape[0]
    flat = A.reshape(U1, -1)
    Usv, s, _ = np.linalg.svd(flat, full_matrices=False)
    r = max(1, int((s > tol * s[0]).sum()))
    W = Usv[:, :r]
    return W, (W.T @ flat).reshape((r,) + A.shape[1:])


def _grams(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gram matrices over the window, (Q, U1, U1), of the histories F (U1, Q, 2, T) and of F minus
    their window means (RMS² of Eq. 31 is cᵀGc: the mean of the summed squares of both directions)."""
    U1, Q, _, T = F.shape
    G_tot, G_dyn = np.empty((Q, U1, U1)), np.empty((Q, U1, U1))
    for q in range(Q):
        A = F[:, q].reshape(U1, -1)
        Ad = (F[:, q] - F[:, q].mean(axis=-1, keepdims=True)).reshape(U1, -1)
        G_tot[q], G_dyn[q] = A @ A.T / T, Ad @ Ad.T / T
    return G_tot, G_dyn
