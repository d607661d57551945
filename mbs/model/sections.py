"""The sections of the gearbox description (:class:`mbs.model.config.GearboxConfig`): one frozen dataclass per
TOML table, each field with its default, unit kind, allowed range and help (:func:`mbs.model.options.option`).

Every value is SI.  Loading, merging over the embedded default and the cross-section checks are in
:mod:`mbs.model.config`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from reduced_case.seats import DEFAULT_C_RADIAL_NS_M, DEFAULT_K_RADIAL_N_M, DEFAULT_N_ISOLATORS, N_MAX, N_MIN

from ..bearings import THEORIES as BEARING_THEORIES
from .options import option
from gearbox_base.units import ConfigError

DEG = math.pi / 180.0


@dataclass(frozen=True)
class Operating:
    input_torque: float = option(3183.0, "torque", 0.0, 1e8, "input torque on sun s1 [N·m] (paper: 3183)", lo_open=True,
                                 plausible=(1.0, 1e6, "marine gearbox input torques"))
    input_speed: float = option(3000 * 2 * math.pi / 60, "angular_velocity", 0.0, 1e5,
                                "input speed of sun s1 [rad/s] (paper: 3000 r/min)", lo_open=True,
                                plausible=(1.0, 2000.0, "about 10 to 19000 r/min"))
    gravity: float = option(9.81, "acceleration", 0.0, 100.0, "gravitational acceleration, along −Y [m/s²]")


@dataclass(frozen=True)
class Stage:
    z_sun: int = option(41, None, 6, 1000, "sun teeth", integer=True)
    z_planet: int = option(94, None, 6, 1000, "planet teeth", integer=True)
    z_ring: int = option(229, None, 12, 3000, "ring teeth (internal)", integer=True)
    n_planets: int = option(3, None, 2, 12, "number of equally spaced planets", integer=True)
    module: float = option(2.5e-3, "length", 0.0, 0.1, "normal module [m]", lo_open=True)
    helix_angle: float = option(25 * DEG, "angle", 0.0, 45 * DEG, "helix angle β [rad]")
    pressure_angle: float = option(20 * DEG, "angle", 10 * DEG, 30 * DEG, "normal pressure angle αn [rad]")
    face_width: float = option(0.120, "length", 0.0, 2.0, "total face width of the herringbone (both helices) [m]", lo_open=True)
    herringbone: bool = option(True, None, doc="two opposite helices of width face_width/2 (paper: herringbone)")

    def validate(self, path: str):
        if self.z_ring != self.z_sun + 2 * self.z_planet:
            raise ConfigError(f"{path}.z_ring: coaxiality needs z_ring = z_sun + 2·z_planet = "
                              f"{self.z_sun + 2 * self.z_planet}, got {self.z_ring}")
        if (self.z_sun + self.z_ring) % self.n_planets:
            raise ConfigError(f"{path}.n_planets: equal spacing needs (z_sun + z_ring) divisible by n_planets; "
                              f"({self.z_sun}+{self.z_ring})/{self.n_planets} is not an integer")
        # neighbouring planets must not touch: tip diameter < 2·a·sin(π/N)
        a = (self.z_sun + self.z_planet) * self.module / (2 * math.cos(self.helix_angle))
        da = self.z_planet * self.module / math.cos(self.helix_angle) + 2 * self.module
        if da >= 2 * a * math.sin(math.pi / self.n_planets):
            raise ConfigError(f"{path}.n_planets: {self.n_planets} planets of tip diameter {da*1e3:.1f} mm "
                              f"overlap on a {2*a*1e3:.1f} mm planet circle")


def encased_default() -> "Stage":
    """The encased stage of Table 2."""
    return Stage(z_sun=91, z_planet=59, z_ring=209, n_planets=5, face_width=0.160)


@dataclass(frozen=True)
class Toothing:
    """One floating member (tooth coupling) of Table 2."""
    z: int = option(251, None, 6, 3000, "teeth", integer=True)
    modules: tuple = option((2.5e-3, 2e-3), "length", 0.0, 0.1, "normal modules of its two toothings [m]", lo_open=True)
    face_widths: tuple = option((0.020, 0.040), "length", 0.0, 1.0, "face widths of its two toothings [m]", lo_open=True)
    helix_angles: tuple = option((25 * DEG, 0.0), "angle", 0.0, 45 * DEG, "helix angles of its two toothings [rad]")

    def validate(self, path):
        for name in ("modules", "face_widths", "helix_angles"):
            if len(getattr(self, name)) != 2:
                raise ConfigError(f"{path}.{name}: give two values (one per toothing)")


@dataclass(frozen=True)
class Floating:
    """Intermediate floating members g1, g2 and floating rings f1, f2 (Table 2)."""
    g1: Toothing = option(lambda: Toothing(251, (2.5e-3, 2e-3), (0.020, 0.040), (25 * DEG, 0.0)))
    f1: Toothing = option(lambda: Toothing(375, (2e-3, 2e-3), (0.030, 0.050), (0.0, 0.0)))
    g2: Toothing = option(lambda: Toothing(231, (2.5e-3, 2e-3), (0.020, 0.040), (25 * DEG, 0.0)))
    f2: Toothing = option(lambda: Toothing(348, (2e-3, 2e-3), (0.030, 0.050), (0.0, 0.0)))
    engaged_fraction: float = option(0.5, None, 0.0, 1.0, "fraction of coupling teeth carrying load "
                                     "(rule: torsional stiffness = fraction·z·c'·b·r², ISO 6336 c')", lo_open=True)
    support_stiffness: float = option(1.0e8, "stiffness", 0.0, 1e12, "radial support stiffness K_r1, K_s2, K_r2 of the "
                                      "floating members [N/m] (Lin & Parker 1999 order of bearing stiffness)", lo_open=True)
    damping_ratio: float = option(0.05, None, 0.0, 1.0, "damping ratio of coupling and support springs [-]")
    carried: str = option("weight", None, doc="what the translating ends of each chain (r1/s2, r2/c) carry of its "
                          "floating members: 'weight' (a static load: their tooth couplings float radially, so the "
                          "ends do not carry their inertia at the mesh frequencies) or 'mass' (weight and "
                          "translational inertia, as if rigidly held)", choices=("weight", "mass"))


@dataclass(frozen=True)
class Material:
    density: float = option(7850.0, "density", 0.0, 3e4, "gear steel density [kg/m³]", lo_open=True)
    youngs_modulus: float = option(2.06e11, "pressure", 0.0, 1e13, "gear steel Young's modulus [Pa]", lo_open=True)
    shear_modulus: float = option(7.9e10, "pressure", 0.0, 1e13, "shaft shear modulus [Pa]", lo_open=True)


@dataclass(frozen=True)
class Masses:
    """Parameters of the blank rules used to derive masses and inertias (see mbs.model.train)."""
    sun_bore_ratio: float = option(0.3, None, 0.0, 0.9, "sun bore radius / root radius (input shaft spline) [-]")
    ring_rim_modules: float = option(6.0, None, 1.0, 50.0, "ring rim thickness beyond root, in modules [-]")
    floating_rim_modules: float = option(8.0, None, 1.0, 50.0, "floating member radial thickness, in modules [-]")
    carrier_plate_ratio: float = option(0.3, None, 0.05, 2.0, "each carrier cheek plate thickness / stage face width [-]")
    output_shaft_length: float = option(1.0, "length", 0.0, 50.0, "free length of the output shaft to the load [m]", lo_open=True)
    output_shaft: bool = option(True, None, doc="the carrier's output shaft inside the case, a solid steel cylinder of the "
                                "journal diameter from the carrier's output cheek to the output journal, is part of the "
                                "carrier body (its mass, inertia and mass centre; mass.output_shaft etc. overridable)")
    shaft_allowable_shear: float = option(40e6, "pressure", 0.0, 1e9, "allowable shear stress of the carrier shaft "
                                          "(diameter rule d = (16T/πτ)^(1/3)) [Pa]", lo_open=True)


@dataclass(frozen=True)
class MeshSettings:
    stiffness_model: str = option("iso6336", None, doc="mean mesh stiffness rule", choices=("iso6336",))
    C_M: float = option(0.8, None, 0.1, 2.0, "ISO 6336-1 correction factor C_M [-]")
    C_R: float = option(1.0, None, 0.1, 2.0, "ISO 6336-1 gear blank factor C_R [-]")
    harmonics: int = option(5, None, 0, 20, "number of mesh-stiffness harmonics (paper: 5)", integer=True)
    damping_ratio: float = option(0.07, None, 0.0, 1.0, "mesh damping ratio ζ, c = 2ζ√(k m_eq) (Kahraman 1994: 0.03–0.17) [-]",
                                  plausible=(0.01, 0.2, "measured gear meshes, Kahraman 1994: 0.03-0.17"))
    phasing: str = option("parker2004", None, doc="mesh phasing rule between planets", choices=("parker2004", "in_phase"))


@dataclass(frozen=True)
class Bearings:
    theory: str = option("finite", None, doc="journal-bearing theory", choices=tuple(BEARING_THEORIES))
    oil_iso_vg: float = option(68.0, None, 2.0, 3200.0, "oil ISO viscosity grade [cSt at 40 °C]")
    oil_temperature: float = option(60.0, "temperature", -20.0, 200.0, "oil film temperature [°C]")
    oil_density: float = option(870.0, "density", 500.0, 1500.0, "oil density [kg/m³]")
    clearance_rule: str = option("vogelpohl", None, doc="radial clearance rule (Vogelpohl: 2c/D = 0.8e-3·v^0.25, v in m/s)",
                                 choices=("vogelpohl", "ratio"))
    clearance_ratio: float = option(1.5e-3, None, 1e-5, 0.05, "2c/D when clearance_rule = 'ratio' [-]")
    planet_pin_ratio: float = option(0.5, None, 0.1, 0.9, "planet journal diameter / planet root diameter [-]")
    planet_length_ratio: float = option(1.0, None, 0.1, 3.0, "planet journal L/D, capped at the face width [-]")
    carrier_length_ratio: float = option(0.6, None, 0.1, 3.0, "carrier journal L/D [-]")
    speed_floor: float = option(1.0, "angular_velocity", 0.0, 1e3, "minimum journal speed used in the coefficients [rad/s]", lo_open=True)


@dataclass(frozen=True)
class Errors:
    iso1328_grade: float = option(5.0, None, 1.0, 11.0, "ISO 1328-1 accuracy grade Q of all gears [-]")
    eccentricity: bool = option(True, None, doc="run-out eccentricity F_r/2 of every gear at its rotation frequency")
    pin_position_error: float = option(6.4e-6, "length", 0.0, 1e-3, "tangential pin position error of planet 1 of each "
                                       "stage [m] (rule: single pitch deviation f_pt of grade Q at the pin circle, ISO 1328-1)")
    transmission_error: bool = option(False, None, doc="profile transmission error f_fα/2 at the mesh frequency (ISO 1328)")
    # per-member values: each entry replaces the rule above for its gear, planet or mesh (names as in
    # `gearbox info`: gears s1, p1.., r1, s2, m1.., r2; meshes sp1.., rp1.., sm1.., rm1..)
    eccentricity_values: dict = option({}, "length", 0.0, 1e-3, "run-out eccentricity [m] of the named gears, "
                                       "replacing the F_r/2 rule (and the eccentricity switch) for them")
    eccentricity_phases: dict = option({}, "angle", -1e3, 1e3, "angle [rad] of the named gears' eccentricity vector "
                                       "at t = 0, from H towards V in the stage frame (default 0)")
    pin_errors_tangential: dict = option({}, "length", -1e-3, 1e-3, "tangential pin position error [m] of the named "
                                         "planets, replacing pin_position_error (planet 1) for them")
    pin_errors_radial: dict = option({}, "length", -1e-3, 1e-3, "radial pin position error [m] of the named planets "
                                     "(outward positive; default 0)")
    te_amplitudes: dict = option({}, "length", 0.0, 1e-3, "transmission-error amplitude [m] at the mesh frequency of the "
                                 "named meshes, replacing the f_fα/2 rule (and the transmission_error switch) for them")
    te_phases: dict = option({}, "angle", -1e3, 1e3, "phase [rad] of the named meshes' transmission error, added to the "
                             "mesh's stiffness phase (default 0)")


#: [case] fields that shape the default twin-layer case; a case file carries its own, so they are refused with it
CASE_FILE_FIXES = ("n_isolators", "isolator_stiffness", "isolator_damping", "inner_shell_mass_scale",
                   "isolator_rows", "seat_layout")


@dataclass(frozen=True)
class Case:
    model: str = option("reduced", None, doc="gearbox case: 'reduced' (Craig-Bampton twin-layer case) or 'rigid' (bores fixed)",
                        choices=("reduced", "rigid"))
    n_isolators: int = option(DEFAULT_N_ISOLATORS, None, N_MIN, N_MAX, "number of cylindrical vibration isolators (paper: 3–18)", integer=True)
    isolator_stiffness: float = option(DEFAULT_K_RADIAL_N_M, "stiffness", 0.0, 1e12, "radial isolator stiffness [N/m] (paper 7.3e6)", lo_open=True,
                                       plausible=(1e5, 1e10, "rubber and wire-rope isolators; the paper sweeps 1e7-8e8"))
    isolator_damping: float = option(DEFAULT_C_RADIAL_NS_M, "damping", 0.0, 1e10, "radial isolator damping [N·s/m] (paper 6.6e5)",
                                     plausible=(1e2, 1e7, "elastomer isolators"))
    file: str = option("", None, doc="path of a reduced-case .npz to use instead of the default twin-layer case "
                       "(relative to the file that names it)")
    mesh: str = option("", None, doc="your own case mesh, reduced here and seated with this [case]'s isolators: a .msh "
                       "or .inp whose groups carry the twin-layer convention's names, or a mesh TOML mapping its own "
                       "names onto them (reduced_case.mesh_groups); relative to the file that names it")
    inner_shell_mass_scale: float = option(1.0, None, 0.1, 10.0, "uniform density factor of the inner shell of the "
                                           "default twin-layer case (sensitivity studies) [-]")
    isolator_rows: tuple = option((), "length", 0.0, 10.0, "axial positions of the isolator rings of the default "
                                  "twin-layer case [m] (empty: the geometry's one ring at mid-length; others are "
                                  "meshed and reduced once, then cached)")
    seat_layout: str = option("even", None, doc="seats of the isolators on the default case's candidate seats: 'even' "
                              "(evenly spaced from the top, the paper's) or 'bottom' (the seats of the 20° pattern "
                              "nearest to the bottom: a cradle; = 'even' at 18)", choices=("even", "bottom"))

    def validate(self, path):
        if self.file and self.mesh:
            raise ConfigError(f"{path}.mesh: give either a case file (reduced, its isolators fixed) or a case mesh "
                              f"(reduced here with the config's isolators), not both")
        if not self.file:
            return
        defaults = type(self)()
        for name in CASE_FILE_FIXES:
            if getattr(self, name) != getattr(defaults, name):
                raise ConfigError(f"{path}.{name}: a case file carries its own isolators and shells, so {name} "
                                  f"cannot be applied to it; remove {path}.{name} or {path}.file")


@dataclass(frozen=True)
class Solver:
    n_mesh_periods: int = option(1600, None, 10, 10 ** 6, "differential-stage mesh periods in the output window", integer=True)
    samples_per_period: int = option(32, None, 8, 1024, "time samples per differential mesh period", integer=True)
    static_iterations: int = option(6, None, 1, 50, "bearing-load / static-solution iterations per theory", integer=True)
    static_tolerance: float = option(0.02, None, 1e-9, 1.0, "relative change of the planet-bearing loads that ends the iteration [-]")
    exact_tolerance: float = option(1e-9, None, 1e-14, 1e-3, "exact periodic solver: relative GMRES residual and "
                                    "line-pruning threshold (x the largest forcing line) [-]")


@dataclass(frozen=True)
class Coupling:
    """How the planar gear train is attached to the 3D case (the seam of the paper's subject).

    The physical forms are the defaults; each paper form is an option that ``gearbox check``
    names in the rigid-body checks it fails."""
    carrier_tilt: bool = option(True, None, doc="the carrier gets tilt DOFs rH, rV and each journal sits at its own "
                                "axial station (false: the paper's one (H, V) for both journals; a rigid tilt of the "
                                "case then loads them)")
    carrier_bearing_coupling: str = option("exact", None, doc="law of fixed-frame elements (carrier journals, "
                                           "case-referenced supports) on carrier-frame bodies: 'exact' (periodic in the "
                                           "carrier angle) or 'paper' (Eq. 5: constant, exact at φ = 0 only)",
                                           choices=("exact", "paper"))
    support_reference: str = option("case", None, doc="what the floating-member supports K_r1, K_s2, K_r2 push "
                                    "against: 'case' (the case's motion at the member's centre, from the nearest "
                                    "masters) or 'ground' (the paper's Eqs. 19/21 as written)", choices=("case", "ground"))
    encased_pins: str = option("rigid_pin", None, doc="encased planet bearings: 'rigid_pin' (at the gear plane, the pin "
                               "bore's motion carried there rigidly by the master's rotation) or 'bore_master' (the "
                               "master's translation, the paper's X_mj^g)", choices=("rigid_pin", "bore_master"))


@dataclass(frozen=True)
class LumpedStage:
    """A single simple planetary stage with lumped parameters (Lin & Parker 1999 form).

    Rotational coordinates are u = r·θ with r the base radius (carrier: planet
    circle radius).  Bearings are isotropic springs to ground (sun, ring,
    carrier) or to the carrier (planets).
    """
    n_planets: int = option(3, None, 1, 20, "number of equally spaced planets", integer=True)
    mass_sun: float = option(0.4, "mass", 0.0, 1e6, "sun mass [kg]", lo_open=True)
    mass_ring: float = option(2.35, "mass", 0.0, 1e6, "ring mass [kg]", lo_open=True)
    mass_carrier: float = option(5.43, "mass", 0.0, 1e6, "carrier mass [kg]", lo_open=True)
    mass_planet: float = option(0.66, "mass", 0.0, 1e6, "planet mass [kg]", lo_open=True)
    I_r2_sun: float = option(0.39, "mass", 0.0, 1e6, "sun I/r_b² [kg]", lo_open=True)
    I_r2_ring: float = option(3.0, "mass", 0.0, 1e6, "ring I/r_b² [kg]", lo_open=True)
    I_r2_carrier: float = option(6.29, "mass", 0.0, 1e6, "carrier I/r_c² [kg]", lo_open=True)
    I_r2_planet: float = option(0.61, "mass", 0.0, 1e6, "planet I/r_b² [kg]", lo_open=True)
    base_radius_sun: float = option(0.0387, "length", 0.0, 10.0, "sun base radius [m]", lo_open=True)
    base_radius_ring: float = option(0.1375, "length", 0.0, 10.0, "ring base radius [m]", lo_open=True)
    carrier_radius: float = option(0.0884, "length", 0.0, 10.0, "planet circle radius [m]", lo_open=True)
    base_radius_planet: float = option(0.05015, "length", 0.0, 10.0, "planet base radius [m]", lo_open=True)
    pressure_angle_sun: float = option(24.6 * DEG, "angle", 0.0, 45 * DEG, "sun-planet operating pressure angle [rad]")
    pressure_angle_ring: float = option(24.6 * DEG, "angle", 0.0, 45 * DEG, "ring-planet operating pressure angle [rad]")
    k_mesh_sun: float = option(5e8, "stiffness", 0.0, 1e13, "sun-planet mesh stiffness [N/m]", lo_open=True)
    k_mesh_ring: float = option(5e8, "stiffness", 0.0, 1e13, "ring-planet mesh stiffness [N/m]", lo_open=True)
    k_bearing_sun: float = option(1e8, "stiffness", 0.0, 1e13, "sun translational bearing stiffness [N/m]")
    k_bearing_ring: float = option(1e8, "stiffness", 0.0, 1e13, "ring translational bearing stiffness [N/m]")
    k_bearing_carrier: float = option(1e8, "stiffness", 0.0, 1e13, "carrier translational bearing stiffness [N/m]")
    k_bearing_planet: float = option(1e8, "stiffness", 0.0, 1e13, "planet bearing stiffness (to carrier) [N/m]")
    k_torsion_sun: float = option(0.0, "stiffness", 0.0, 1e13, "sun torsional support as k_u on u = r θ [N/m]")
    k_torsion_ring: float = option(1e9, "stiffness", 0.0, 1e13, "ring torsional support as k_u on u = r θ [N/m]")
    k_torsion_carrier: float = option(0.0, "stiffness", 0.0, 1e13, "carrier torsional support as k_u on u = r θ [N/m]")
    carrier_speed: float = option(0.0, "angular_velocity", -1e5, 1e5, "carrier speed Ω [rad/s] (gyroscopic terms)")
    sun_speed: float = option(0.0, "angular_velocity", -1e5, 1e5, "sun speed [rad/s] (sets the mesh frequency)")
    sun_torque: float = option(0.0, "torque", -1e8, 1e8, "torque on the sun [N·m]")
    mesh_damping_ratio: float = option(0.0, None, 0.0, 1.0, "mesh damping ratio [-]")
    stiffness_harmonic: float = option(0.0, None, 0.0, 0.9, "relative amplitude of a first mesh-stiffness harmonic [-]")
    ring_phase: float = option(0.0, None, -1.0, 1.0, "ring-mesh phase relative to the sun mesh [cycles]")
    pin_position_errors: tuple = option((), "length", -1e-3, 1e-3, "tangential pin position error of each planet [m]")

    def validate(self, path):
        if self.pin_position_errors and len(self.pin_position_errors) != self.n_planets:
            raise ConfigError(f"{path}.pin_position_errors: give one value per planet ({self.n_planets})")


#: The config's tables and the section class of each
SECTIONS = {"operating": Operating, "differential": Stage, "encased": Stage, "floating": Floating,
             "material": Material, "masses": Masses, "mesh": MeshSettings, "bearings": Bearings,
             "errors": Errors, "case": Case, "solver": Solver, "coupling": Coupling}
