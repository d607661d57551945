"""Build the compound gear train (bodies, meshes, bearings, couplings) from a config.

Every quantity the paper does not give is derived here by a named rule (the rules themselves
in :mod:`mbs.model.train_rules`); each derivation is recorded in ``GearTrain.derivations`` as
``(quantity, value, unit, rule)`` so ``gearbox info`` can show it, and any
of them can be replaced through ``[overrides]`` (``mass.s1``, ``inertia.c``,
``k_mesh.sp1``, ``c_mesh.rm2``, ``k_torsion.f1-s2``, ``k_support.r1``).

Body names: differential stage ``s1, p1..pN, r1``; floating members ``g1, f1,
g2, f2`` (torsion only); encased stage ``s2, m1..mM, r2``; carrier ``c``.
Bearing names: ``input``, ``output`` (carrier journals), ``planet_diff_i``,
``planet_enc_j``.  Mesh names: ``sp_i``, ``rp_i`` (differential), ``sm_j``,
``rm_j`` (encased).

One builder per part, in the order the derivations are listed: each stage (bodies, then meshes),
the floating members, the carrier, the tooth couplings, the supports, the journal bearings.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import gears as G
from .config import GearboxConfig
from gearbox_base.frames import e_r
from .kinematics import Kinematics, compound_kinematics
from .stations import Stations, derive_stations
from .lumped import build_lumped_stage
from .elements import Body, GearMesh, GearTrain, Load, Support, TorsionSpring
from .journals import build_journal_bearings
from .stage import mesh_phases, planet_angles, planet_ring_line, sun_planet_line
from .train_rules import (Recorder, annulus, gamma_ring_sun, iso1328_profile_form, iso1328_total_pitch,
                          planet_pin_diameter, shaft_diameter)
from gearbox_base.units import ConfigError

ECCENTRICITY_RULE = "F_r/2, F_r = 0.8·F_p (ISO 1328-1/-2, grade Q)"


@dataclass
class _Build:
    """What the stage builders share and fill: the config, its kinematics, the derivation recorder, the
    axial stations and the parts of the train as they are made."""
    cfg: GearboxConfig
    kin: Kinematics
    rec: Recorder
    stations: Stations
    bodies: dict = field(default_factory=dict)          # name -> Body, in the order built
    meshes: list = field(default_factory=list)
    bearings: list = field(default_factory=list)
    springs: list = field(default_factory=list)
    supports: list = field(default_factory=list)
    stages: dict = field(default_factory=dict)          # stage name -> GearTrain.stages entry
    floating_mass: dict = field(default_factory=dict)   # floating member -> its mass [kg], carried by others

    def add(self, *bodies: Body) -> None:
        for b in bodies:
            self.bodies[b.name] = b


@dataclass(frozen=True)
class _StageGeometry:
    """Gear geometry of one simple stage: radii [m], transverse pressure angle [rad], contact ratios [-]."""
    at: float
    rs: float
    rp: float
    rr: float
    rbs: float
    rbp: float
    rbr: float
    eps_sp: float
    eps_rp: float
    eps_b: float
    psis: list

    @classmethod
    def of(cls, st) -> "_StageGeometry":
        mn, an, beta = st.module, st.pressure_angle, st.helix_angle
        rs, rp, rr = (G.pitch_radius(z, mn, beta) for z in (st.z_sun, st.z_planet, st.z_ring))
        rbs, rbp, rbr = (G.base_radius(z, mn, an, beta) for z in (st.z_sun, st.z_planet, st.z_ring))
        b_helix = st.face_width / 2 if st.herringbone else st.face_width
        return cls(G.transverse_pressure_angle(an, beta), rs, rp, rr, rbs, rbp, rbr,
                   G.transverse_contact_ratio(st.z_sun, st.z_planet, mn, an, beta),
                   G.transverse_contact_ratio(st.z_planet, st.z_ring, mn, an, beta, internal=True),
                   G.overlap_ratio(b_helix, mn, beta), planet_angles(st.n_planets))


def build_train(cfg: GearboxConfig, case=None, bearing_loads: dict | None = None,
                theory: str | None = None) -> GearTrain:
    """The compound train of ``cfg``.  ``bearing_loads`` (name -> (2,) N) sets the loads used for
    the journal-bearing coefficients (from a static solution); without it a rigid estimate is used.
    ``theory`` overrides ``bearings.theory`` (used while iterating the loads)."""
    if cfg.lumped_stage is not None:
        return build_lumped_stage(cfg.lumped_stage, cfg.operating.gravity)
    kin = compound_kinematics(cfg)
    rec = Recorder([], dict(cfg.overrides), set())
    b = _Build(cfg, kin, rec, derive_stations(case, cfg, rec))
    d_shaft = rec("geometry.carrier_journal_diameter", shaft_diameter(kin.torque_out, cfg.masses.shaft_allowable_shear),
                  "m", "d = (16·T_out/(π·τ_allow))^(1/3)")
    _build_stage(b, "differential", cfg.differential, "carrier")
    _build_stage(b, "encased", cfg.encased, "fixed")
    _build_floating_members(b)
    _build_carrier(b, d_shaft)
    _hang_floating_members(b)
    _build_tooth_couplings(b, d_shaft)
    _build_supports(b)
    build_journal_bearings(b, d_shaft, dict(bearing_loads or {}), theory)
    unused = set(cfg.overrides) - rec.used
    if unused:
        key = sorted(unused)[0]
        raise ConfigError(f"overrides.{key}: no derived quantity of that name; see `gearbox info` for the names")

    # body order of the paper's Eq. 1: s1, p, r1, g1, f1, s2, m, r2, g2, f2, c
    order = ["s1"] + b.stages["differential"]["planets"] + ["r1", "g1", "f1", "s2"] + \
        b.stages["encased"]["planets"] + ["r2", "g2", "f2", "c"]
    loads_t = [Load("s1", kin.torque_s1), Load("c", -kin.torque_out)]
    return GearTrain([b.bodies[n] for n in order], b.meshes, b.bearings, b.springs, b.supports, loads_t,
                     carrier_speed=kin.omega_c, gravity=cfg.operating.gravity, case=case, centrifugal=True,
                     frequencies_Hz=kin.frequencies_Hz, stages=b.stages, derivations=rec.rows,
                     frame_coupling=cfg.coupling.carrier_bearing_coupling, drive_line=("c-load",),
                     case_points=dict(b.stations.case_points))


def _stage_motion(kin: Kinematics, sname: str) -> tuple[float, float, float, float, float]:
    """(sun, planet, ring speeds in the stage frame [rad/s], torque sense ±1, mesh frequency [Hz])."""
    if sname == "differential":
        return (kin.omega_s1 - kin.omega_c, kin.omega_p_rel, kin.omega_r1 - kin.omega_c,
                math.copysign(1.0, kin.torque_s1), kin.f1)
    # r1's torque drives s2 through g1/f1
    return kin.omega_s2, kin.omega_m, kin.omega_r2, math.copysign(1.0, kin.torque_r1), kin.f2


def _build_stage(b: _Build, sname: str, st, frame: str) -> None:
    """Sun, planets and ring of one stage (blank rules, eccentricities) and its sun and ring meshes."""
    g = _StageGeometry.of(st)
    w_s, w_p, w_r, sense, f_mesh = _stage_motion(b.kin, sname)
    sun, planets, ring, d_pin, r_root_p = _stage_bodies(b, sname, st, frame, g, (w_s, w_p, w_r))
    kbar_sp, kbar_rp, g_rs = _stage_meshes(b, sname, st, g, (sun, planets, ring), sense, f_mesh)
    b.stages[sname] = dict(n_planets=st.n_planets, sun=sun.name, ring=ring.name, planets=[p.name for p in planets],
                           R=g.rs + g.rp, eps_alpha_sp=g.eps_sp, eps_alpha_rp=g.eps_rp, eps_beta=g.eps_b, k_sp=kbar_sp,
                           k_rp=kbar_rp, gamma_rs=g_rs, sense=sense, f_mesh=f_mesh, psi=g.psis,
                           d_pin=d_pin, r_root_planet=r_root_p)
    b.add(sun, *planets, ring)


def _stage_bodies(b: _Build, sname: str, st, frame: str, g: _StageGeometry, speeds: tuple):
    """(sun, planets, ring, planet journal diameter [m], planet root radius [m]) of one stage."""
    cfg, rec = b.cfg, b.rec
    rho, Q, mn, beta = cfg.material.density, cfg.errors.iso1328_grade, st.module, st.helix_angle
    w_s, w_p, w_r = speeds
    tag, ptag = ("1", "p") if sname == "differential" else ("2", "m")
    r_root_s = G.root_radius(st.z_sun, mn, beta)
    r_root_p = G.root_radius(st.z_planet, mn, beta)
    r_root_r = G.root_radius(st.z_ring, mn, beta, internal=True)
    d_pin = planet_pin_diameter(st, cfg.bearings.planet_pin_ratio)
    ms, Is = annulus(rho, g.rs, cfg.masses.sun_bore_ratio * r_root_s, st.face_width)
    mp, Ip = annulus(rho, g.rp, d_pin / 2, st.face_width)
    mr, Ir = annulus(rho, r_root_r + cfg.masses.ring_rim_modules * mn, g.rr, st.face_width)
    sun, ring = f"s{tag}", f"r{tag}"
    ms = rec(f"mass.{sun}", ms, "kg", "steel annulus: pitch radius to bore = sun_bore_ratio·root radius, face width")
    Is = rec(f"inertia.{sun}", Is, "kg·m²", "annulus ½m(ro²+ri²)")
    mr = rec(f"mass.{ring}", mr, "kg", "steel annulus: pitch radius to root + ring_rim_modules·mn")
    Ir = rec(f"inertia.{ring}", Ir, "kg·m²", "annulus ½m(ro²+ri²)")

    def ecc(r):
        return (0.5 * 0.8 * iso1328_total_pitch(mn, 2 * r, Q)) if cfg.errors.eccentricity else 0.0

    e_s = rec(f"eccentricity.{sun}", ecc(g.rs), "m", ECCENTRICITY_RULE)
    e_r_ = rec(f"eccentricity.{ring}", ecc(g.rr), "m", ECCENTRICITY_RULE)
    e_p = rec(f"eccentricity.{ptag}", ecc(g.rp), "m", ECCENTRICITY_RULE)
    x_plane = b.stations.differential if sname == "differential" else b.stations.encased
    e_s, ph_s = _gear_eccentricity(rec, cfg.errors, sun, e_s)
    e_r_, ph_r = _gear_eccentricity(rec, cfg.errors, ring, e_r_)
    sun_body = Body(sun, frame, ms, Is, g.rbs, speed=w_s, eccentricity=e_s, eccentricity_phase=ph_s, station=x_plane)
    ring_body = Body(ring, frame, mr, Ir, g.rbr, speed=w_r, eccentricity=e_r_, eccentricity_phase=ph_r, station=x_plane)
    planets = []
    R = g.rs + g.rp
    for i, psi in enumerate(g.psis, 1):
        name = f"{ptag}{i}"
        m_i = rec(f"mass.{name}", mp, "kg", "steel annulus: pitch radius to journal bore (planet_pin_ratio·root dia.)")
        I_i = rec(f"inertia.{name}", Ip, "kg·m²", "annulus ½m(ro²+ri²)")
        e_i, ph_i = _gear_eccentricity(rec, cfg.errors, name, e_p)
        planets.append(Body(name, frame, m_i, I_i, g.rbp, center=R * e_r(psi), axis_angle=psi, speed=w_p,
                            eccentricity=e_i, eccentricity_phase=ph_i, station=x_plane))
    return sun_body, planets, ring_body, d_pin, r_root_p


def _stage_meshes(b: _Build, sname: str, st, g: _StageGeometry, members: tuple, sense: float, f_mesh: float):
    """The sun and ring meshes of every planet of one stage -> (mean sun-mesh stiffness, mean ring-mesh
    stiffness [N/m], ring-sun phase [cycles])."""
    cfg, rec = b.cfg, b.rec
    sun_body, planets, ring_body = members
    mn, an, beta, width = st.module, st.pressure_angle, st.helix_angle, st.face_width
    ptag = "p" if sname == "differential" else "m"
    kbar_sp = G.iso6336_mesh_stiffness(G.iso6336_single_tooth_stiffness(
        st.z_sun, st.z_planet, beta, an, C_M=cfg.mesh.C_M, C_R=cfg.mesh.C_R), g.eps_sp, width)
    kbar_rp = G.iso6336_mesh_stiffness(G.iso6336_single_tooth_stiffness(
        st.z_planet, st.z_ring, beta, an, internal=True, C_M=cfg.mesh.C_M, C_R=cfg.mesh.C_R), g.eps_rp, width)
    H = cfg.mesh.harmonics
    A_sp, B_sp = G.fourier_coefficients(g.eps_sp, g.eps_b, H) if H else (np.zeros(0), np.zeros(0))
    A_rp, B_rp = G.fourier_coefficients(g.eps_rp, g.eps_b, H) if H else (np.zeros(0), np.zeros(0))
    g_rs = gamma_ring_sun(st.z_planet, mn, an, beta, st.z_sun, st.z_ring)
    g_s, g_r = mesh_phases(st.z_sun, st.z_ring, g.psis, sun_body.speed, ring_body.speed, g_rs, cfg.mesh.phasing)
    ffa = iso1328_profile_form(mn, 2 * g.rs, cfg.errors.iso1328_grade)
    for i, (psi, pl) in enumerate(zip(g.psis, planets), 1):
        for kind, a, bb, kbar, A, B, ph, line in (
                ("external", sun_body, pl, kbar_sp, A_sp, B_sp, g_s[i - 1], sun_planet_line(psi, g.rbs, g.at, sense)),
                ("internal", pl, ring_body, kbar_rp, A_rp, B_rp, g_r[i - 1], planet_ring_line(psi, g.rbr, g.at, sense))):
            mname = ("s" if kind == "external" else "r") + ptag + str(i)
            k = rec(f"k_mesh.{mname}", kbar, "N/m", "ISO 6336-1 method B: c'(0.75εα+0.25)·b")
            m_eq = 1.0 / (1.0 / a.m_eq + 1.0 / bb.m_eq)
            c = rec(f"c_mesh.{mname}", 2 * cfg.mesh.damping_ratio * math.sqrt(k * m_eq), "N·s/m",
                    "2ζ√(k·m_eq), m_eq of the two members' I/r_b²")
            pt, n = line
            lines = [ln for ln in (_eccentricity_line(a, n), _eccentricity_line(bb, -n)) if ln]
            te = cfg.errors.te_amplitudes.get(mname, 0.5 * ffa if cfg.errors.transmission_error else 0.0)
            if te:
                lines.append((f_mesh, te * np.exp(1j * (cfg.errors.te_phases.get(mname, 0.0) - 2 * math.pi * ph))))
            b.meshes.append(GearMesh(mname, sname, kind, a.name, bb.name, pt, n, G.MeshStiffness(k, A * 1.0, B * 1.0),
                                     c, f_mesh, ph, tuple(lines), planet=i))
    return kbar_sp, kbar_rp, g_rs


# each chain of floating members and the two translating members at its ends, which carry its weight
FLOATING_CHAINS = ((("g1", "f1"), ("r1", "s2")), (("g2", "f2"), ("r2", "c")))
CARRIED_RULE = ("half the chain's floating members (g1+f1 | g2+f2) each: a floating sleeve hangs on the teeth "
                "of the members it joins (floating.carried: its weight, or its weight and translational inertia)")


def _build_floating_members(b: _Build) -> None:
    """Floating members g1, f1, g2, f2: torsion DOFs only, thin rings at their pitch radius.  Their mass is
    recorded here and carried by the ends of their chain (:func:`_hang_floating_members`)."""
    cfg = b.cfg
    for name in ("g1", "f1", "g2", "f2"):
        t = getattr(cfg.floating, name)
        r = G.pitch_radius(t.z, t.modules[0], t.helix_angles[0])
        thick = cfg.masses.floating_rim_modules * max(t.modules)
        m, I = annulus(cfg.material.density, r + thick / 2, r - thick / 2, sum(t.face_widths))
        b.floating_mass[name] = b.rec(f"mass.{name}", m, "kg",
                                      "thin ring floating_rim_modules·mn thick at the pitch radius, both widths")
        I = b.rec(f"inertia.{name}", I, "kg·m²", "thin ring floating_rim_modules·mn thick at the pitch radius, both widths")
        b.add(Body(name, "fixed", 0.0, I, r, translation=False))


def _hang_floating_members(b: _Build) -> None:
    """The floating members have no supports of their own: the translating ends of each chain carry them,
    their weight only (``carried_mass``: a static load) or their weight and inertia (added to ``mass``)."""
    as_mass = b.cfg.floating.carried == "mass"
    for members, ends in FLOATING_CHAINS:
        share = sum(b.floating_mass[m] for m in members) / len(ends)
        for end in ends:
            body, m = b.bodies[end], b.rec(f"mass_carried.{end}", share, "kg", CARRIED_RULE)
            b.bodies[end] = replace(body, mass=body.mass + m) if as_mass else \
                replace(body, carried_mass=body.carried_mass + m)


def _build_carrier(b: _Build, d_shaft: float) -> None:
    """Carrier H: two cheek plates and the differential planets' pins (the last gear-train body)."""
    cfg, rec, diff = b.cfg, b.rec, b.cfg.differential
    rho = cfg.material.density
    dR = b.stages["differential"]["R"]
    rp1 = G.pitch_radius(diff.z_planet, diff.module, diff.helix_angle)
    t_plate = cfg.masses.carrier_plate_ratio * diff.face_width
    m_pl, I_pl = annulus(rho, dR + 0.6 * rp1, d_shaft / 2, 2 * t_plate)
    d_pin = b.stages["differential"]["d_pin"]
    m_pin = rho * math.pi * (d_pin / 2) ** 2 * diff.face_width
    n1 = diff.n_planets
    mc = rec("mass.c", m_pl + n1 * m_pin, "kg", "two cheek plates (carrier_plate_ratio·b thick, to R + 0.6·r_p) + pins")
    Ic = rec("inertia.c", I_pl + n1 * m_pin * dR ** 2, "kg·m²", "plates ½m(ro²+ri²) + pins m·R²")
    b_d = diff.face_width
    Idc = rec("inertia_transverse.c", m_pl * ((dR + 0.6 * rp1) ** 2 + (d_shaft / 2) ** 2) / 4
              + m_pl * (t_plate ** 2 / 12 + (b_d / 2 + t_plate / 2) ** 2) + n1 * m_pin * (b_d ** 2 / 12 + dR ** 2 / 2),
              "kg·m²", "plates ¼m(ro²+ri²) + m(t²/12 + (b/2 + t/2)²) + pins m(b²/12 + R²/2), about the differential plane")
    x_c, (m_s, x_s, I_s, Id_s) = b.stations.carrier, _output_shaft(b, d_shaft, b.stations.carrier + b_d / 2 + t_plate)
    m = mc + m_s
    x = rec("station.carrier_mass_centre", (mc * x_c + m_s * x_s) / m, "m", "carrier + output shaft: their mass centre")
    Id = Idc + mc * (x_c - x) ** 2 + Id_s + m_s * (x_s - x) ** 2       # parallel axes to the common centre
    tilt = cfg.coupling.carrier_tilt
    b.add(Body("c", "carrier", m, Ic + I_s, dR, station=x, tilt=tilt, inertia_transverse=Id if tilt else 0.0))


