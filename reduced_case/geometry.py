"""Parametric twin-layer gearbox case: the dimensions (:class:`CaseGeometry`); meshed by :mod:`.gmsh_case`.

Frame: X axial (input end at x = 0, output end at x = L), Y vertical up, Z horizontal.
Angles of planet pins and isolators are measured in the Y-Z plane from +Z toward +Y.

Two separate bodies (they touch only through the isolators, which are springs):

* **inner shell** -- a tube closed by two end plates.  The end plates carry the input
  and output carrier journal bores (with bosses, protruding outward); an internal web
  (the fixed carrier of the encased stage, "Fig. 4b") carries the five planet-pin bores
  at radius ``pin_radius``.  Its outer cylindrical face is the isolator seat surface.
* **outer shell** -- a longer tube with annular end plates (large openings let the
  inner-shell bosses through without contact), two longitudinal webs down to a base plate
  and four feet with vertical bolt holes.  The bolt-hole faces are fixed.  Its inner
  cylindrical face is the isolator seat surface.

Default dimensions are derived from the gear geometry by the rules in
:meth:`CaseGeometry.from_gears` (every one overridable): see the docstring there.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass

import numpy as np

from gearbox_base.units import ConfigError, to_si

# Gear geometry of the paper's gearbox (m) -- inputs of the dimension rules.  These are what the default
# config's train gives by its rules (mbs.model.case_rules.case_gears, to 0.1 mm; a test keeps them equal):
# reduced_case alone knows no gears, a gearbox of its own passes its inputs.
GEARS = {
    "r2_pitch_diameter": 0.5765, "r2_face_width": 0.160,   # encased ring
    "r1_pitch_diameter": 0.6317, "r1_face_width": 0.120,   # differential ring
    "f1_pitch_diameter": 0.750, "f2_pitch_diameter": 0.696,  # floating rings
    "pin_bore_diameter": 0.0782, "pin_radius": 0.2069,       # encased planet pins (planet_pin_ratio × root dia.)
    "journal_bore_diameter": 0.1989,                         # carrier journals (d = (16 T_out/(π τ))^(1/3))
}


@dataclass(frozen=True)
class CaseGeometry:
    """All dimensions in metres.  Build with :meth:`from_gears` to get the derived defaults."""

    # inner shell
    inner_radius: float          # bore of the inner tube
    wall: float                  # wall thickness of both tubes and end plates
    inner_length: float          # axial length of the inner shell between outer end-plate faces
    boss_radius: float           # outer radius of the journal-bore bosses
    boss_height: float           # outward protrusion of the bosses
    journal_bore_diameter: float
    web_x: float                 # axial position (mid-plane) of the encased-carrier web
    web_thickness: float
    web_hole_radius: float       # central opening of the web (sun shaft passage)
    pin_radius: float
    pin_bore_diameter: float
    n_pins: int
    # isolators / gap
    gap: float                   # radial gap between the shells = isolator length
    isolator_diameter: float     # seat patch diameter
    isolator_rows_x: tuple[float, ...]  # axial positions of isolator rings
    isolator_phase: float        # angle of the first isolator (rad, from +Z toward +Y)
    # outer shell
    outer_overhang: float        # axial clearance between inner and outer end plates
    outer_opening_radius: float  # opening of the outer end plates
    base_depth: float            # distance from the axis down to the underside of the base
    base_thickness: float
    base_half_width: float       # half width (Z) of the base plate
    web_z: float                 # Z position of the two longitudinal support webs
    foot_length: float           # X length of a foot pad
    foot_overhang: float         # Z distance a foot sticks out of the base plate
    bolt_hole_diameter: float
    feet_per_side: int = 3
    rules: str = ""

    # ---------------------------------------------------------------- derived defaults
    @classmethod
    def from_gears(cls, gears: dict | None = None, **overrides) -> "CaseGeometry":
        """Default dimensions from the gear geometry.  Rules (all lengths in m):

        * gear envelope radius ``R_env = max(pitch diameters)/2 + 0.05`` (addendum + rim,
          about 8 modules for m = 6 mm); inner tube bore ``R_env + 0.025`` clearance;
        * wall thickness ``wall = 0.03`` for tubes, end plates and webs (cast/welded
          marine case practice, ~R/15);
        * inner length ``= 2 (b_r1 + b_r2) + 2 wall``: each stage gets twice its ring
          face width for the ring, the floating ring and its coupling;
        * journal bosses: outer radius ``D_j/2 + 0.05``, protrusion ``0.04``;
        * encased-carrier web (fixed planet carrier, Fig. 4b): thickness ``0.04``,
          placed one encased face width plus 20 mm inboard of the output end plate, central
          opening ``pin_radius - d_pin/2 - 0.04``; pin bores ``d_pin`` at ``pin_radius``;
        * isolator gap ``0.10`` (isolator length), isolator seat diameter ``0.08``, one
          ring of isolators at mid length, first isolator at the top (90 deg);
        * outer tube: inner radius ``R_i + wall + gap``; end plates ``outer_overhang=0.03``
          outboard of the inner end plates with openings ``boss_radius + 0.05``;
        * base: underside ``1.25 R_o`` below the axis, thickness 0.04, half width
          ``0.9 R_o``; support webs at ``Z = +-0.6 R_o``; three feet per side, evenly
          spaced along the base, 0.16 long, 0.12 outboard, one 22 mm (M20) bolt hole each.
        """
        g = dict(GEARS)
        g.update(gears or {})
        d_max = max(g["r1_pitch_diameter"], g["r2_pitch_diameter"], g["f1_pitch_diameter"], g["f2_pitch_diameter"])
        wall = overrides.get("wall", 0.03)
        r_in = overrides.get("inner_radius", d_max / 2 + 0.05 + 0.025)
        gap = overrides.get("gap", 0.10)
        length = overrides.get("inner_length", 2 * (g["r1_face_width"] + g["r2_face_width"]) + 2 * wall)
        r_out_outer = r_in + wall + gap + wall
        dj = g["journal_bore_diameter"]
        web_t = 0.04
        base = dict(
            inner_radius=r_in, wall=wall, inner_length=length,
            boss_radius=dj / 2 + 0.05, boss_height=0.04, journal_bore_diameter=dj,
            web_x=length - wall - g["r2_face_width"] - 0.02 - web_t / 2, web_thickness=web_t,
            web_hole_radius=g["pin_radius"] - g["pin_bore_diameter"] / 2 - 0.04,
            pin_radius=g["pin_radius"], pin_bore_diameter=g["pin_bore_diameter"], n_pins=5,
            gap=gap, isolator_diameter=0.08, isolator_rows_x=(length / 2,), isolator_phase=math.pi / 2,
            outer_overhang=0.03, outer_opening_radius=dj / 2 + 0.05 + 0.05,
            base_depth=1.25 * r_out_outer, base_thickness=0.04, base_half_width=0.9 * r_out_outer,
            web_z=0.6 * r_out_outer, foot_length=0.16, foot_overhang=0.12, bolt_hole_diameter=0.022,
            rules="CaseGeometry.from_gears",
        )
        unknown = set(overrides) - set(base)
        if unknown:
            raise ConfigError(f"geometry: unknown dimension(s) {sorted(unknown)}; allowed: {sorted(base)}")
        base.update(overrides)
        if "isolator_rows_x" in overrides:
            base["isolator_rows_x"] = tuple(float(v) for v in np.atleast_1d(overrides["isolator_rows_x"]))
        geo = cls(**base)
        geo.validate()
        return geo

    @classmethod
    def from_toml_dict(cls, d: dict) -> "CaseGeometry":
        """``[geometry]`` table: gear inputs under ``gears`` and any dimension, unit strings allowed."""
        if not isinstance(d, dict) or not isinstance(d.get("gears", {}), dict):
            raise ConfigError("geometry: expected a table [geometry] (with an optional [geometry.gears] table)")
        gears = {k: to_si(v, "length", f"geometry.gears.{k}") for k, v in (d.get("gears") or {}).items()}
        unknown = set(gears) - set(GEARS)
        if unknown:
            raise ConfigError(f"geometry.gears: unknown key(s) {sorted(unknown)}; allowed: {sorted(GEARS)}")
        ov = {}
        for k, v in d.items():
            if k == "gears":
                continue
            if k in ("n_pins", "feet_per_side"):
                if isinstance(v, bool) or not isinstance(v, int):
                    raise ConfigError(f"geometry.{k}: expected an integer, got {v!r}")
                ov[k] = v
            elif k == "isolator_phase":
                ov[k] = to_si(v, "angle", f"geometry.{k}")
            elif k == "isolator_rows_x":
                ov[k] = tuple(to_si(x, "length", f"geometry.{k}") for x in np.atleast_1d(v))
            else:
                ov[k] = to_si(v, "length", f"geometry.{k}")
        return cls.from_gears(gears, **ov)

    def validate(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in ("rules", "isolator_rows_x", "isolator_phase", "n_pins", "web_x", "feet_per_side"):
                continue
            if not (isinstance(v, (int, float)) and v > 0):
                raise ConfigError(f"geometry.{f.name}: must be > 0 (m), got {v!r}")
        if not (2 <= self.feet_per_side <= 8):
            raise ConfigError(f"geometry.feet_per_side: must be in 2..8, got {self.feet_per_side}")
        if self.n_pins < 1 or self.n_pins > 12:
            raise ConfigError(f"geometry.n_pins: must be in 1..12, got {self.n_pins}")
        if not (self.journal_bore_diameter / 2 < self.boss_radius < self.inner_radius):
            raise ConfigError("geometry.boss_radius: must lie between the journal bore radius and inner_radius")
        if not (self.web_hole_radius < self.pin_radius - self.pin_bore_diameter / 2
                and self.pin_radius + self.pin_bore_diameter / 2 < self.inner_radius):
            raise ConfigError("geometry.pin_radius: pin bores must lie between web_hole_radius and inner_radius")
        if not (self.wall < self.web_x - self.web_thickness / 2 and self.web_x + self.web_thickness / 2 < self.inner_length - self.wall):
            raise ConfigError(f"geometry.web_x: web must lie between the end plates (wall..{self.inner_length - self.wall:.3f} m)")
        for x in self.isolator_rows_x:
            if not (self.isolator_diameter / 2 < x < self.inner_length - self.isolator_diameter / 2):
                raise ConfigError(f"geometry.isolator_rows_x: {x} m outside the inner shell (0..{self.inner_length} m)")
        if self.outer_opening_radius <= self.boss_radius:
            raise ConfigError("geometry.outer_opening_radius: must exceed boss_radius (the shells must not touch)")
        if self.base_depth <= self.outer_tube_outer_radius + self.base_thickness:
            raise ConfigError("geometry.base_depth: base must lie below the outer tube")

    # ---------------------------------------------------------------- derived quantities
    @property
    def inner_outer_radius(self) -> float:
        return self.inner_radius + self.wall

    @property
    def outer_tube_inner_radius(self) -> float:
        return self.inner_outer_radius + self.gap

    @property
    def outer_tube_outer_radius(self) -> float:
        return self.outer_tube_inner_radius + self.wall

    @property
    def outer_x_range(self) -> tuple[float, float]:
        return (-self.outer_overhang - self.wall, self.inner_length + self.outer_overhang + self.wall)

    def pin_angles(self) -> np.ndarray:
        return 2 * np.pi * np.arange(self.n_pins) / self.n_pins

    def masters(self) -> dict[str, np.ndarray]:
        """Master node positions: bore centres on their mid-planes."""
        bore_len = self.wall + self.boss_height
        m = {"in": np.array([self.wall - bore_len / 2, 0.0, 0.0]),
             "out": np.array([self.inner_length - self.wall + bore_len / 2, 0.0, 0.0])}
        for j, psi in enumerate(self.pin_angles()):
            m[f"m{j + 1}"] = np.array([self.web_x, self.pin_radius * math.sin(psi), self.pin_radius * math.cos(psi)])
        return m

    def bore_axes(self) -> dict[str, tuple[np.ndarray, float, float]]:
        """name -> (centre, radius, half length along X) of each bore."""
        out = {}
        bore_len = self.wall + self.boss_height
        for name, c in self.masters().items():
            if name in ("in", "out"):
                out[name] = (c, self.journal_bore_diameter / 2, bore_len / 2)
            else:
                out[name] = (c, self.pin_bore_diameter / 2, self.web_thickness / 2)
        return out

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["isolator_rows_x"] = list(self.isolator_rows_x)
        return d

    def key(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)
