"""Involute gear geometry and mesh stiffness (pure functions, SI units).

Conventions
-----------
* Normal module ``mn`` [m], normal pressure angle ``alpha_n`` [rad], helix angle
  ``beta`` [rad]; standard basic rack (addendum 1·mn, dedendum 1.25·mn), zero
  profile shift unless ``x`` is given.
* A herringbone gear of total face width ``b`` is two helices of width ``b/2``
  (apex gap excluded); the overlap ratio ``eps_beta`` is that of ONE helix.
* Internal gears (rings) are given with a positive tooth count and
  ``internal=True``.

The time-varying mesh stiffness is the paper's Eq. 8–9, written as a time shift
of a normalised contact-line-length function ``l(tau)`` (``tau`` in mesh cycles):
``k(t) = k_mean · l(t/T_m − gamma)``, ``l(tau) = 1 + Σ_h [A_h cos 2πhτ + B_h sin 2πhτ]``.
The paper writes one phase ``γ`` for every harmonic; a time shift is ``h·γ`` for
harmonic ``h`` — we derive it that way.  ``A_h, B_h`` (Eq. 9) are the Fourier
coefficients of the exact contact-line length of one helix with ``tau = 0`` the
instant a tooth pair enters contact at the start of the active line at the front
face (checked in ``tests/test_gears.py`` against a numerical line-length integral).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def transverse_pressure_angle(alpha_n: float, beta: float) -> float:
    """Transverse pressure angle αt [rad]: tan αt = tan αn / cos β."""
    return math.atan(math.tan(alpha_n) / math.cos(beta))


def base_helix_angle(alpha_n: float, beta: float) -> float:
    """Base helix angle βb [rad]: sin βb = sin β cos αn."""
    return math.asin(math.sin(beta) * math.cos(alpha_n))


def pitch_radius(z: int, mn: float, beta: float) -> float:
    """Reference (pitch) radius [m] = z·mn / (2 cos β)."""
    return z * mn / (2.0 * math.cos(beta))


def base_radius(z: int, mn: float, alpha_n: float, beta: float) -> float:
    """Base-circle radius [m] = r·cos αt."""
    return pitch_radius(z, mn, beta) * math.cos(transverse_pressure_angle(alpha_n, beta))


def transverse_base_pitch(mn: float, alpha_n: float, beta: float) -> float:
    """Transverse base pitch p_bt [m] = π mn cos αt / cos β."""
    return math.pi * mn * math.cos(transverse_pressure_angle(alpha_n, beta)) / math.cos(beta)


def tip_radius(z: int, mn: float, beta: float, internal: bool = False, x: float = 0.0) -> float:
    """Tip radius [m] with addendum (1 + x)·mn; inward for an internal gear."""
    r = pitch_radius(z, mn, beta)
    return r - (1.0 - x) * mn if internal else r + (1.0 + x) * mn


def root_radius(z: int, mn: float, beta: float, internal: bool = False, x: float = 0.0) -> float:
    """Root radius [m] with dedendum (1.25 − x)·mn; outward for an internal gear."""
    r = pitch_radius(z, mn, beta)
    return r + (1.25 + x) * mn if internal else r - (1.25 - x) * mn


def transverse_contact_ratio(z1: int, z2: int, mn: float, alpha_n: float, beta: float,
                             internal: bool = False) -> float:
    """Transverse contact ratio εα of gear 1 (external) with gear 2 (external or internal ring).

    Zero profile shift, so the working pressure angle equals αt and the centre
    distance is ``r2 ± r1``.
    """
    at = transverse_pressure_angle(alpha_n, beta)
    r1, r2 = pitch_radius(z1, mn, beta), pitch_radius(z2, mn, beta)
    rb1, rb2 = r1 * math.cos(at), r2 * math.cos(at)
    ra1, ra2 = tip_radius(z1, mn, beta), tip_radius(z2, mn, beta, internal)
    pbt = transverse_base_pitch(mn, alpha_n, beta)
    g1 = math.sqrt(ra1 ** 2 - rb1 ** 2)
    g2 = math.sqrt(ra2 ** 2 - rb2 ** 2)
    if internal:
        a = r2 - r1
        return (g1 - g2 + a * math.sin(at)) / pbt
    a = r1 + r2
    return (g1 + g2 - a * math.sin(at)) / pbt


def overlap_ratio(face_width_per_helix: float, mn: float, beta: float) -> float:
    """Overlap (axial contact) ratio εβ = b sin β / (π mn) of one helix."""
    return face_width_per_helix * math.sin(beta) / (math.pi * mn)


def fourier_coefficients(eps_alpha: float, eps_beta: float, n: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Paper Eq. 9: coefficients ``A_h, B_h`` (h = 1..n) of the normalised contact-line length.

    Returns two arrays of length ``n``.
    """
    h = np.arange(1, n + 1, dtype=float)
    den = 2.0 * eps_alpha * eps_beta * math.pi ** 2 * h ** 2
    ta, tb = 2 * math.pi * h * eps_alpha, 2 * math.pi * h * eps_beta
    A = (np.cos(tb) + np.cos(ta) - np.cos(ta + tb) - 1.0) / den
    B = (np.sin(tb) + np.sin(ta) - np.sin(ta + tb)) / den
    return A, B


