"""Finite-length theory: the isoviscous, incompressible Reynolds equation on the unwrapped 360° film.

Second-order central finite differences (conservative form, mid-plane symmetry: only half the
length is solved, :class:`.film.ReynoldsFilm`), cavitation by the Reynolds / Swift-Stieber
condition (p >= 0 with complementarity, solved as a linear complementarity problem by a primal-dual
active-set method with sparse direct solves) or by the Gümbel / half-Sommerfeld condition (linear
solve, negative pressures clipped).  The static equilibrium is found by a bracketed root find on
the eccentricity (the 360° bearing is rotationally symmetric, so the attitude follows from the
force direction); the 8 coefficients come from central differences of the film force with respect
to journal position and journal velocity (the squeeze term ``12 dh/dt`` of the Reynolds equation),
with the cavitation boundary frozen at its static position (with p = dp/dn = 0 on the free boundary
its motion does not enter the first-order force).

Accuracy and validation (tests/test_bearings.py): the solver reproduces the Lund & Thomsen (1978)
tables of the two-axial-groove bearing (L/D = 0.5 and 1, eps = 0.15-0.66, run through the same
solver with the two 20° grooves held at ambient pressure) within 5 % on every coefficient, tends to
Ocvirk for L/D <= 0.25 and to the long (Sommerfeld) bearing for large L/D.  Grid error of the
default grid :data:`DEFAULT_GRID` is about 1 % for eps < 0.85 and up to 4 % at eps = 0.95 (pass a
finer ``grid`` there).
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.optimize import brentq, root

from gearbox_base.frames import rot
from gearbox_base.units import ConfigError

from .film import ReynoldsFilm
from .geometry import MAX_ECCENTRICITY, MIN_ECCENTRICITY, DimensionlessCoefficients
from .short import short_eccentricity

CAVITATION_MODELS = ("reynolds", "gumbel")
#: default finite-difference grid: (nodes around 360°, nodes over the half length)
DEFAULT_GRID = (90, 12)


def finite_bearing(sommerfeld: float, l_over_d: float, *, cavitation: str, grid: tuple[int, int] | None,
                   axial_grooves: Sequence[tuple[float, float]] | None) -> DimensionlessCoefficients:
    """Dimensionless coefficients of the finite bearing (a bearing theory of :data:`mbs.bearings.THEORIES`).

    ``sommerfeld`` S (-) and ``l_over_d`` L/D (-) are already checked > 0; ``cavitation`` one of
    :data:`CAVITATION_MODELS`; ``grid`` (nodes around 360°, nodes over the half length), default
    :data:`DEFAULT_GRID`; ``axial_grooves`` (centre_rad, width_rad) held at ambient pressure.
    """
    if cavitation not in CAVITATION_MODELS:
        raise ConfigError(f"cavitation: must be one of {CAVITATION_MODELS}, got {cavitation!r}")
    nt, nz = DEFAULT_GRID if grid is None else (int(grid[0]), int(grid[1]))
    if nt < 16 or nz < 3:
        raise ConfigError(f"grid: need at least (16, 3) nodes (circumference, half length), got {grid!r}")
    eps, att, k, b = _finite_dimensionless(sommerfeld, l_over_d, cavitation, (nt, nz), tuple(axial_grooves or ()))
    return DimensionlessCoefficients(eps, att, k, b, sommerfeld)


def _finite_dimensionless(
    sommerfeld: float,
    l_over_d: float,
    cavitation: str,
    grid: tuple[int, int],
    grooves: Sequence[tuple[float, float]] = (),
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """eps, attitude, k, b (load frame) of the finite bearing at Sommerfeld number S."""
    film = ReynoldsFilm(l_over_d, grid[0], grid[1], grooves)
    # dimensionless load: W c^2 / (mu omega R^4) = 2 (L/D) / (pi S)
    w_bar = 2.0 * l_over_d / (math.pi * sommerfeld)
    state = {"free": None}

    def film_force(X, Y):
        # each solve starts its active-set iteration from the last cavitation partition
        P, free = film.solve(X, Y, cavitation=cavitation, free=state["free"])
        state["free"] = free
        return film.force(P), free

    if not grooves:
        X, Y, attitude, to_load, free = _plain_equilibrium(film_force, sommerfeld, l_over_d, w_bar)
        eps = X
    else:
        X, Y, attitude, to_load, free = _grooved_equilibrium(film_force, sommerfeld, l_over_d, cavitation, grid,
                                                             w_bar)
        eps = math.hypot(X, Y)
    dfdq, dfdv = _film_derivatives(film, X, Y, eps, free, cavitation)
    k = -to_load @ dfdq @ to_load.T / w_bar
    b = -to_load @ dfdv @ to_load.T / w_bar
    return eps, attitude, k, b


def _plain_equilibrium(film_force, sommerfeld: float, l_over_d: float, w_bar: float):
    """(X, Y, attitude, line-of-centres -> load frame rotation, film nodes) of the 360° plain bearing:
    rotationally symmetric, so solved along the line of centres (the computation x-axis)."""
    memo = {}

    def g(eps):      # memoised: brentq re-evaluates the bracket ends
        if eps not in memo:
            f, _ = film_force(eps, 0.0)
            memo[eps] = math.log(math.hypot(*f) / w_bar)
        return memo[eps]

    # bracket around the short-bearing eccentricity first: the film solves at the extreme
    # eccentricities (slow cavitation iterations) cost as much as the whole root search
    e_s = short_eccentricity(sommerfeld, l_over_d)
    lo, hi = max(MIN_ECCENTRICITY, 0.5 * e_s), min(MAX_ECCENTRICITY, e_s + 0.5 * (1.0 - e_s))
    if not (g(lo) < 0.0 < g(hi)):
        lo, hi = MIN_ECCENTRICITY, MAX_ECCENTRICITY
        if g(hi) < 0.0:
            raise ConfigError(
                f"load_N: too large for the film, eccentricity ratio would exceed {MAX_ECCENTRICITY} (S = {sommerfeld:.3g})"
            )
        if g(lo) > 0.0:
            raise ConfigError(f"load_N: too small, eccentricity ratio below {MIN_ECCENTRICITY} (S = {sommerfeld:.3g})")
    eps = brentq(g, lo, hi, xtol=1e-10, rtol=1e-10)
    X, Y = eps, 0.0
    f, free = film_force(X, Y)
    # load direction = -f; line of centres = computation x-axis
    attitude = -math.atan2(-f[1], -f[0])
    return X, Y, attitude, rot(attitude), free


def _grooved_equilibrium(film_force, sommerfeld: float, l_over_d: float, cavitation: str, grid, w_bar: float):
    """(X, Y, attitude, identity, film nodes) of a grooved bearing (validation only): the 2-D equilibrium
    in the load frame, started from the plain bearing's."""
    e0, a0, _, _ = _finite_dimensionless(sommerfeld, l_over_d, cavitation, grid)

    def resid(q):
        f, _ = film_force(q[0], q[1])
        return (f + np.array([w_bar, 0.0])) / w_bar

    sol = root(resid, [e0 * math.cos(a0), e0 * math.sin(a0)], method="hybr", options={"xtol": 1e-11})
    if not sol.success or np.max(np.abs(sol.fun)) > 1e-7:
        raise RuntimeError(f"grooved-bearing equilibrium did not converge: {sol.message}")
    X, Y = sol.x
    f, free = film_force(X, Y)
    return X, Y, math.atan2(Y, X), np.eye(2), free


