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
        if len(self.freqs) == 0:
            shape = self.amps.shape[1:]
            return np.zeros(shape + (len(t),))
        t = np.asarray(t, float)
        out = np.empty(self.amps.shape[1:] + (len(t),))
        # time chunks keep the (L, chunk) cos/sin tables near 32 MB whatever the line count
        chunk = max(256, int(2 ** 22 // max(len(self.freqs), 1)))
        for s0 in range(0, len(t), chunk):
            out[..., s0:s0 + chunk] = Phasors(self.freqs, t[s0:s0 + chunk]).evaluate(self.amps)
        return out


class Phasors:
    """cos/sin tables of one set of line frequencies on one time grid: every evaluation of
    amplitudes on those lines is then two matrix products, no trigonometry (post-processing
    projects the same spectrum several times: bearings, supports, meshes, foundation)."""

    def __init__(self, freqs: np.ndarray, t: np.ndarray):
        arg = 2 * np.pi * np.outer(freqs, np.asarray(t, float))
        self.freqs = freqs
        self.cos, self.sin = np.cos(arg), np.sin(arg)

    @staticmethod
    def nbytes(n_lines: int, n_times: int) -> int:
        return 16 * n_lines * n_times

    def evaluate(self, amps: np.ndarray) -> np.ndarray:
        """Time signal (T,) or (r, T) of amplitudes (L,) or (L, r) on these lines:
        Re(a·e^{iωt}) = Re a·cos − Im a·sin, two real products instead of one complex one."""
        if amps.ndim == 1:
            return amps.real @ self.cos - amps.imag @ self.sin
        return amps.real.T @ self.cos - amps.imag.T @ self.sin

