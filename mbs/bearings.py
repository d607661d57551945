"""Linearised dynamic coefficients of plain hydrodynamic journal bearings.

Conventions (the whole module, and everything it returns)
---------------------------------------------------------
* The caller works in a 2-D frame with axes 1, 2, right-handed in the bearing
  plane: a positive rotation turns axis 1 towards axis 2.
* ``load_N`` (shape (2,), N) is the static load the housing must carry, i.e.
  the external force pushing the journal, in the caller's frame.  At
  equilibrium the oil-film force on the journal is ``-load_N``.
* ``speed_rad_s`` is the journal angular speed relative to the housing, signed
  in the same sense (negative = rotation from axis 2 to axis 1).  A negative
  speed is handled by mirroring axis 2, solving with positive rotation and
  mirroring back.
* The returned ``K`` (N/m) and ``C`` (N·s/m) are 2x2 in the caller's frame such
  that the oil-film force ON THE JOURNAL is ``f = -K u - C u_dot``, with ``u``
  the journal displacement relative to the housing from the static
  equilibrium, in the caller's frame (``K[i, j] = -df_i/du_j``).
* Internally everything is solved in the load-aligned frame ``x`` = load
  direction, ``y`` = ``x`` turned by +90° in the direction of rotation (the
  frame of Lund & Thomsen 1978 and Someya 1989), and rotated to the caller's
  frame at the end.
* Dimensionless groups (Lund & Thomsen 1978; Someya 1989):
  Sommerfeld number ``S = mu*N*L*D/W*(R/c)**2`` with ``N = |omega|/(2*pi)``
  in rev/s and ``W = |load_N|``; stiffness ``k = K*c/W``; damping
  ``b = C*c*|omega|/W``; eccentricity ratio ``eps = e/c``; attitude angle =
  angle from the load line to the line of centres (bearing centre -> journal
  centre), positive in the direction of rotation, so always in (0, pi/2].

Theories
--------
``"short"``
    Ocvirk short-bearing closed form with the half-Sommerfeld (pi-film)
    condition, Friswell, Penny, Garvey & Lees (2010), *Dynamics of Rotating
    Machines*, CUP, sect. 5.5, p. 177 (formulas restated in
    ``/work/shared/reference/fe-bearing-notes.md``).  Poor for L/D >= 0.5.
``"finite"``
    Finite-length isoviscous, incompressible Reynolds equation on the
    unwrapped 360° film, second-order central finite differences (conservative
    form, mid-plane symmetry: only half the length is solved), cavitation by
    the Reynolds / Swift-Stieber condition (p >= 0 with complementarity,
    solved as a linear complementarity problem by a primal-dual active-set
    method with sparse direct solves) or by the Gümbel / half-Sommerfeld
    condition (linear solve, negative pressures clipped).  The static
    equilibrium is found by a bracketed root find on the eccentricity (the
    360° bearing is rotationally symmetric, so the attitude follows from the
    force direction); the 8 coefficients come from central differences of the
    film force with respect to journal position and journal velocity (the
    squeeze term ``12 dh/dt`` of the Reynolds equation), with the cavitation
    boundary frozen at its static position (with p = dp/dn = 0 on the free
    boundary its motion does not enter the first-order force).

Accuracy and validation (tests/test_bearings.py): the finite solver
reproduces the Lund & Thomsen (1978) tables of the two-axial-groove bearing
(L/D = 0.5 and 1, eps = 0.15-0.66, run through the same solver with the two
20° grooves held at ambient pressure) within 5 % on every coefficient, tends
to Ocvirk for L/D <= 0.25 and to the long (Sommerfeld) bearing for large L/D.
Grid error of the default grid :data:`DEFAULT_GRID` is about 1 % for
eps < 0.85 and up to 4 % at eps = 0.95 (pass a finer ``grid`` there).

Reynolds equation used (Hamrock, Schmid & Jacobson 2004, *Fundamentals of
Fluid Film Lubrication*, ch. 7), theta from the computation x-axis in the
direction of rotation, journal centre at (e_x, e_y):

    d/dx(h^3 dp/dx) + d/dz(h^3 dp/dz) = 6 mu omega R dh/dx + 12 mu dh/dt
    h = c - e_x cos(theta) - e_y sin(theta),   x = R theta

and the film force on the journal ``F = -int p (cos theta, sin theta) R dtheta dz``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np
import scipy.sparse as sp
from scipy.optimize import brentq, root
from scipy.sparse.linalg import splu

from mbs.oil import oil_viscosity
from mbs.units import ConfigError

__all__ = [
    "JournalBearingGeometry",
    "BearingCoefficients",
    "DimensionlessCoefficients",
    "bearing_coefficients",
    "dimensionless_coefficients",
    "oil_viscosity",
]

THEORIES = ("short", "finite")
CAVITATION_MODELS = ("reynolds", "gumbel")
#: default finite-difference grid: (nodes around 360°, nodes over the half length)
DEFAULT_GRID = (90, 12)
#: eccentricity ratio above which the load is rejected as beyond film capacity
MAX_ECCENTRICITY = 0.99
_MIN_ECCENTRICITY = 1e-6


# ---------------------------------------------------------------------------
# validation helpers
# ---------------------------------------------------------------------------
def _positive(value, name: str, unit: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected a finite number > 0 {unit}, got {value!r}") from None
    if not math.isfinite(x) or x <= 0.0:
        raise ConfigError(f"{name}: must be a finite number > 0 {unit}, got {value!r}")
    return x


def _rot(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


# ---------------------------------------------------------------------------
# public data types
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class JournalBearingGeometry:
    """Geometry of a plain 360° journal bearing.

    Parameters
    ----------
    diameter_m : float
        Journal diameter D, m (> 0).
    length_m : float
        Bearing (land) length L, m (> 0).
    radial_clearance_m : float
        Radial clearance c = R_bearing - R_journal, m, in (0, D/2).
    """

    diameter_m: float
    length_m: float
    radial_clearance_m: float

    def __post_init__(self) -> None:
        d = _positive(self.diameter_m, "diameter_m", "m")
        _positive(self.length_m, "length_m", "m")
        c = _positive(self.radial_clearance_m, "radial_clearance_m", "m")
        if c >= 0.5 * d:
            raise ConfigError(
                f"radial_clearance_m: must be in (0, D/2 = {0.5 * d:g}) m, got {self.radial_clearance_m!r}"
            )

    @property
    def radius_m(self) -> float:
        """Journal radius R = D/2, m."""
        return 0.5 * float(self.diameter_m)

    @property
    def l_over_d(self) -> float:
        """Length-to-diameter ratio L/D (-)."""
        return float(self.length_m) / float(self.diameter_m)


@dataclass(frozen=True)
class BearingCoefficients:
    """Linearised oil-film coefficients at the static equilibrium.

    Attributes
    ----------
    K : numpy.ndarray
        2x2 stiffness, N/m, caller's frame: film force on the journal
        ``f = -K u - C u_dot``.
    C : numpy.ndarray
        2x2 damping, N·s/m, same frame.
    eccentricity : float
        eps = e/c at the static equilibrium (-).
    attitude_rad : float
        Angle from the load line to the line of centres, rad, measured in the
        direction of rotation (in (0, pi/2] for a plain bearing).
    sommerfeld : float
        S = mu*N*L*D/W*(R/c)^2, N = |omega|/(2 pi) in rev/s, W = |load| (-).
    theory : str
        ``"short"`` or ``"finite"``.
    """

    K: np.ndarray
    C: np.ndarray
    eccentricity: float
    attitude_rad: float
    sommerfeld: float
    theory: str

    def __post_init__(self) -> None:
        for name in ("K", "C"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)


class DimensionlessCoefficients(NamedTuple):
    """Dimensionless solution in the load frame (x = load, y = x + 90° in rotation sense).

    ``k = K c / W`` and ``b = C c omega / W`` (2x2, indices (x, y)), ``eccentricity``
    = e/c, ``attitude_rad`` from the load line to the line of centres in the
    rotation sense, ``sommerfeld`` S = mu N L D / W (R/c)^2.
    """

    eccentricity: float
    attitude_rad: float
    k: np.ndarray
    b: np.ndarray
    sommerfeld: float


# ---------------------------------------------------------------------------
# short bearing (Ocvirk), Friswell et al. (2010) p. 177
# ---------------------------------------------------------------------------
def _short_load_parameter(eps: float) -> float:
    """Ocvirk load parameter Ss = D omega mu L^3 / (8 W c^2) as a function of eps.

    Friswell et al. (2010), eq. (5.66): Ss = (1-eps^2)^2 / (eps sqrt(16 eps^2 + pi^2 (1-eps^2))).
    """
    e2 = eps * eps
    return (1.0 - e2) ** 2 / (eps * math.sqrt(16.0 * e2 + math.pi**2 * (1.0 - e2)))


def _short_eccentricity(sommerfeld: float, l_over_d: float) -> float:
    # Ss = S * pi * (L/D)^2 (both definitions contain mu, omega, L, D, W, c).
    target = sommerfeld * math.pi * l_over_d**2
    lo, hi = 1e-12, 1.0 - 1e-12
    if _short_load_parameter(MAX_ECCENTRICITY) > target:
        raise ConfigError(
            f"load_N: too large for the film, eccentricity ratio would exceed {MAX_ECCENTRICITY} "
            f"(S = {sommerfeld:.3g}); need S >= {_short_load_parameter(MAX_ECCENTRICITY) / (math.pi * l_over_d**2):.3g}"
        )
    return brentq(lambda e: math.log(_short_load_parameter(e) / target), lo, hi, xtol=1e-14, rtol=1e-13)


def _short_dimensionless(eps: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Attitude, k, b of the Ocvirk bearing in the load frame (x = load, y = +90° rotation sense).

    Friswell et al. (2010) p. 177 give a (stiffness) and b (damping) in (u, v),
    u horizontal, v along the load, rotation from u to v, so u = -y and v = x:
    k_load = T^T a T with T = [[0, -1], [1, 0]].
    """
    e2 = eps * eps
    pi2 = math.pi**2
    s = math.sqrt(1.0 - e2)
    h0 = (pi2 * (1.0 - e2) + 16.0 * e2) ** -1.5
    a_uu = 4.0 * h0 * (pi2 * (2.0 - e2) + 16.0 * e2)
    a_uv = math.pi * h0 * (pi2 * (1.0 - e2) ** 2 - 16.0 * e2 * e2) / (eps * s)
    a_vu = -math.pi * h0 * (pi2 * (1.0 - e2) * (1.0 + 2.0 * e2) + 32.0 * e2 * (1.0 + e2)) / (eps * s)
    a_vv = 4.0 * h0 * (pi2 * (1.0 + 2.0 * e2) + 32.0 * e2 * (1.0 + e2) / (1.0 - e2))
    b_uu = 2.0 * math.pi * h0 * s * (pi2 * (1.0 + 2.0 * e2) - 16.0 * e2) / eps
    b_uv = -8.0 * h0 * (pi2 * (1.0 + 2.0 * e2) - 16.0 * e2)
    b_vv = 2.0 * math.pi * h0 * (pi2 * (1.0 - e2) ** 2 + 48.0 * e2) / (eps * s)
    a = np.array([[a_uu, a_uv], [a_vu, a_vv]])
    b = np.array([[b_uu, b_uv], [b_uv, b_vv]])
    t = np.array([[0.0, -1.0], [1.0, 0.0]])
    attitude = math.atan2(math.pi * s, 4.0 * eps)  # tan(phi) = pi sqrt(1-eps^2) / (4 eps)
    return attitude, t.T @ a @ t, t.T @ b @ t