def _output_shaft(b: _Build, d: float, x_start: float) -> tuple[float, float, float, float]:
    """(mass [kg], mass centre station [m], polar inertia, transverse inertia about its own centre [kg·m²]) of
    the carrier's output shaft: a solid cylinder of diameter ``d`` from ``x_start`` (the output cheek) to the
    output journal; zeros without one (``masses.output_shaft = false``, or the journal not beyond the cheek)."""
    L = b.stations.output_journal - x_start
    if not b.cfg.masses.output_shaft or L <= 0:
        return 0.0, x_start, 0.0, 0.0
    rule = "solid steel cylinder of the journal diameter from the carrier's output cheek to the output journal"
    m = b.rec("mass.output_shaft", b.cfg.material.density * math.pi * d ** 2 / 4 * L, "kg", rule)
    x = b.rec("station.output_shaft", x_start + L / 2, "m", "the output shaft's mass centre, midway")
    I = b.rec("inertia.output_shaft", m * d ** 2 / 8, "kg·m²", "solid cylinder ½m(d/2)²")
    Id = b.rec("inertia_transverse.output_shaft", m * (3 * (d / 2) ** 2 + L ** 2) / 12, "kg·m²",
               "solid cylinder m(3r² + L²)/12 about its centre")
    return m, x, I, Id