def exact_contact_length(tau: np.ndarray, eps_alpha: float, eps_beta: float, n_face: int = 4000) -> np.ndarray:
    """Normalised total contact-line length of one helical mesh at mesh time ``tau`` [cycles].

    Independent reference for Eq. 9: the plane of action is the rectangle
    ``0 ≤ s ≤ εα`` (along the line of action, in base pitches) × ``0 ≤ y ≤ 1``
    (face width, normalised).  Contact lines are inclined so that a line at the
    front face (y = 0) at ``s`` is at ``s − εβ·y`` deeper in the face; lines are
    one base pitch apart and advance one pitch per mesh cycle.  Returns
    ``L(tau) / mean(L)``; the mean is εα·εβ (in the same units).
    """
    tau = np.atleast_1d(np.asarray(tau, float))
    y = (np.arange(n_face) + 0.5) / n_face
    jmax = int(math.ceil(eps_alpha + eps_beta)) + 2
    out = np.zeros_like(tau)
    for j in range(-jmax, jmax + 1):
        s = tau[:, None] + j - eps_beta * y[None, :]
        out += ((s >= 0.0) & (s <= eps_alpha)).mean(axis=1)
    # length of an inclined line element ∝ dy; the same factor cancels in the normalisation
    return out / eps_alpha


@dataclass(frozen=True)
class MeshStiffness:
    """Mean stiffness and harmonics of one mesh.

    Attributes
    ----------
    k_mean : float
        Mean mesh stiffness along the line of action [N/m].
    A, B : np.ndarray
        Eq. 9 harmonic coefficients (dimensionless, relative to ``k_mean``).
    """

    k_mean: float
    A: np.ndarray
    B: np.ndarray

    def complex_harmonics(self, gamma_cycles: float) -> np.ndarray:
        """Complex amplitudes ``κ_h`` with ``k(t) = Re Σ κ_h e^{i 2π h f_m t}`` (h ≥ 1) for phase γ [cycles]."""
        h = np.arange(1, len(self.A) + 1)
        return self.k_mean * (self.A - 1j * self.B) * np.exp(-2j * math.pi * h * gamma_cycles)

    def __call__(self, tau: np.ndarray) -> np.ndarray:
        """k at mesh time ``tau`` [cycles] for zero phase [N/m]."""
        tau = np.asarray(tau, float)
        h = np.arange(1, len(self.A) + 1)
        arg = 2 * math.pi * np.multiply.outer(tau, h)
        return self.k_mean * (1.0 + np.cos(arg) @ self.A + np.sin(arg) @ self.B)


# ISO 6336-1:2006, 9.3 (method B), Table 9 coefficients of the flexibility q'.
_ISO_C = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)


def iso6336_single_tooth_stiffness(z1: int, z2: int, beta: float, alpha_n: float, internal: bool = False,
                                   x1: float = 0.0, x2: float = 0.0, C_M: float = 0.8, C_R: float = 1.0,
                                   hfp_over_mn: float = 1.25) -> float:
    """Single-tooth stiffness c' [N/m per m of face width] by ISO 6336-1 method B.

    c' = c'_th·C_M·C_R·C_B·cos β with c'_th = 1/q' (Eq. 9.3/9.4) and the virtual
    tooth numbers z_n = z / (cos²βb cos β).  For an internal gear z_n2 = ∞
    (ISO 6336-1, note to Table 9).  C_M = 0.8 (correction for solid discs),
    C_R = 1 (solid blanks), C_B from the basic-rack dedendum (Eq. 9.6).
    """
    bb = base_helix_angle(alpha_n, beta)
    zn1 = z1 / (math.cos(bb) ** 2 * math.cos(beta))
    inv_zn2 = 0.0 if internal else (math.cos(bb) ** 2 * math.cos(beta)) / z2
    C1, C2, C3, C4, C5, C6, C7, C8, C9 = _ISO_C
    q = (C1 + C2 / zn1 + C3 * inv_zn2 + C4 * x1 + C5 * x1 / zn1 + C6 * x2 + C7 * x2 * inv_zn2
         + C8 * x1 ** 2 + C9 * x2 ** 2)  # mm·µm/N
    c_th = 1.0 / q  # N/(mm·µm)
    C_B = (1 + 0.5 * (1.2 - hfp_over_mn)) * (1 - 0.02 * (20.0 - math.degrees(alpha_n)))
    c_prime = c_th * C_M * C_R * C_B * math.cos(beta)
    return c_prime * 1e9  # N/(mm·µm) -> N/m per m


def iso6336_mesh_stiffness(c_prime: float, eps_alpha: float, face_width: float) -> float:
    """Mean mesh stiffness [N/m]: c_γα = c'(0.75 εα + 0.25) (ISO 6336-1 Eq. 9.12) times face width [m]."""
    return c_prime * (0.75 * eps_alpha + 0.25) * face_width
