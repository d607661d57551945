"""The named rules by which the train builder (:mod:`mbs.model.train`) derives what the paper does not give:
blank masses, ISO 1328 tolerances, shaft diameter, journal clearance, the ring-sun mesh phase; and
the :class:`Recorder` that lists each derivation for ``gearbox info`` and applies ``[overrides]``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import gears as G
from .config import GearboxConfig


def annulus(rho: float, r_out: float, r_in: float, width: float) -> tuple[float, float]:
    """Mass [kg] and polar inertia [kg·m²] of a steel annulus (blank rule)."""
    m = rho * math.pi * (r_out ** 2 - r_in ** 2) * width
    return m, 0.5 * m * (r_out ** 2 + r_in ** 2)


def iso1328_total_pitch(mn: float, d: float, grade: float) -> float:
    """Total cumulative pitch deviation F_p [m], ISO 1328-1:2013: (0.3 mn + 1.25√d + 7)·√2^(Q−5) µm (mn, d in mm)."""
    return (0.3 * mn * 1e3 + 1.25 * math.sqrt(d * 1e3) + 7.0) * 2 ** ((grade - 5) / 2) * 1e-6


def iso1328_profile_form(mn: float, d: float, grade: float) -> float:
    """Profile form deviation f_fα [m], ISO 1328-1:2013: (2.5√mn + 0.17√d + 0.5)·√2^(Q−5) µm."""
    return (2.5 * math.sqrt(mn * 1e3) + 0.17 * math.sqrt(d * 1e3) + 0.5) * 2 ** ((grade - 5) / 2) * 1e-6


def iso1328_single_pitch(mn: float, d: float, grade: float) -> float:
    """Single pitch deviation f_pt [m], ISO 1328-1:2013: (0.001 d + 0.4 mn + 5)·√2^(Q−5) µm (mn, d in mm)."""
    return (0.001 * d * 1e3 + 0.4 * mn * 1e3 + 5.0) * 2 ** ((grade - 5) / 2) * 1e-6


def iso1328_tolerances(cfg: GearboxConfig, grade: float | None = None) -> dict[str, dict[str, float]]:
    """The ISO 1328 tolerance of every error the train models, at ``grade`` (default the config's) [m]:
    ``eccentricity`` per gear (F_r/2, F_r = 0.8·F_p at the pitch diameter), ``pin`` per planet (f_pt at
    the pin circle), ``transmission_error`` per mesh (f_fα/2 at the stage's sun diameter)."""
    Q = cfg.errors.iso1328_grade if grade is None else grade
    out = {"eccentricity": {}, "pin": {}, "transmission_error": {}}
    for st, tag, ptag in ((cfg.differential, "1", "p"), (cfg.encased, "2", "m")):
        mn, beta = st.module, st.helix_angle
        rs, rp, rr = (G.pitch_radius(z, mn, beta) for z in (st.z_sun, st.z_planet, st.z_ring))
        for name, r in ((f"s{tag}", rs), (f"r{tag}", rr), *((f"{ptag}{i}", rp) for i in range(1, st.n_planets + 1))):
            out["eccentricity"][name] = 0.5 * 0.8 * iso1328_total_pitch(mn, 2 * r, Q)
        for i in range(1, st.n_planets + 1):
            out["pin"][f"{ptag}{i}"] = iso1328_single_pitch(mn, 2 * (rs + rp), Q)
            for k in "sr":
                out["transmission_error"][f"{k}{ptag}{i}"] = 0.5 * iso1328_profile_form(mn, 2 * rs, Q)
    return out


def planet_pin_diameter(stage, ratio: float) -> float:
    """Planet journal (pin) diameter [m]: ``ratio`` × the planet's root diameter (``bearings.planet_pin_ratio``)."""
    return ratio * 2 * G.root_radius(stage.z_planet, stage.module, stage.helix_angle)


def shaft_diameter(torque: float, tau_allow: float) -> float:
    """Solid shaft diameter [m] from d = (16·T / (π·τ_allow))^(1/3)."""
    return (16.0 * abs(torque) / (math.pi * tau_allow)) ** (1.0 / 3.0)


def vogelpohl_clearance(diameter: float, speed: float) -> float:
    """Radial clearance c [m] from Vogelpohl's relative clearance 2c/D = 0.8e-3·v^0.25 (v surface speed, m/s)."""
    v = max(abs(speed) * diameter / 2.0, 1e-3)
    return 0.5 * diameter * 0.8e-3 * v ** 0.25


def gamma_ring_sun(z_planet: int, mn: float, alpha_n: float, beta: float, z_sun: int, z_ring: int) -> float:
    """Ring-mesh phase of a planet relative to its sun mesh [cycles] (Parker & Lin 2004 construction).

    Planet tooth flanks on opposite sides of the planet are ``z_p/2 − 1/2`` pitches apart
    (standard tooth thickness: half a pitch), and each mesh cycle starts when a tooth pair enters
    at the driven gear's tip: ``AP/p_bt`` cycles before the pitch point.
    """
    at = G.transverse_pressure_angle(alpha_n, beta)
    pbt = G.transverse_base_pitch(mn, alpha_n, beta)
    rp, rr = G.pitch_radius(z_planet, mn, beta), G.pitch_radius(z_ring, mn, beta)
    rbp, rbr = rp * math.cos(at), rr * math.cos(at)
    ap_s = math.sqrt(G.tip_radius(z_planet, mn, beta) ** 2 - rbp ** 2) - rp * math.sin(at)
    ap_r = rr * math.sin(at) - math.sqrt(G.tip_radius(z_ring, mn, beta, internal=True) ** 2 - rbr ** 2)
    return ((z_planet / 2 - 0.5) + (ap_s - ap_r) / pbt) % 1.0


@dataclass
class Recorder:
    """Records every derived quantity as ``(key, value, unit, rule)``; an ``[overrides]`` entry of the key
    replaces the rule's value (and is marked used)."""
    rows: list
    overrides: dict
    used: set

    def __call__(self, key: str, value: float, unit: str, rule: str) -> float:
        if key in self.overrides:
            self.used.add(key)
            self.rows.append((key, self.overrides[key], unit, "override (user)"))
            return self.overrides[key]
        self.rows.append((key, value, unit, rule))
        return value