def _build_tooth_couplings(b: _Build, d_shaft: float) -> None:
    """Torsion springs of the tooth couplings r1-g1-f1-s2 and r2-g2-f2-c, and the output shaft c-load."""
    cfg, fl = b.cfg, b.cfg.floating

    def coupling(a: str, bb: str, t, j: int, width: float, key: str):
        mnj, bj = t.modules[j], t.helix_angles[j]
        c1 = G.iso6336_single_tooth_stiffness(t.z, t.z, bj, cfg.differential.pressure_angle, internal=True,
                                              C_M=cfg.mesh.C_M, C_R=cfg.mesh.C_R)
        rb = G.base_radius(t.z, mnj, cfg.differential.pressure_angle, bj)
        k = b.rec(f"k_torsion.{key}", fl.engaged_fraction * t.z * c1 * width * rb ** 2, "N·m/rad",
                  "tooth coupling: engaged_fraction·z·c'·b·r_b² (ISO 6336 c', internal)")
        Ia, Ib = b.bodies[a].inertia, b.bodies[bb].inertia
        b.springs.append(TorsionSpring(key, a, bb, k, 2 * fl.damping_ratio * math.sqrt(k * Ia * Ib / (Ia + Ib))))

    coupling("r1", "g1", fl.g1, 0, fl.g1.face_widths[0], "r1-g1")
    coupling("g1", "f1", fl.f1, 0, min(fl.g1.face_widths[1], fl.f1.face_widths[0]), "g1-f1")
    coupling("f1", "s2", fl.f1, 1, fl.f1.face_widths[1], "f1-s2")
    coupling("r2", "g2", fl.g2, 0, fl.g2.face_widths[0], "r2-g2")
    coupling("g2", "f2", fl.f2, 0, min(fl.g2.face_widths[1], fl.f2.face_widths[0]), "g2-f2")
    coupling("f2", "c", fl.f2, 1, fl.f2.face_widths[1], "f2-c")
    k_cl = b.rec("k_torsion.c-load", cfg.material.shear_modulus * math.pi * d_shaft ** 4 / 32 / cfg.masses.output_shaft_length,
                 "N·m/rad", "output shaft G·J/L to the (stiff) load, K_cL of Eq. 23")
    Ic = b.bodies["c"].inertia
    b.springs.append(TorsionSpring("c-load", "c", None, k_cl, 2 * fl.damping_ratio * math.sqrt(k_cl * Ic)))