# ---------------------------------------------------------------------------
# finite bearing: Reynolds equation by finite differences
# ---------------------------------------------------------------------------
class _Film:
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


def _finite_dimensionless(
    sommerfeld: float,
    l_over_d: float,
    cavitation: str,
    grid: tuple[int, int],
    grooves: Sequence[tuple[float, float]] = (),
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """eps, attitude, k, b (load frame) of the finite bearing at Sommerfeld number S."""
    film = _Film(l_over_d, grid[0], grid[1], grooves)
    # dimensionless load: W c^2 / (mu omega R^4) = 2 (L/D) / (pi S)
    w_bar = 2.0 * l_over_d / (math.pi * sommerfeld)
    state = {"free": None}

    def film_force(X, Y):
        P, free = film.solve(X, Y, cavitation=cavitation, free=state["free"])
        state["free"] = free
        return film.force(P), free

    if not grooves:
        # 360° plain bearing: rotationally symmetric, solve along the line of centres.
        memo = {}

        def g(eps):      # memoised: brentq re-evaluates the bracket ends
            if eps not in memo:
                f, _ = film_force(eps, 0.0)
                memo[eps] = math.log(math.hypot(*f) / w_bar)
            return memo[eps]

        # bracket around the short-bearing eccentricity first: the film solves at the extreme
        # eccentricities (slow cavitation iterations) cost as much as the whole root search
        e_s = _short_eccentricity(sommerfeld, l_over_d)
        lo, hi = max(_MIN_ECCENTRICITY, 0.5 * e_s), min(MAX_ECCENTRICITY, e_s + 0.5 * (1.0 - e_s))
        if not (g(lo) < 0.0 < g(hi)):
            lo, hi = _MIN_ECCENTRICITY, MAX_ECCENTRICITY
            if g(hi) < 0.0:
                raise ConfigError(
                    f"load_N: too large for the film, eccentricity ratio would exceed {MAX_ECCENTRICITY} (S = {sommerfeld:.3g})"
                )
            if g(lo) > 0.0:
                raise ConfigError(f"load_N: too small, eccentricity ratio below {_MIN_ECCENTRICITY} (S = {sommerfeld:.3g})")
        eps = brentq(g, lo, hi, xtol=1e-10, rtol=1e-10)
        X, Y = eps, 0.0
        f, free = film_force(X, Y)
        # load direction = -f; line of centres = computation x-axis
        attitude = -math.atan2(-f[1], -f[0])
        to_load = _rot(attitude)  # components in line-of-centres frame -> load frame
    else:
        # grooved bearing (validation only): 2-D equilibrium in the load frame.
        e0, a0, _, _ = _finite_dimensionless(sommerfeld, l_over_d, cavitation, grid)
        def resid(q):
            f, _ = film_force(q[0], q[1])
            return (f + np.array([w_bar, 0.0])) / w_bar

        sol = root(resid, [e0 * math.cos(a0), e0 * math.sin(a0)], method="hybr", options={"xtol": 1e-11})
        if not sol.success or np.max(np.abs(sol.fun)) > 1e-7:
            raise RuntimeError(f"grooved-bearing equilibrium did not converge: {sol.message}")
        X, Y = sol.x
        f, free = film_force(X, Y)
        eps = math.hypot(X, Y)
        attitude = math.atan2(Y, X)
        to_load = np.eye(2)

    # Perturbations (central differences).  Reynolds: cavitation partition
    # frozen at the static one (exact first-order derivative, since p = dp/dn = 0
    # on the free boundary).  Guembel: the uncavitated field is perturbed and
    # clipped again (p = 0 on the clip line, so its motion is second order).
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
    k = -to_load @ dfdq @ to_load.T / w_bar
    b = -to_load @ dfdv @ to_load.T / w_bar
    return eps, attitude, k, b


def dimensionless_coefficients(
    sommerfeld: float,
    l_over_d: float,
    theory: str = "finite",
    *,
    cavitation: str = "reynolds",
    grid: tuple[int, int] | None = None,
    axial_grooves: Sequence[tuple[float, float]] | None = None,
) -> DimensionlessCoefficients:
    """Dimensionless coefficients versus Sommerfeld number, in the load frame.

    Parameters
    ----------
    sommerfeld : float
        S = mu N L D / W (R/c)^2 (-), N in rev/s; > 0.
    l_over_d : float
        Length-to-diameter ratio L/D (-), > 0.
    theory : {"finite", "short"}
        Finite-length Reynolds solution or Ocvirk short bearing.
    cavitation : {"reynolds", "gumbel"}
        Finite theory only: Swift-Stieber (LCP) or half-Sommerfeld (clip p < 0).
    grid : (int, int), optional
        Finite theory only: nodes around the circumference and over the half
        length; default :data:`DEFAULT_GRID`.
    axial_grooves : sequence of (centre_rad, width_rad), optional
        Finite theory only: ambient-pressure axial grooves, angles measured
        from the load direction in the direction of rotation.  Used to check
        the solver against published tables of two-axial-groove bearings; a
        plain 360° bearing has none (default).

    Returns
    -------
    DimensionlessCoefficients
        eps, attitude (rad), k = K c / W, b = C c omega / W in the load frame
        (x along the load, y = x + 90° in the direction of rotation).
    """
    s = _positive(sommerfeld, "sommerfeld", "(-)")
    ld = _positive(l_over_d, "l_over_d", "(-)")
    if theory not in THEORIES:
        raise ConfigError(f"theory: must be one of {THEORIES}, got {theory!r}")
    if theory == "short":
        eps = _short_eccentricity(s, ld)
        att, k, b = _short_dimensionless(eps)
        return DimensionlessCoefficients(eps, att, k, b, s)
    if cavitation not in CAVITATION_MODELS:
        raise ConfigError(f"cavitation: must be one of {CAVITATION_MODELS}, got {cavitation!r}")
    nt, nz = DEFAULT_GRID if grid is None else (int(grid[0]), int(grid[1]))
    if nt < 16 or nz < 3:
        raise ConfigError(f"grid: need at least (16, 3) nodes (circumference, half length), got {grid!r}")
    eps, att, k, b = _finite_dimensionless(s, ld, cavitation, (nt, nz), tuple(axial_grooves or ()))
    return DimensionlessCoefficients(eps, att, k, b, s)


def bearing_coefficients(
    load_N,
    speed_rad_s: float,
    viscosity_Pa_s: float,
    geometry: JournalBearingGeometry,
    theory: str = "finite",
    *,
    cavitation: str = "reynolds",
    grid: tuple[int, int] | None = None,
) -> BearingCoefficients:
    """The 8 linearised coefficients of a plain 360° journal bearing.

    Parameters
    ----------
    load_N : array_like, shape (2,)
        Static load the housing carries (external force pushing the journal),
        N, caller's frame (axes 1, 2).  Non-zero.
    speed_rad_s : float
        Journal angular speed relative to the housing, rad/s, signed (positive
        = rotation from axis 1 to axis 2).  Non-zero.
    viscosity_Pa_s : float
        Dynamic viscosity of the oil at the film temperature, Pa·s (> 0); see
        :func:`oil_viscosity`.
    geometry : JournalBearingGeometry
        D, L, c in m.
    theory : {"finite", "short"}
        Finite-length Reynolds solution (default) or Ocvirk short bearing.
    cavitation : {"reynolds", "gumbel"}
        Finite theory: Swift-Stieber (default) or half-Sommerfeld.
    grid : (int, int), optional
        Finite theory: (nodes around 360°, nodes over the half length).

    Returns
    -------
    BearingCoefficients
        K (N/m), C (N·s/m) in the caller's frame with film force on the
        journal ``f = -K u - C u_dot``; eccentricity, attitude (rad, from the
        load line in the rotation sense), Sommerfeld number
        ``S = mu N L D / W (R/c)^2`` (N = |omega|/2pi rev/s), theory.

    Raises
    ------
    mbs.units.ConfigError
        Bad argument (non-finite, zero load or speed, non-positive viscosity,
        unknown theory) or a load beyond the film capacity (eps > 0.99).
    """
    if not isinstance(geometry, JournalBearingGeometry):
        raise ConfigError(f"geometry: expected a JournalBearingGeometry, got {type(geometry).__name__}")
    try:
        load = np.asarray(load_N, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"load_N: expected a 2-vector of finite forces in N, got {load_N!r}") from None
    if load.shape != (2,) or not np.all(np.isfinite(load)):
        raise ConfigError(f"load_N: expected a 2-vector of finite forces in N, got {load_N!r}")
    w = float(math.hypot(load[0], load[1]))
    if w <= 0.0:
        raise ConfigError("load_N: must be non-zero (|load| > 0 N), got (0, 0)")
    try:
        omega_signed = float(speed_rad_s)
    except (TypeError, ValueError):
        raise ConfigError(f"speed_rad_s: expected a finite non-zero number in rad/s, got {speed_rad_s!r}") from None
    if not math.isfinite(omega_signed) or omega_signed == 0.0:
        raise ConfigError(f"speed_rad_s: must be finite and non-zero rad/s, got {speed_rad_s!r}")
    mu = _positive(viscosity_Pa_s, "viscosity_Pa_s", "Pa*s")
    if theory not in THEORIES:
        raise ConfigError(f"theory: must be one of {THEORIES}, got {theory!r}")

    omega = abs(omega_signed)
    mirror = np.diag([1.0, 1.0 if omega_signed > 0.0 else -1.0])
    load_m = mirror @ load  # frame in which the rotation is positive
    alpha = math.atan2(load_m[1], load_m[0])
    d, l, c = float(geometry.diameter_m), float(geometry.length_m), float(geometry.radial_clearance_m)
    r = 0.5 * d
    sommerfeld = mu * (omega / (2.0 * math.pi)) * l * d / w * (r / c) ** 2
    sol = dimensionless_coefficients(sommerfeld, l / d, theory, cavitation=cavitation, grid=grid)
    q = _rot(alpha)  # load frame -> mirrored caller frame
    K = mirror @ (q @ sol.k @ q.T) @ mirror * (w / c)
    C = mirror @ (q @ sol.b @ q.T) @ mirror * (w / (c * omega))
    return BearingCoefficients(
        K=K,
        C=C,
        eccentricity=float(sol.eccentricity),
        attitude_rad=float(sol.attitude_rad),
        sommerfeld=float(sommerfeld),
        theory=theory,
    )
