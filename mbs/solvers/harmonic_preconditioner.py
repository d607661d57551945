"""The bearing-law preconditioner of the harmonic balance (:mod:`.harmonic`): the carrier-angle
periodic part of the bearing law solved exactly on a frozen line set."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class FramePreconditioner:
    """M = I − P_f G: the bearing law's periodic part (strong: its fixed-point map alone has spectral radius
    ~1.3 on the reduced default) solved exactly on the frozen line set, so that only the mesh stiffness
    fluctuation (~0.06) is iterated.  P_f reads and loads only the frame-coupled coordinates ``ef`` (the
    carrier, its bore interfaces, the differential ring: ~12); on them M is one sparse real matrix whose
    blocks couple each line to its fH, 2fH neighbours in the set, factored once (SuperLU)."""

    def __init__(self, op, G: np.ndarray):
        t = op.t
        touched = np.zeros(t.m, bool)
        for _, K, C in t.bearing:
            for A in (K, C):
                nz = A != 0
                touched |= nz.any(axis=0) | nz.any(axis=1)
        self.ef = ef = np.flatnonzero(touched)
        self.op, self.G = op, G
        L, mf = len(op.keys), len(ef)
        self.L, self.mf = L, mf
        if not mf or not op.bear:
            self.lu = None
            return
        Gff = G[:, ef][:, :, ef]
        rows, cols, vals = [], [], []
        N = L * mf
        blk = np.arange(mf)
        for g, (A, B, sgn), w in op.bear:
            src, dst, cj = g["src"], g["dst"], g["conj"]
            if not len(src):
                continue
            Af, Bf = A[np.ix_(ef, ef)], B[np.ix_(ef, ef)]
            C = -0.5 * (Af[None] + 1j * sgn * w[src][:, None, None] * Bf[None])        # (k, mf, mf)
            Gs = np.where(cj[:, None, None], np.conj(Gff[src]), Gff[src])
            Q = C @ Gs                                                                # block dst <- src
            r = (dst[:, None, None] * mf + blk[None, :, None]) + np.zeros((1, 1, mf), int)
            c = (src[:, None, None] * mf + blk[None, None, :]) + np.zeros((1, mf, 1), int)
            s = np.where(cj, -1.0, 1.0)[:, None, None]
            keep_im = ~op.dc[dst][:, None, None] & np.ones((1, mf, mf), bool)        # DC outputs: real part only
            # real formulation: [Re; Im] rows, [Re; Im] columns
            for (ro, co, v) in ((r, c, Q.real), (r, c + N, -s * Q.imag), (r + N, c, Q.imag), (r + N, c + N, s * Q.real)):
                sel = np.ones_like(v, bool) if ro is r else keep_im
                rows.append(ro[sel]), cols.append(co[sel]), vals.append(v[sel])
        T = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(2 * N, 2 * N))
        self.lu = spla.splu((sp.identity(2 * N, format="csc") - T).tocsc())
        self._Gfo = G[:, ef][:, :, np.setdiff1d(np.arange(t.m), ef)]
        self._other = np.setdiff1d(np.arange(t.m), ef)

    def solve(self, r: np.ndarray) -> np.ndarray:
        """y with M y = r (L, m)."""
        if self.lu is None:
            return r
        ef, o = self.ef, self._other
        y = r.copy()
        # P_f of the part G_fo y_o that the other coordinates feed into the frame coordinates
        XE = np.zeros_like(r)
        XE[:, ef] = (self._Gfo @ r[:, o][..., None])[..., 0]
        rhs = r[:, ef] + self.op.apply_bearings(XE)[:, ef]
        v = self.lu.solve(np.concatenate([rhs.real.ravel(), rhs.imag.ravel()]))
        N = self.L * self.mf
        y[:, ef] = (v[:N] + 1j * v[N:]).reshape(self.L, self.mf)
        return y
