"""Line spectra: signals that are finite sums of sinusoids.

A :class:`Lines` object holds ``x(t) = Re Σ_l a_l·exp(i·2π f_l t)`` with
``f_l ≥ 0`` (negative frequencies are folded by complex conjugation) and real
DC values.  Amplitudes may be scalars or vectors (shape ``(L, n)``).  Products
of two scalar signals are exact (sum and difference frequencies), which is how
the Fourier solver builds the right-hand side ``ΔK(t)·X̄ + K(t)·ε(t)`` without
sampling.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_DIGITS = 9  # frequencies equal to 1e-9 Hz are one line


@dataclass
class Lines:
    freqs: np.ndarray   # (L,) Hz, ≥ 0, unique, sorted
    amps: np.ndarray    # (L,) or (L, n) complex

    @staticmethod
    def zero(shape: tuple = ()) -> "Lines":
        return Lines(np.zeros(0), np.zeros((0,) + shape, complex))

    @staticmethod
    def from_pairs(freqs, amps, shape: tuple = ()) -> "Lines":
        """Build from (possibly negative, repeated) frequencies; folds and merges."""
        freqs = np.asarray(freqs, float)
        amps = np.asarray(amps, complex).reshape((len(freqs),) + shape)
        neg = freqs < 0
        freqs = np.abs(freqs)
        amps = np.where(neg.reshape((-1,) + (1,) * len(shape)), np.conj(amps), amps)
        key = np.round(freqs, _DIGITS)
        if len(key) == 0:
            return Lines(np.zeros(0), np.zeros((0,) + shape, complex))
        order = np.argsort(key, kind="stable")
        key = key[order]
        starts = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]]))
        uniq = key[starts]
        out = np.add.reduceat(amps[order], starts, axis=0)
        dc = uniq == 0
        out[dc] = out[dc].real
        return Lines(uniq, out)

    def __add__(self, other: "Lines") -> "Lines":
        shape = self.amps.shape[1:] or other.amps.shape[1:]
        a = self.amps.reshape((len(self.freqs),) + shape) if self.amps.size else np.zeros((0,) + shape, complex)
        b = other.amps.reshape((len(other.freqs),) + shape) if other.amps.size else np.zeros((0,) + shape, complex)
        return Lines.from_pairs(np.concatenate([self.freqs, other.freqs]), np.concatenate([a, b]), shape)

    def scale(self, vector: np.ndarray) -> "Lines":
        """Scalar signal times a constant vector -> vector signal."""
        return Lines(self.freqs.copy(), np.multiply.outer(self.amps, np.asarray(vector)))

    def times(self, other: "Lines") -> "Lines":
        """Exact product of two scalar signals."""
        return Lines.from_pairs(*self.product_pairs(other))

    def product_pairs(self, other: "Lines") -> tuple[np.ndarray, np.ndarray]:
        """Unmerged (frequencies, amplitudes) of the product with a scalar signal ``other``.

        ``self`` may be scalar or vector-valued; ``other`` is scalar."""
        fa, fb = self.freqs[:, None], other.freqs[None, :]
        shape = self.amps.shape[1:]
        A = self.amps.reshape((len(self.freqs), 1) + shape)
        B = other.amps.reshape((1, len(other.freqs)) + (1,) * len(shape))
        f = np.concatenate([(fa + fb).ravel(), (fa - fb).ravel()])
        a = np.concatenate([(0.5 * A * B).reshape((-1,) + shape), (0.5 * A * np.conj(B)).reshape((-1,) + shape)])
        return f, a

    def derivative(self) -> "Lines":
        w = 2j * np.pi * self.freqs
        return Lines(self.freqs.copy(), self.amps * w.reshape((-1,) + (1,) * (self.amps.ndim - 1)))

    def split_dc(self) -> tuple[np.ndarray, "Lines"]:
        """(DC value, the remaining AC lines)."""
        dc = self.freqs == 0
        shape = self.amps.shape[1:]
        value = self.amps[dc].real.sum(axis=0) if dc.any() else np.zeros(shape)
        return value, Lines(self.freqs[~dc], self.amps[~dc])

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        """Time signal on grid ``t`` [s]: shape (T,) or (n, T)."""
        t = np.asarray(t, float)
        if len(self.freqs) == 0:
            return np.zeros(self.amps.shape[1:] + (len(t),))
        return Phasors(self.freqs, t).evaluate(self.amps)


class Phasors:
    """exp(iωt) of one set of line frequencies on one time grid, in factored form: on a uniform grid
    t_k = t0 + k·dt with k = b·C + c, exp(iω t_k) = exp(iω(t0 + b·C·dt)) · exp(iω·c·dt), an (L, B) block
    table times an (L, C) inner table, B·C ≥ T, B ≈ C ≈ √T.  Each factor is exact to rounding (no
    recurrence), the tables take L·(B + C) numbers instead of L·T, and an evaluation is two real matrix
    products of (r·B, L)·(L, C) — the flops of a full cos/sin table without building it (post-processing
    projects the same spectrum several times: bearings, supports, meshes, foundation)."""

    _CHUNK_BYTES = 64 * 2 ** 20   # the scaled block table (L, rows, B) per chunk of rows

    def __init__(self, freqs: np.ndarray, t: np.ndarray):
        self.freqs = freqs
        f = np.asarray(freqs, float)[:, None]
        t = np.asarray(t, float)
        n = len(t)
        dt = (t[-1] - t[0]) / (n - 1) if n > 1 else 0.0
        if n > 64 and np.abs(t - (t[0] + dt * np.arange(n))).max() <= 1e-9 * dt:
            inner = int(np.ceil(np.sqrt(n)))
            blocks = -(-n // inner)
            self.block = np.exp(2j * np.pi * f * (t[0] + dt * inner * np.arange(blocks))[None, :])
            within = np.exp(2j * np.pi * f * (dt * np.arange(inner))[None, :])
        else:                                               # any grid: one block holding every time
            self.block = np.ones((len(f), 1), complex)
            within = np.exp(2j * np.pi * f * t[None, :])
        self.n_times = n
        self._within_re, self._within_im = np.ascontiguousarray(within.real), np.ascontiguousarray(within.imag)

    def evaluate(self, amps: np.ndarray) -> np.ndarray:
        """Time signal (T,) or (r, T) of amplitudes (L,) or (L, r) on these lines:
        Re Σ_l a_l·blk_lb·in_lc = Re(a·blk)ᵀ·Re in − Im(a·blk)ᵀ·Im in, per chunk of rows."""
        if amps.ndim == 1:
            return self.evaluate(amps[:, None])[0]
        L, r = amps.shape
        B, C = self.block.shape[1], self._within_re.shape[1]
        out = np.empty((r, self.n_times))
        step = max(1, self._CHUNK_BYTES // max(16 * L * B, 1))
        for j0 in range(0, r, step):
            a = amps[:, j0:j0 + step]
            W = (a[:, :, None] * self.block[:, None, :]).reshape(L, -1)           # (L, rows·B)
            Z = W.real.T @ self._within_re - W.imag.T @ self._within_im          # (rows·B, C)
            out[j0:j0 + a.shape[1]] = Z.reshape(a.shape[1], B * C)[:, :self.n_times]
        return out
