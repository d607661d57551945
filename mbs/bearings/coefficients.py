"""The bearing-theory registry and the coefficient assembly every theory shares (see :mod:`mbs.bearings`)."""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from gearbox_base.frames import rot
from gearbox_base.units import ConfigError

from .finite import finite_bearing
from .geometry import BearingCoefficients, DimensionlessCoefficients, JournalBearingGeometry, positive
from .short import short_bearing

#: name -> theory ``f(sommerfeld, l_over_d, *, cavitation, grid, axial_grooves) -> DimensionlessCoefficients``
#: in the load frame (S and L/D already checked > 0).  A new theory is one such function and one entry
#: here: the config's ``bearings.theory`` choices are these keys, in this order.
THEORIES = {
    "finite": finite_bearing,
    "short": short_bearing,
}


def _theory(theory: str):
    if theory not in THEORIES:
        raise ConfigError(f"theory: must be one of {tuple(THEORIES)}, got {theory!r}")
    return THEORIES[theory]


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
    theory : str
        A key of :data:`THEORIES`: ``"finite"`` (finite-length Reynolds solution) or ``"short"``
        (Ocvirk short bearing).
    cavitation : {"reynolds", "gumbel"}
        Finite theory only: Swift-Stieber (LCP) or half-Sommerfeld (clip p < 0).
    grid : (int, int), optional
        Finite theory only: nodes around the circumference and over the half
        length; default :data:`mbs.bearings.finite.DEFAULT_GRID`.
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
    s = positive(sommerfeld, "sommerfeld", "(-)")
    ld = positive(l_over_d, "l_over_d", "(-)")
    return _theory(theory)(s, ld, cavitation=cavitation, grid=grid, axial_grooves=axial_grooves)


def _load_vector(load_N) -> tuple[np.ndarray, float]:
    """(load (2,) N, |load| N) checked: two finite components, not both zero."""
    try:
        load = np.asarray(load_N, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"load_N: expected a 2-vector of finite forces in N, got {load_N!r}") from None
    if load.shape != (2,) or not np.all(np.isfinite(load)):
        raise ConfigError(f"load_N: expected a 2-vector of finite forces in N, got {load_N!r}")
    w = float(math.hypot(load[0], load[1]))
    if w <= 0.0:
        raise ConfigError("load_N: must be non-zero (|load| > 0 N), got (0, 0)")
    return load, w


def _signed_speed(speed_rad_s) -> float:
    """The journal speed in rad/s, checked finite and non-zero."""
    try:
        omega_signed = float(speed_rad_s)
    except (TypeError, ValueError):
        raise ConfigError(f"speed_rad_s: expected a finite non-zero number in rad/s, got {speed_rad_s!r}") from None
    if not math.isfinite(omega_signed) or omega_signed == 0.0:
        raise ConfigError(f"speed_rad_s: must be finite and non-zero rad/s, got {speed_rad_s!r}")
    return omega_signed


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
        :func:`mbs.bearings.oil.oil_viscosity`.
    geometry : JournalBearingGeometry
        D, L, c in m.
    theory : str
        A key of :data:`THEORIES`: ``"finite"`` (default, finite-length Reynolds solution) or
        ``"short"`` (Ocvirk short bearing).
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
    gearbox_base.units.ConfigError
        Bad argument (non-finite, zero load or speed, non-positive viscosity,
        unknown theory) or a load beyond the film capacity (eps > 0.99).
    """
    if not isinstance(geometry, JournalBearingGeometry):
        raise ConfigError(f"geometry: expected a JournalBearingGeometry, got {type(geometry).__name__}")
    load, w = _load_vector(load_N)
    omega_signed = _signed_speed(speed_rad_s)
    mu = positive(viscosity_Pa_s, "viscosity_Pa_s", "Pa*s")
    _theory(theory)

    omega = abs(omega_signed)
    mirror = np.diag([1.0, 1.0 if omega_signed > 0.0 else -1.0])
    load_m = mirror @ load  # frame in which the rotation is positive
    alpha = math.atan2(load_m[1], load_m[0])
    d, l, c = float(geometry.diameter_m), float(geometry.length_m), float(geometry.radial_clearance_m)
    r = 0.5 * d
    sommerfeld = mu * (omega / (2.0 * math.pi)) * l * d / w * (r / c) ** 2
    sol = dimensionless_coefficients(sommerfeld, l / d, theory, cavitation=cavitation, grid=grid)
    q = rot(alpha)  # load frame -> mirrored caller frame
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
