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

Theories (:data:`THEORIES`, the registry: name -> function; the config's
``bearings.theory`` choices are its keys)
------------------------------------------------------------------------
``"finite"``
    Finite-length Reynolds equation, finite differences, Reynolds or Gümbel
    cavitation (:mod:`mbs.bearings.finite`, :mod:`mbs.bearings.film`).
``"short"``
    Ocvirk short-bearing closed form, half-Sommerfeld film
    (:mod:`mbs.bearings.short`).  Poor for L/D >= 0.5.

The dimensional assembly shared by every theory (S from the load, speed and
viscosity; rotation to and from the load frame; mirroring for negative speed)
is :func:`bearing_coefficients` (:mod:`mbs.bearings.coefficients`).
"""
from __future__ import annotations

from .oil import oil_viscosity

from .coefficients import THEORIES, bearing_coefficients, dimensionless_coefficients
from .finite import CAVITATION_MODELS, DEFAULT_GRID
from .geometry import MAX_ECCENTRICITY, BearingCoefficients, DimensionlessCoefficients, JournalBearingGeometry

__all__ = [
    "JournalBearingGeometry",
    "BearingCoefficients",
    "DimensionlessCoefficients",
    "bearing_coefficients",
    "dimensionless_coefficients",
    "oil_viscosity",
    "THEORIES",
    "CAVITATION_MODELS",
    "DEFAULT_GRID",
    "MAX_ECCENTRICITY",
]