def _build_supports(b: _Build) -> None:
    """Radial supports K_r1, K_s2, K_r2 of the floating sun and rings (against the case or ground)."""
    fl, ref = b.cfg.floating, b.cfg.coupling.support_reference
    for name in ("r1", "s2", "r2"):
        bd = b.bodies[name]
        k = b.rec(f"k_support.{name}", fl.support_stiffness, "N/m", "floating.support_stiffness (K_r1, K_s2, K_r2)")
        masters = b.stations.nearest_masters(bd.station) if ref == "case" else ()
        b.supports.append(Support(f"{name}-support", name, k, 2 * fl.damping_ratio * math.sqrt(k * bd.mass),
                                  reference=ref, masters=masters, frame="fixed"))


def _eccentricity_line(body: Body, n: np.ndarray) -> tuple[float, complex] | None:
    """ε contribution n·d(t) of a body's rotating eccentricity d(t) (stage frame)."""
    if body.eccentricity == 0 or body.speed == 0:
        return None
    amp = body.eccentricity * np.exp(1j * body.eccentricity_phase) * (n[0] - 1j * n[1])
    return body.speed / (2 * math.pi), amp


def _gear_eccentricity(rec: Recorder, errors, name: str, rule: float) -> tuple[float, float]:
    """(eccentricity [m], phase [rad]) of gear ``name``: an ``errors.eccentricity_values`` entry replaces the rule."""
    e = rule
    if name in errors.eccentricity_values:
        e = errors.eccentricity_values[name]
        rec.rows.append((f"eccentricity.{name}", e, "m", "errors.eccentricity_values (user)"))
    return e, errors.eccentricity_phases.get(name, 0.0)
