"""Axial layout of the train in the case: where each plane, journal and case master sits (global X, m).

The paper gives no axial dimension.  The stations are derived from the case geometry
(:class:`reduced_case.geometry.CaseGeometry`: the one the reduced case was built from, read from its
provenance, or the config's for a rigid case) by the named rules below; each is recorded
as ``station.<name>`` and can be overridden in ``[overrides]``.  The journal stations are the bore
masters' own positions when the case has them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gearbox_base.units import ConfigError
from .case_rules import case_geometry_for


@dataclass(frozen=True)
class Stations:
    """Axial stations [m] (global X, the input end of the case at 0) and the case masters' positions."""

    differential: float
    encased: float
    carrier: float
    input_journal: float
    output_journal: float
    case_points: dict            # master name -> (3,) global X, Y, Z [m]

    def nearest_masters(self, station: float, candidates=None, tol: float = 0.01) -> tuple[str, ...]:
        """The masters whose axial station is nearest ``station`` (all within ``tol`` of the nearest)."""
        names = [m for m in (candidates or self.case_points)]
        if not names:
            return ()
        d = np.array([abs(self.case_points[m][0] - station) for m in names])
        return tuple(m for m, x in zip(names, d) if x <= d.min() + tol)


def case_geometry(case, cfg):
    """The geometry a reduced case was built from (its provenance), else the config's
    (:func:`mbs.model.case_rules.case_geometry_for`: a rigid case, a case file without one)."""
    from reduced_case.geometry import CaseGeometry
    d = dict(getattr(case, "provenance", {}) or {}).get("geometry") if case is not None else None
    if d:
        d = dict(d)
        d["isolator_rows_x"] = tuple(d.get("isolator_rows_x", ()))
        try:
            return CaseGeometry(**d)
        except TypeError:
            pass     # a geometry of another version: fall back to the config's rules
    return case_geometry_for(cfg)


def derive_stations(case, cfg, rec) -> Stations:
    """Stations from the case geometry; ``rec(key, value, unit, rule)`` records (and may override) each."""
    face_width_differential = cfg.differential.face_width
    g = case_geometry(case, cfg)
    points = {k: np.asarray(v, float) for k, v in g.masters().items()}
    xyz = np.asarray(getattr(case, "master_xyz", np.zeros((0, 3))), float) if case is not None else np.zeros((0, 3))
    if xyz.size and np.any(xyz):     # a superelement that gives its masters' positions (all zero: not given)
        points.update({m: x for m, x in zip(case.master_names, xyz)})
    x_d = rec("station.differential", g.wall + face_width_differential / 2, "m",
              "differential ring against the input end plate: inner face (wall) + b_diff/2")
    web_out = g.web_x + g.web_thickness / 2
    pins = [x for m, x in points.items() if m.startswith("m")]
    if case is not None and not (getattr(case, "provenance", {}) or {}).get("geometry") and pins:
        x_e = rec("station.encased", float(np.mean([p[0] for p in pins])), "m",
                  "the pin bores' mid-plane (a case mesh of your own: its bore masters)")
    else:
        x_e = rec("station.encased", 0.5 * (web_out + g.inner_length - g.wall), "m",
                  "encased gears centred between the carrier web (fixed carrier) and the output end plate")
    x_c = rec("station.carrier", x_d, "m", "carrier mass centre: cheek plates and pins centred on the differential planets")
    x_in = rec("station.input_journal", float(points["in"][0]) if "in" in points else 0.0, "m",
               "input bore master of the case")
    x_out = rec("station.output_journal", float(points["out"][0]) if "out" in points else g.inner_length, "m",
                "output bore master of the case")
    if not x_out > x_in:
        raise ConfigError(f"station.output_journal: {x_out:g} m must lie beyond station.input_journal ({x_in:g} m)")
    return Stations(x_d, x_e, x_c, x_in, x_out, points)
