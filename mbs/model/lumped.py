"""A single simple planetary stage from lumped parameters (literature form).

Bodies ``s``, ``p1..pN``, ``r``, ``c`` all in the carrier frame (rotating at
``carrier_speed``), as in Lin & Parker (1999): sun, ring and carrier on
isotropic bearings to ground, planets on isotropic bearings to the carrier,
torsional supports as ``k_u`` on ``u = r·θ``.  The meshes use the same line of
action geometry as the compound train (:mod:`mbs.model.stage`), with one exception
that follows the literature convention: each gear's torsional lever arm on a
mesh is its given base radius (unit coefficient on ``u``), even when the given
radii, carrier radius and pressure angles do not close geometrically
(Lin & Parker's Table 1 does not: R·cos α = 80.4 mm vs r_s + r_p = 88.9 mm).
"""
from __future__ import annotations

import math

import numpy as np

from .config import LumpedStage
from gearbox_base.frames import e_r, e_t
from .gears import MeshStiffness
from .elements import Bearing, Body, GearMesh, GearTrain, Load, Support, TorsionSpring
from .stage import mesh_phases, planet_angles, planet_ring_line, sun_planet_line


def build_lumped_stage(p: LumpedStage, gravity: float = 0.0) -> GearTrain:
    psis = planet_angles(p.n_planets)
    R = p.carrier_radius
    bodies = [Body("s", "carrier", p.mass_sun, p.I_r2_sun * p.base_radius_sun ** 2, p.base_radius_sun)]
    for i, psi in enumerate(psis, 1):
        bodies.append(Body(f"p{i}", "carrier", p.mass_planet, p.I_r2_planet * p.base_radius_planet ** 2,
                           p.base_radius_planet, center=R * e_r(psi), axis_angle=psi))
    bodies.append(Body("r", "carrier", p.mass_ring, p.I_r2_ring * p.base_radius_ring ** 2, p.base_radius_ring))
    bodies.append(Body("c", "carrier", p.mass_carrier, p.I_r2_carrier * R ** 2, R))

    sense = 1.0 if p.sun_torque >= 0 else -1.0
    w_sun_rel = p.sun_speed - p.carrier_speed
    f_mesh = abs(w_sun_rel) * 0.0  # set below if teeth are implied by radii
    # Mesh frequency: the lumped form has no tooth counts; a stiffness harmonic needs one, so use
    # the ratio of base radius to a nominal 1-mm base pitch only if asked. Literature benchmarks here
    # are modal (no harmonic); a harmonic uses the sun speed as mesh frequency in Hz·2π/rad.
    if p.stiffness_harmonic:
        f_mesh = abs(w_sun_rel) / (2 * math.pi)
    g_s, g_r = mesh_phases(1, 1, psis, 1.0, 1.0, p.ring_phase, "in_phase")
    g_r = [p.ring_phase] * len(psis)

    def stiffness(k):
        A = np.array([p.stiffness_harmonic]) if p.stiffness_harmonic else np.zeros(0)
        return MeshStiffness(k, A, np.zeros_like(A))

    def mesh_damping(k, m1, m2):
        m_eq = 1.0 / (1.0 / m1 + 1.0 / m2)
        return 2 * p.mesh_damping_ratio * math.sqrt(k * m_eq)

    meshes, bearings = [], []
    for i, psi in enumerate(psis, 1):
        pt, n = sun_planet_line(psi, p.base_radius_sun, p.pressure_angle_sun, sense)
        meshes.append(GearMesh(f"sp{i}", "stage", "external", "s", f"p{i}", pt, n, stiffness(p.k_mesh_sun),
                           mesh_damping(p.k_mesh_sun, p.I_r2_sun, p.I_r2_planet), f_mesh, g_s[i - 1], planet=i,
                           lever_arms=(p.base_radius_sun, p.base_radius_planet)))
        pt, n = planet_ring_line(psi, p.base_radius_ring, p.pressure_angle_ring, sense)
        meshes.append(GearMesh(f"rp{i}", "stage", "internal", f"p{i}", "r", pt, n, stiffness(p.k_mesh_ring),
                           mesh_damping(p.k_mesh_ring, p.I_r2_planet, p.I_r2_ring), f_mesh, g_r[i - 1], planet=i,
                           lever_arms=(p.base_radius_planet, p.base_radius_ring)))
        off = np.zeros(2)
        if p.pin_position_errors:
            off = p.pin_position_errors[i - 1] * e_t(psi)
        bearings.append(Bearing(f"planet_{i}", f"p{i}", "c", R * e_r(psi), p.k_bearing_planet * np.eye(2),
                                np.zeros((2, 2)), "carrier", offset=off))
    supports = [Support("s_support", "s", p.k_bearing_sun), Support("r_support", "r", p.k_bearing_ring),
                Support("c_support", "c", p.k_bearing_carrier)]
    torsion = []
    for name, ku, r in (("s", p.k_torsion_sun, p.base_radius_sun), ("r", p.k_torsion_ring, p.base_radius_ring),
                        ("c", p.k_torsion_carrier, R)):
        if ku > 0:
            torsion.append(TorsionSpring(f"{name}_torsion", name, None, ku * r ** 2))
    loads = []
    if p.sun_torque:
        loads = [Load("s", p.sun_torque)]
    return GearTrain(bodies, meshes, bearings, torsion, [s for s in supports if s.k > 0], loads,
                     carrier_speed=p.carrier_speed, gravity=gravity, centrifugal=False,
                     frequencies_Hz={"f_mesh": f_mesh},
                     stages={"stage": {"n_planets": p.n_planets, "sun": "s", "ring": "r"}},
                     drive_line=("s_torsion", "c_torsion"))   # input and output shafts; the ring's is its housing