def _film_derivatives(film: ReynoldsFilm, X: float, Y: float, eps: float, free, cavitation: str):
    """(∂f/∂(X, Y), ∂f/∂(Ẋ, Ẏ)) of the dimensionless film force by central differences.

    Reynolds: cavitation partition frozen at the static one (exact first-order derivative, since
    p = dp/dn = 0 on the free boundary).  Gümbel: the uncavitated field is perturbed and clipped
    again (p = 0 on the clip line, so its motion is second order)."""
    if cavitation == "gumbel":
        def perturbed(Xp, Yp, Xd, Yd):
            return film.force(film.solve(Xp, Yp, Xd, Yd, cavitation="gumbel")[0])
    else:
        def perturbed(Xp, Yp, Xd, Yd):
            return film.force(film.solve_frozen(Xp, Yp, Xd, Yd, free))

    dx = 1e-5 * (1.0 - eps)
    dv = 1e-3
    dfdq = np.zeros((2, 2))
    dfdv = np.zeros((2, 2))
    for m in range(2):
        ex, ey = (1.0, 0.0) if m == 0 else (0.0, 1.0)
        dfdq[:, m] = (perturbed(X + dx * ex, Y + dx * ey, 0.0, 0.0) - perturbed(X - dx * ex, Y - dx * ey, 0.0, 0.0)) / (2 * dx)
        dfdv[:, m] = (perturbed(X, Y, dv * ex, dv * ey) - perturbed(X, Y, -dv * ex, -dv * ey)) / (2 * dv)
    return dfdq, dfdv
