"""The finite-length film: dimensionless Reynolds equation by finite differences (used by :mod:`.finite`).

Reynolds equation used (Hamrock, Schmid & Jacobson 2004, *Fundamentals of
Fluid Film Lubrication*, ch. 7), theta from the computation x-axis in the
direction of rotation, journal centre at (e_x, e_y):

    d/dx(h^3 dp/dx) + d/dz(h^3 dp/dz) = 6 mu omega R dh/dx + 12 mu dh/dt
    h = c - e_x cos(theta) - e_y sin(theta),   x = R theta

and the film force on the journal ``F = -int p (cos theta, sin theta) R dtheta dz``.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from gearbox_base.units import ConfigError


class ReynoldsFilm:
    """Dimensionless Reynolds equation on the unwrapped film (half length).

    Scalings: theta (rad), zeta = z/R in [0, L/D] (mid-plane at 0, free edge
    at L/D), H = h/c, P = p c^2 / (mu omega R^2), X = e_x/c, Xd = de_x/dt /(c omega);
    the film force on the journal is F = (mu omega R^4 / c^2) * f.

    Discretisation: nodes theta_i = i dtheta (periodic), zeta_j = j dzeta,
    j = 0..nz-1 unknown, j = nz the ambient edge (P = 0); mid-plane symmetry by
    a half control volume at j = 0, which keeps the matrix symmetric.
    Axial grooves (optional, for validation against grooved-bearing tables) are
    nodes held at P = 0 over the whole length.
    """

    def __init__(self, l_over_d: float, n_theta: int, n_z: int, grooves: Sequence[tuple[float, float]] = ()):
        self.nt, self.nz = int(n_theta), int(n_z)
        self.dth = 2.0 * math.pi / self.nt
        self.dz = float(l_over_d) / self.nz
        self.theta = np.arange(self.nt) * self.dth
        self.cos, self.sin = np.cos(self.theta), np.sin(self.theta)
        fixed_t = np.zeros(self.nt, dtype=bool)
        for centre, width in grooves:
            d = np.angle(np.exp(1j * (self.theta - centre)))
            fixed_t |= np.abs(d) <= 0.5 * width + 1e-9
        self.fixed = np.repeat(fixed_t, self.nz)
        n = self.nt * self.nz
        i, j = np.divmod(np.arange(n), self.nz)
        self.i, self.j = i, j
        self.scale = np.where(j == 0, 0.5, 1.0)  # half control volume on the mid-plane
        ie = (i + 1) % self.nt
        self.k_e = ie * self.nz + j
        up = j + 1 < self.nz
        self.k_n_from = np.flatnonzero(up)
        self.k_n_to = self.k_n_from + 1
        # quadrature: periodic rectangle rule in theta, trapezoid in zeta, x2 for both halves
        w = 2.0 * self.dth * self.dz * self.scale
        self.wc, self.ws = w * self.cos[i], w * self.sin[i]

    def assemble(self, X: float, Y: float, Xd: float, Yd: float):
        th, dth = self.theta, self.dth
        H = 1.0 - X * self.cos - Y * self.sin
        Hp = 1.0 - X * np.cos(th + 0.5 * dth) - Y * np.sin(th + 0.5 * dth)
        Hm = 1.0 - X * np.cos(th - 0.5 * dth) - Y * np.sin(th - 0.5 * dth)
        if np.any(H <= 0.0):
            raise ConfigError("load_N: journal would touch the bearing (eccentricity >= 1)")
        a_e = (Hp**3 / dth**2)[self.i] * self.scale  # link i -> i+1
        a_w = (Hm**3 / dth**2)[self.i] * self.scale
        a_z = (H**3 / self.dz**2)[self.i]
        diag = a_e + a_w + np.where(self.j == 0, a_z, 2.0 * a_z)
        k = np.arange(self.i.size)
        rows = np.concatenate([k, k, self.k_e, self.k_n_from, self.k_n_to])
        cols = np.concatenate([k, self.k_e, k, self.k_n_to, self.k_n_from])
        vals = np.concatenate([diag, -a_e, -a_e, -a_z[self.k_n_from], -a_z[self.k_n_from]])
        A = sp.csr_matrix((vals, (rows, cols)), shape=(k.size, k.size))
        dHdt = -(Xd * self.cos + Yd * self.sin)
        rhs_t = -6.0 * (Hp - Hm) / dth - 12.0 * dHdt
        rhs = rhs_t[self.i] * self.scale
        return A, rhs

    def _solve_on(self, A, rhs, free):
        P = np.zeros(rhs.size)
        idx = np.flatnonzero(free)
        if idx.size:
            sub = A[idx][:, idx].tocsc()
            P[idx] = splu(sub).solve(rhs[idx])
        return P

    def solve(self, X, Y, Xd=0.0, Yd=0.0, cavitation="reynolds", free=None):
        """Pressure field (flat, node k = i*nz + j) and the set of film (non-cavitated) nodes."""
        A, rhs = self.assemble(X, Y, Xd, Yd)
        if cavitation == "gumbel":
            free = ~self.fixed
            P = self._solve_on(A, rhs, free)
            return np.maximum(P, 0.0), P > 0.0
        # Reynolds / Swift-Stieber: P >= 0, A P - rhs >= 0, P (A P - rhs) = 0,
        # primal-dual active set (Hintermueller, Ito & Kunisch 2003, SIAM J. Optim. 13(3)).
        d = A.diagonal()
        if free is None:
            free = (rhs > 0.0) & ~self.fixed
        for _ in range(100):
            P = self._solve_on(A, rhs, free)
            lam = A @ P - rhs
            new = (P - lam / d > 0.0) & ~self.fixed
            if np.array_equal(new, free):
                return np.maximum(P, 0.0), free
            free = new
        raise RuntimeError("Reynolds cavitation (LCP) active-set iteration did not converge")

    def solve_frozen(self, X, Y, Xd, Yd, free):
        """Linear solve with the film/cavitation partition held fixed (for the perturbations)."""
        A, rhs = self.assemble(X, Y, Xd, Yd)
        return self._solve_on(A, rhs, free)

    def force(self, P) -> np.ndarray:
        """Dimensionless film force on the journal, f = -int P (cos, sin) dtheta dzeta."""
        return -np.array([self.wc @ P, self.ws @ P])
