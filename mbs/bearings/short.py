"""Short-bearing theory: the Ocvirk closed form with the half-Sommerfeld (pi-film) condition.

Friswell, Penny, Garvey & Lees (2010), *Dynamics of Rotating Machines*, CUP, sect. 5.5, p. 177.
Poor for L/D >= 0.5 (Lund & Thomsen 1978: |Kyx| and Byy 50-300 % high); see :mod:`.finite`.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from gearbox_base.units import ConfigError

from .geometry import MAX_ECCENTRICITY, DimensionlessCoefficients


def _short_load_parameter(eps: float) -> float:
    """Ocvirk load parameter Ss = D omega mu L^3 / (8 W c^2) as a function of eps.

    Friswell et al. (2010), eq. (5.66): Ss = (1-eps^2)^2 / (eps sqrt(16 eps^2 + pi^2 (1-eps^2))).
    """
    e2 = eps * eps
    return (1.0 - e2) ** 2 / (eps * math.sqrt(16.0 * e2 + math.pi**2 * (1.0 - e2)))


def short_eccentricity(sommerfeld: float, l_over_d: float) -> float:
    """Eccentricity ratio e/c (-) of the Ocvirk bearing at Sommerfeld number S and L/D."""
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


def short_bearing(sommerfeld: float, l_over_d: float, *, cavitation: str, grid, axial_grooves) -> DimensionlessCoefficients:
    """Dimensionless coefficients of the Ocvirk short bearing (a bearing theory of :data:`mbs.bearings.THEORIES`).

    ``sommerfeld`` S (-) and ``l_over_d`` L/D (-) are already checked > 0; ``cavitation``, ``grid``
    and ``axial_grooves`` are accepted for the common theory signature and ignored (closed form,
    half-Sommerfeld film, plain bearing).
    """
    eps = short_eccentricity(sommerfeld, l_over_d)
    att, k, b = _short_dimensionless(eps)
    return DimensionlessCoefficients(eps, att, k, b, sommerfeld)
