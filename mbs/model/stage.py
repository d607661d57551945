"""Geometry of one simple planetary stage: planet positions and lines of action.

Used by both the compound-train builder (:mod:`mbs.model.train`) and the lumped
single-stage builder (:mod:`mbs.model.lumped`), so mesh geometry is written once.

The sense σ = sign of the torque driving the sun (positive counter-clockwise)
selects the loaded flanks:

* sun→planet i: tangent point on the sun base circle at φ = ψ_i − σ·α_sp,
  line direction n = σ·e_θ(φ) (force on the planet);
* planet i→ring: tangent point on the ring base circle at φ = ψ_i + σ·α_rp,
  n = −σ·e_θ(φ) (force on the ring).

Both choices make the static mesh forces positive (compression) and push the
planet outwards, as in the paper's Eq. 11 (ψ_spi = ψ_pi − α_sp,
ψ_rpi = ψ_pi + α_rp for σ = +1).
"""
from __future__ import annotations

import math

import numpy as np

from gearbox_base.frames import e_r, e_t


def planet_angles(n_planets: int) -> list[float]:
    """Equally spaced planet position angles ψ_i = 2π(i − 1)/N [rad]."""
    return [2 * math.pi * i / n_planets for i in range(n_planets)]


def sun_planet_line(psi: float, r_b_sun: float, alpha: float, sense: float) -> tuple[np.ndarray, np.ndarray]:
    """(point, direction) of the sun→planet line of action (stage frame)."""
    phi = psi - sense * alpha
    return r_b_sun * e_r(phi), sense * e_t(phi)


def planet_ring_line(psi: float, r_b_ring: float, alpha: float, sense: float) -> tuple[np.ndarray, np.ndarray]:
    """(point, direction) of the planet→ring line of action (stage frame)."""
    phi = psi + sense * alpha
    return r_b_ring * e_r(phi), -sense * e_t(phi)


def mesh_phases(z_sun: int, z_ring: int, psis: list[float], sun_rel_speed: float, ring_rel_speed: float,
                gamma_rs: float, rule: str = "parker2004") -> tuple[list[float], list[float]]:
    """Mesh phases [cycles] of the sun and ring meshes of every planet (Parker & Lin 2004).

    A tooth of a member turning at ω (relative to the carrier) reaches planet i
    a fraction ``z·ψ_i/2π`` of a mesh cycle after planet 1, earlier or later by
    the sign of ω.  ``gamma_rs`` is the ring-mesh phase of planet 1 relative to
    its sun mesh.  ``rule = "in_phase"`` sets all phases to zero.
    """
    if rule == "in_phase":
        return [0.0] * len(psis), [0.0] * len(psis)
    ss, sr = math.copysign(1.0, sun_rel_speed), math.copysign(1.0, ring_rel_speed)
    g_s = [(ss * z_sun * p / (2 * math.pi)) % 1.0 for p in psis]
    g_r = [(sr * z_ring * p / (2 * math.pi) + gamma_rs) % 1.0 for p in psis]
    return g_s, g_r
