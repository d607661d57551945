"""Lubricant viscosity for the journal-bearing model.

The dynamic viscosity of a mineral oil at the bearing temperature is obtained
from its kinematic viscosity at 40 °C and 100 °C by the Ubbelohde-Walther
relation of ASTM D341:

.. math::  \\log_{10}\\log_{10}(\\nu + 0.7) = A - B\\,\\log_{10} T

with :math:`\\nu` in cSt (mm²/s) and :math:`T` in kelvin; :math:`A, B` follow
from the two reference points, and :math:`\\mu = \\rho\\,\\nu`.  The constant
density is a simplification (real oils lose ~0.065 % of density per kelvin);
it is the density at the bearing temperature the caller passes.
"""
from __future__ import annotations

import math

from gearbox_base.units import ConfigError, finite_positive

__all__ = ["oil_viscosity", "iso_vg_nu100_cSt"]

# Typical kinematic viscosity at 100 °C (cSt) of ISO 3448 viscosity grades for a
# mineral oil of viscosity index ~100 ("typ. 100 °C" column of the ISO VG
# reference table at https://lubesolut.com/en/herramientas/tabla-viscosidades,
# consistent with ASTM D2270 at VI = 100: e.g. VG 32 -> 5.5, VG 68 -> 8.5).
# Grades in between are interpolated linearly in (log VG, log nu100).
_ISO_VG_NU100_VI100 = (
    (10.0, 2.5),
    (15.0, 3.5),
    (22.0, 4.5),
    (32.0, 5.5),
    (46.0, 6.5),
    (68.0, 8.5),
    (100.0, 11.4),
    (150.0, 14.5),
    (220.0, 19.0),
    (320.0, 24.5),
    (460.0, 32.0),
    (680.0, 42.0),
    (1000.0, 55.0),
    (1500.0, 74.0),
)

_WALTHER_OFFSET = 0.7  # cSt, ASTM D341 (valid for nu >= 2 cSt)
_T0 = 273.15


def iso_vg_nu100_cSt(iso_vg: float) -> float:
    """Kinematic viscosity at 100 °C of an ISO VG grade, assuming VI ≈ 100.

    Parameters
    ----------
    iso_vg : float
        ISO 3448 viscosity grade = kinematic viscosity at 40 °C, cSt (mm²/s),
        between 10 and 1500.

    Returns
    -------
    float
        Kinematic viscosity at 100 °C, cSt.  Table values for the standard
        grades (see ``_ISO_VG_NU100_VI100``), log-log interpolation between them.
    """
    vg = finite_positive(iso_vg, "iso_vg", "a viscosity grade in [10, 1500] cSt")
    lo, hi = _ISO_VG_NU100_VI100[0][0], _ISO_VG_NU100_VI100[-1][0]
    if not lo <= vg <= hi:
        raise ConfigError(f"iso_vg: must be in [{lo:g}, {hi:g}] cSt for the VI~100 rule, got {iso_vg!r}")
    for (g0, n0), (g1, n1) in zip(_ISO_VG_NU100_VI100[:-1], _ISO_VG_NU100_VI100[1:]):
        if g0 <= vg <= g1:
            t = math.log(vg / g0) / math.log(g1 / g0)
            return math.exp(math.log(n0) + t * math.log(n1 / n0))
    raise AssertionError("unreachable")


def oil_viscosity(
    iso_vg: float = 68.0,
    temperature_C: float = 60.0,
    density_kg_m3: float = 870.0,
    viscosity_index_100C_cSt: float | None = None,
) -> float:
    """Dynamic viscosity of a mineral oil (Walther / ASTM D341 interpolation).

    Parameters
    ----------
    iso_vg : float
        Kinematic viscosity at 40 °C, cSt (mm²/s); for an ISO 3448 grade the
        grade number (e.g. 68).
    temperature_C : float
        Oil film temperature, °C, in [-20, 200] (the Walther fit is used as an
        extrapolation outside 40-100 °C).
    density_kg_m3 : float
        Oil density at that temperature, kg/m³ (typical mineral oil 850-900).
    viscosity_index_100C_cSt : float, optional
        Kinematic viscosity at 100 °C, cSt.  Despite the name this is the
        100 °C *viscosity*, not the dimensionless VI.  When omitted, the ISO VG
        rule for a viscosity index of about 100 is used
        (:func:`iso_vg_nu100_cSt`: VG 32 -> 5.5 cSt, VG 46 -> 6.5, VG 68 -> 8.5,
        VG 100 -> 11.4, VG 150 -> 14.5, VG 220 -> 19.0, VG 320 -> 24.5 ...).

    Returns
    -------
    float
        Dynamic viscosity, Pa·s.

    Notes
    -----
    ASTM D341: ``log10(log10(nu + 0.7)) = A - B log10(T)``, T in K, nu in cSt,
    fitted through (40 °C, nu40) and (100 °C, nu100); ``mu = rho * nu * 1e-6``.
    At 40 °C it returns exactly ``iso_vg * 1e-6 * density``.
    """
    nu40 = finite_positive(iso_vg, "iso_vg", "a kinematic viscosity at 40 C > 2 cSt")
    if nu40 <= 2.0:
        raise ConfigError(f"iso_vg: must be > 2 cSt (ASTM D341 range), got {iso_vg!r}")
    try:
        temp = float(temperature_C)
    except (TypeError, ValueError):
        raise ConfigError(f"temperature_C: expected a number in [-20, 200] C, got {temperature_C!r}") from None
    if not math.isfinite(temp) or not -20.0 <= temp <= 200.0:
        raise ConfigError(f"temperature_C: must be in [-20, 200] C, got {temperature_C!r}")
    rho = finite_positive(density_kg_m3, "density_kg_m3", "a density in (0, 2000] kg/m^3")
    if rho > 2000.0:
        raise ConfigError(f"density_kg_m3: must be in (0, 2000] kg/m^3, got {density_kg_m3!r}")
    if viscosity_index_100C_cSt is None:
        nu100 = iso_vg_nu100_cSt(nu40)
    else:
        nu100 = finite_positive(
            viscosity_index_100C_cSt, "viscosity_index_100C_cSt", "a 100 C kinematic viscosity in (2, iso_vg) cSt"
        )
        if not 2.0 < nu100 < nu40:
            raise ConfigError(
                f"viscosity_index_100C_cSt: must be in (2, {nu40:g}) cSt (below the 40 C value), got {viscosity_index_100C_cSt!r}"
            )
    w40 = math.log10(math.log10(nu40 + _WALTHER_OFFSET))
    w100 = math.log10(math.log10(nu100 + _WALTHER_OFFSET))
    l40, l100 = math.log10(40.0 + _T0), math.log10(100.0 + _T0)
    slope = (w100 - w40) / (l100 - l40)  # = -B
    w = w40 + slope * (math.log10(temp + _T0) - l40)
    nu = 10.0 ** (10.0**w) - _WALTHER_OFFSET
    return rho * nu * 1e-6
