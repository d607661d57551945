"""The case follows the gear train: the dimensions of the twin-layer case from the config.

:class:`reduced_case.geometry.CaseGeometry` derives every case dimension from a few gear inputs (ring
and floating-ring pitch diameters and face widths, the encased planet pins' circle and bore, the
carrier journal bore) and the number of pin bores.  This module reads those inputs off the config by
the train's own rules, so a gearbox with other tooth numbers, modules or planet counts gets a case with
its own bores, seats and masters; each input is rounded to 0.1 mm (the drawing's precision), so the
geometry, and the cache key of its reduced shells, is the same on every machine.
"""
from __future__ import annotations

from . import gears as G
from .config import GearboxConfig
from .kinematics import compound_kinematics
from .train_rules import planet_pin_diameter, shaft_diameter

DRAWING_DECIMALS = 4         # case inputs in m to 4 decimals: drawn to 0.1 mm (and the same float everywhere)


def _drawn(x: float) -> float:
    return round(float(x), DRAWING_DECIMALS)


def carrier_journal_diameter(cfg: GearboxConfig) -> float:
    """The carrier journals' diameter [m]: the train's rule (``geometry.carrier_journal_diameter``, overridable)."""
    rule = shaft_diameter(compound_kinematics(cfg).torque_out, cfg.masses.shaft_allowable_shear)
    return float(cfg.overrides.get("geometry.carrier_journal_diameter", rule))


def case_gears(cfg: GearboxConfig) -> dict:
    """The gear inputs of :meth:`CaseGeometry.from_gears` [m] for the config's train."""
    d, e, fl = cfg.differential, cfg.encased, cfg.floating

    def pitch_d(z, mn, beta):
        return 2 * G.pitch_radius(z, mn, beta)

    raw = {"r2_pitch_diameter": pitch_d(e.z_ring, e.module, e.helix_angle), "r2_face_width": e.face_width,
           "r1_pitch_diameter": pitch_d(d.z_ring, d.module, d.helix_angle), "r1_face_width": d.face_width,
           "f1_pitch_diameter": pitch_d(fl.f1.z, fl.f1.modules[0], fl.f1.helix_angles[0]),
           "f2_pitch_diameter": pitch_d(fl.f2.z, fl.f2.modules[0], fl.f2.helix_angles[0]),
           "pin_bore_diameter": planet_pin_diameter(e, cfg.bearings.planet_pin_ratio),
           "pin_radius": G.pitch_radius(e.z_sun, e.module, e.helix_angle) + G.pitch_radius(e.z_planet, e.module,
                                                                                             e.helix_angle),
           "journal_bore_diameter": carrier_journal_diameter(cfg)}
    return {k: _drawn(v) for k, v in raw.items()}


def case_geometry_for(cfg: GearboxConfig):
    """The :class:`~reduced_case.geometry.CaseGeometry` of the config: its gears, one pin bore per encased
    planet, its isolator rows (``case.isolator_rows``; none given: the geometry's one ring at mid length)."""
    from reduced_case.geometry import CaseGeometry
    extra = {"isolator_rows_x": tuple(cfg.case.isolator_rows)} if cfg.case.isolator_rows else {}
    return CaseGeometry.from_gears(case_gears(cfg), n_pins=cfg.encased.n_planets, **extra)
