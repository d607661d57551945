"""The time-varying part of :class:`.model.InertialModel` batched on its sparsity pattern (the Exudyn
force evaluates it for a block of steps at once, :class:`mbs.solvers.exudyn_model.OperatorTable`)."""
from __future__ import annotations

import numpy as np


class BatchedOperator:
    """``force(t_b, q, q̇)[:nu] = f[b] − L[b] @ [q[:nu]; q̇[:nu]]`` (no tooth separation) for many instants
    at once, on the sparsity pattern ``pattern`` (flat indices into (nu, 2nu)) of L = [K_u, D_u]."""

    def __init__(self, m):
        """Sparsity of L = [K_u, D_u] and the maps that assemble it, for the model ``m``.  Fixed-frame
        meshes (constant coupling vector, mean stiffness already in Ke) contribute Δk_j(t)·w_j w_jᵀ: a
        product with constant matrices; the carrier-frame meshes (coupling vectors turning with the
        carrier) are outer products of their few non-zero entries."""
        nu, nm = m._nu, len(m.k_mean)
        Mf = m._Mflat                       # (11, (nu + 2nm)·2nu): monomial coefficients
        R = m._Mshape[1]
        nz = np.abs(Mf).sum(axis=0) > 0
        top = np.flatnonzero(nz[:nu * R])      # entries of [KR_in, CR_in]: same place in L
        cols, fixed = [], []
        for j in range(nm):
            rw = (nu + j) * R + np.arange(nu)              # Win row j
            rd = (nu + nm + j) * R + np.arange(nu)         # Wd row j
            cols.append(np.flatnonzero(nz[rw] | nz[rd]))
            fixed.append(not np.any(Mf[1:, rw]) and not np.any(Mf[:, rd]) and m.c_mesh[j] == m.c_const[j])
        fixed = np.array(fixed, bool)
        rot = np.flatnonzero(~fixed)
        fix = np.flatnonzero(fixed)
        P = max((len(cols[j]) for j in rot), default=1)
        cidx = np.zeros((len(rot), P), int)
        cmask = np.zeros((len(rot), P), bool)
        for i, j in enumerate(rot):
            c = cols[j]
            cidx[i, :len(c)] = c
            cmask[i, :len(c)] = True
            cidx[i, len(c):] = c[0] if len(c) else 0
        win_flat = ((nu + rot)[:, None] * R + cidx).ravel()
        wd_flat = ((nu + nm + rot)[:, None] * R + cidx).ravel()
        cm = cmask.ravel()
        ra = np.repeat(cidx[:, :, None], P, axis=2).ravel()
        cb = np.repeat(cidx[:, None, :], P, axis=1).ravel()
        rot_row = np.concatenate([ra, ra])
        rot_col = np.concatenate([cb, nu + cb])
        # constant outer products of the fixed meshes
        Wfix = Mf[0].reshape(m._Mshape)[nu + fix, :nu]                 # (nf, nu)
        Ofix = Wfix[:, :, None] * Wfix[:, None, :]                         # (nf, nu, nu)
        fr, fa, fb = np.nonzero(Ofix)
        fix_pos = fa * (2 * nu) + fb
        pattern = np.unique(np.concatenate([top, fix_pos, rot_row * (2 * nu) + rot_col]))
        npat = len(pattern)
        where = lambda pos: np.searchsorted(pattern, pos)
        # linear features [1, mono (10), Δk of the fixed meshes] -> pattern values
        nF = 11 + len(fix)
        Cf = np.zeros((nF, npat))
        Cf[:11, where(top)] = Mf[:, top]
        np.add.at(Cf, (11 + fr, where(fix_pos)), Ofix[fr, fa, fb])
        prow, pcol = pattern // (2 * nu), pattern % (2 * nu)
        # L·x0 of the linear part, x0 = b6 @ X6: bilinear in (features, b6)
        Cx = np.zeros((nF, 6, nu))
        for k in range(6):
            np.add.at(Cx[:, k, :].T, prow, (Cf * m._X6[k, pcol]).T)
        self.m = m
        self.pattern = pattern
        self._op = dict(pattern=pattern, Cf=Cf, Cx=Cx.reshape(nF * 6, nu), fix=fix, rot=rot, P=P,
                        Wfix=Wfix, win_coef=(Mf[0, win_flat] * cm, np.ascontiguousarray(Mf[1:, win_flat] * cm)),
                        wd_coef=(Mf[0, wd_flat] * cm, np.ascontiguousarray(Mf[1:, wd_flat] * cm)),
                        rot_pat=where(rot_row * (2 * nu) + rot_col), rot_row=rot_row, rot_col=rot_col,
                        cidx=cidx.ravel())

    def values(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(values (B, n_pattern), f (B, nu)) at the times ``t`` (B,) [s]: L[b] on :attr:`pattern` and the
        force vector, with ``force(t_b, q, q̇)[:nu] = f[b] − L[b] @ [q[:nu]; q̇[:nu]]``."""
        m, op = self.m, self._op
        t = np.atleast_1d(np.asarray(t, float))
        B, nu, nm, P = len(t), m._nu, len(m.k_mean), op["P"]
        s, sd = m.kin_array(t)
        th = m.omega * s
        c, sn = np.cos(th), np.sin(th)
        w = m.omega * sd
        one = np.ones(B)
        mono = np.stack([one, c, sn, c * c, c * sn, sn * sn, w * c, w * sn, w * c * c, w * c * sn, w * sn * sn], axis=1)
        b = np.stack([s, c - 1.0, sn, sd, -w * sn, w * c, one, c, sn], axis=1)
        x0 = b[:, :6] @ m._X6
        g = b @ m._G9
        if m._F.size:
            a = np.outer(s, m._F)
            r = np.hstack([np.cos(a), np.sin(a)]) @ m._Zr.T
            k = m.k_mean + r[:, :nm]
            keps = k * r[:, nm:2 * nm] + m.c_mesh * (sd[:, None] * r[:, 2 * nm:])
        else:
            k, keps = np.broadcast_to(m.k_mean, (B, nm)), np.zeros((B, nm))
        ku = k - m.k_const
        fix, rot = op["fix"], op["rot"]
        F = np.hstack([mono, ku[:, fix]])
        vals = F @ op["Cf"]
        Lx0 = (F[:, :, None] * b[:, None, :6]).reshape(B, -1) @ op["Cx"]
        wk = keps[:, fix] @ op["Wfix"]
        if len(rot):
            c0, c1 = op["win_coef"]
            win = (c0 + mono[:, 1:] @ c1).reshape(B, len(rot), P)
            c0, c1 = op["wd_coef"]
            wd = (c0 + mono[:, 1:] @ c1).reshape(B, len(rot), P)
            kr = ku[:, rot][:, :, None]
            cr = (m.c_mesh - m.c_const)[rot][None, :, None]
            EK = win[:, :, :, None] * (kr * win + cr * wd)[:, :, None, :]
            ED = cr[..., None] * win[:, :, :, None] * win[:, :, None, :]
            src = np.hstack([EK.reshape(B, -1), ED.reshape(B, -1)])
            vals += _batched_bincount(op["rot_pat"], src, len(op["pattern"]))
            Lx0 += _batched_bincount(op["rot_row"], src * x0[:, op["rot_col"]], nu)
            wk += _batched_bincount(op["cidx"], (win * keps[:, rot][:, :, None]).reshape(B, -1), nu)
        return vals, g - wk + Lx0


def _batched_bincount(idx: np.ndarray, w: np.ndarray, n: int) -> np.ndarray:
    """out[b, k] = Σ_{i: idx[i] = k} w[b, i] for every row b (one bincount for the batch)."""
    B = w.shape[0]
    full = (idx[None, :] + n * np.arange(B)[:, None]).ravel()
    return np.bincount(full, weights=w.ravel(), minlength=B * n).reshape(B, n)
