"""Geometry, result types and argument checks shared by every bearing theory (:mod:`mbs.bearings`)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from gearbox_base.units import ConfigError, finite_positive

#: eccentricity ratio above which the load is rejected as beyond film capacity
MAX_ECCENTRICITY = 0.99
#: eccentricity ratio below which a load is rejected as too small to place the journal
MIN_ECCENTRICITY = 1e-6


def positive(value, name: str, unit: str) -> float:
    """``value`` as a finite float > 0, else a one-line :class:`ConfigError` naming ``name`` [``unit``]."""
    return finite_positive(value, name, f"a finite number > 0 {unit}")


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
        d = positive(self.diameter_m, "diameter_m", "m")
        positive(self.length_m, "length_m", "m")
        c = positive(self.radial_clearance_m, "radial_clearance_m", "m")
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
        The theory's name in :data:`mbs.bearings.THEORIES`.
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
