"""Build the compound gear train (bodies, meshes, bearings, couplings) from a config.

Every quantity the paper does not give is derived here by a named rule; each
derivation is recorded in ``GearTrain.derivations`` as
``(quantity, value, unit, rule)`` so ``gearbox info`` can show it, and any
of them can be replaced through ``[overrides]`` (``mass.s1``, ``inertia.c``,
``k_mesh.sp1``, ``c_mesh.rm2``, ``k_torsion.f1-s2``, ``k_support.r1``).

Body names: differential stage ``s1, p1..pN, r1``; floating members ``g1, f1,
g2, f2`` (torsion only); encased stage ``s2, m1..mM, r2``; carrier ``c``.
Bearing names: ``input``, ``output`` (carrier journals), ``planet_diff_i``,
``planet_enc_j``.  Mesh names: ``sp_i``, ``rp_i`` (differential), ``sm_j``,
``rm_j`` (encased).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import gears as G
from .config import GearboxConfig
from .kinematics import Kinematics, compound_kinematics
from .layout import derive_stations
from .model import Bearing, Body, GearMesh, GearTrain, Load, Support, TorsionSpring
from .frames import e_r, e_t
from .stage import mesh_phases, planet_angles, planet_ring_line, sun_planet_line
from .units import ConfigError


# ---------------------------------------------------------------------------------------------
# rules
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


# ---------------------------------------------------------------------------------------------
@dataclass
class _Recorder:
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


def _eccentricity_line(body: Body, n: np.ndarray) -> tuple[float, complex] | None:
    """ε contribution n·d(t) of a body's rotating eccentricity d(t) (stage frame)."""
    if body.eccentricity == 0 or body.speed == 0:
        return None
    amp = body.eccentricity * np.exp(1j * body.eccentricity_phase) * (n[0] - 1j * n[1])
    return body.speed / (2 * math.pi), amp


def _gear_eccentricity(rec: "_Recorder", errors, name: str, rule: float) -> tuple[float, float]:
    """(eccentricity [m], phase [rad]) of gear ``name``: an ``errors.eccentricity_values`` entry replaces the rule."""
    e = rule
    if name in errors.eccentricity_values:
        e = errors.eccentricity_values[name]
        rec.rows.append((f"eccentricity.{name}", e, "m", "errors.eccentricity_values (user)"))
    return e, errors.eccentricity_phases.get(name, 0.0)


def build_train(cfg: GearboxConfig, case=None, bearing_loads: dict | None = None,
                theory: str | None = None) -> GearTrain:
    """The compound train of ``cfg``.  ``bearing_loads`` (name -> (2,) N) sets the loads used for
    the journal-bearing coefficients (from a static solution); without it a rigid estimate is used.
    ``theory`` overrides ``bearings.theory`` (used while iterating the loads)."""
    if cfg.lumped_stage is not None:
        from .lumped import build_lumped_stage
        return build_lumped_stage(cfg.lumped_stage, cfg.operating.gravity)
    kin = compound_kinematics(cfg)
    rec = _Recorder([], dict(cfg.overrides), set())
    rho = cfg.material.density
    Q = cfg.errors.iso1328_grade
    bodies: list[Body] = []
    meshes: list[GearMesh] = []
    bearings: list[Bearing] = []
    springs: list[TorsionSpring] = []
    supports: list[Support] = []

    st_ = derive_stations(case, cfg.differential.face_width, rec)
    tout = kin.torque_out
    d_shaft = rec("geometry.carrier_journal_diameter", shaft_diameter(tout, cfg.masses.shaft_allowable_shear), "m",
                  "d = (16·T_out/(π·τ_allow))^(1/3)")

    stage_info = {}
    planet_masses = {}
    for sname, st, frame in (("differential", cfg.differential, "carrier"), ("encased", cfg.encased, "fixed")):
        tag = "1" if sname == "differential" else "2"
        ptag = "p" if sname == "differential" else "m"
        mn, an, beta = st.module, st.pressure_angle, st.helix_angle
        at = G.transverse_pressure_angle(an, beta)
        rs, rp, rr = (G.pitch_radius(z, mn, beta) for z in (st.z_sun, st.z_planet, st.z_ring))
        rbs, rbp, rbr = (G.base_radius(z, mn, an, beta) for z in (st.z_sun, st.z_planet, st.z_ring))
        R = rs + rp
        b = st.face_width
        b_helix = b / 2 if st.herringbone else b
        eps_sp = G.transverse_contact_ratio(st.z_sun, st.z_planet, mn, an, beta)
        eps_rp = G.transverse_contact_ratio(st.z_planet, st.z_ring, mn, an, beta, internal=True)
        eps_b = G.overlap_ratio(b_helix, mn, beta)
        psis = planet_angles(st.n_planets)
        if sname == "differential":
            w_s, w_p, w_r = kin.omega_s1 - kin.omega_c, kin.omega_p_rel, kin.omega_r1 - kin.omega_c
            sense = math.copysign(1.0, kin.torque_s1)
            f_mesh = kin.f1
        else:
            w_s, w_p, w_r = kin.omega_s2, kin.omega_m, kin.omega_r2
            sense = math.copysign(1.0, kin.torque_r1)   # r1's torque drives s2 through g1/f1
            f_mesh = kin.f2

        # masses (blank rules)
        r_root_s = G.root_radius(st.z_sun, mn, beta)
        r_root_p = G.root_radius(st.z_planet, mn, beta)
        r_root_r = G.root_radius(st.z_ring, mn, beta, internal=True)
        d_pin = cfg.bearings.planet_pin_ratio * 2 * r_root_p
        ms, Is = annulus(rho, rs, cfg.masses.sun_bore_ratio * r_root_s, b)
        mp, Ip = annulus(rho, rp, d_pin / 2, b)
        mr, Ir = annulus(rho, r_root_r + cfg.masses.ring_rim_modules * mn, rr, b)
        sun, ring = f"s{tag}", f"r{tag}"
        ms = rec(f"mass.{sun}", ms, "kg", "steel annulus: pitch radius to bore = sun_bore_ratio·root radius, face width")
        Is = rec(f"inertia.{sun}", Is, "kg·m²", "annulus ½m(ro²+ri²)")
        mr = rec(f"mass.{ring}", mr, "kg", "steel annulus: pitch radius to root + ring_rim_modules·mn")
        Ir = rec(f"inertia.{ring}", Ir, "kg·m²", "annulus ½m(ro²+ri²)")
        planet_masses[sname] = mp
        grade_d = lambda r: 2 * r
        ecc = lambda r: (0.5 * 0.8 * iso1328_total_pitch(mn, grade_d(r), Q)) if cfg.errors.eccentricity else 0.0
        e_s = rec(f"eccentricity.{sun}", ecc(rs), "m", "F_r/2, F_r = 0.8·F_p (ISO 1328-1/-2, grade Q)")
        e_r_ = rec(f"eccentricity.{ring}", ecc(rr), "m", "F_r/2, F_r = 0.8·F_p (ISO 1328-1/-2, grade Q)")
        e_p = rec(f"eccentricity.{ptag}", ecc(rp), "m", "F_r/2, F_r = 0.8·F_p (ISO 1328-1/-2, grade Q)")
        x_plane = st_.differential if sname == "differential" else st_.encased
        e_s, ph_s = _gear_eccentricity(rec, cfg.errors, sun, e_s)
        e_r_, ph_r = _gear_eccentricity(rec, cfg.errors, ring, e_r_)
        sun_body = Body(sun, frame, ms, Is, rbs, speed=w_s, eccentricity=e_s, eccentricity_phase=ph_s, station=x_plane)
        ring_body = Body(ring, frame, mr, Ir, rbr, speed=w_r, eccentricity=e_r_, eccentricity_phase=ph_r, station=x_plane)
        planets = []
        for i, psi in enumerate(psis, 1):
            name = f"{ptag}{i}"
            m_i = rec(f"mass.{name}", mp, "kg", "steel annulus: pitch radius to journal bore (planet_pin_ratio·root dia.)")
            I_i = rec(f"inertia.{name}", Ip, "kg·m²", "annulus ½m(ro²+ri²)")
            e_i, ph_i = _gear_eccentricity(rec, cfg.errors, name, e_p)
            planets.append(Body(name, frame, m_i, I_i, rbp, center=R * e_r(psi), axis_angle=psi, speed=w_p,
                                eccentricity=e_i, eccentricity_phase=ph_i, station=x_plane))
        bodies_stage = [sun_body] + planets + [ring_body]

        # meshes
        kbar_sp = G.iso6336_mesh_stiffness(G.iso6336_single_tooth_stiffness(
            st.z_sun, st.z_planet, beta, an, C_M=cfg.mesh.C_M, C_R=cfg.mesh.C_R), eps_sp, b)
        kbar_rp = G.iso6336_mesh_stiffness(G.iso6336_single_tooth_stiffness(
            st.z_planet, st.z_ring, beta, an, internal=True, C_M=cfg.mesh.C_M, C_R=cfg.mesh.C_R), eps_rp, b)
        H = cfg.mesh.harmonics
        A_sp, B_sp = G.fourier_coefficients(eps_sp, eps_b, H) if H else (np.zeros(0), np.zeros(0))
        A_rp, B_rp = G.fourier_coefficients(eps_rp, eps_b, H) if H else (np.zeros(0), np.zeros(0))
        g_rs = gamma_ring_sun(st.z_planet, mn, an, beta, st.z_sun, st.z_ring)
        g_s, g_r = mesh_phases(st.z_sun, st.z_ring, psis, w_s, w_r, g_rs, cfg.mesh.phasing)
        ffa = iso1328_profile_form(mn, 2 * rs, Q)
        for i, (psi, pl) in enumerate(zip(psis, planets), 1):
            for kind, a, bb, kbar, A, B, ph, line in (
                    ("external", sun_body, pl, kbar_sp, A_sp, B_sp, g_s[i - 1], sun_planet_line(psi, rbs, at, sense)),
                    ("internal", pl, ring_body, kbar_rp, A_rp, B_rp, g_r[i - 1], planet_ring_line(psi, rbr, at, sense))):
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
                meshes.append(GearMesh(mname, sname, kind, a.name, bb.name, pt, n, G.MeshStiffness(k, A * 1.0, B * 1.0),
                                   c, f_mesh, ph, tuple(lines), planet=i))
        stage_info[sname] = dict(n_planets=st.n_planets, sun=sun, ring=ring, planets=[p.name for p in planets],
                                 R=R, eps_alpha_sp=eps_sp, eps_alpha_rp=eps_rp, eps_beta=eps_b, k_sp=kbar_sp,
                                 k_rp=kbar_rp, gamma_rs=g_rs, sense=sense, f_mesh=f_mesh, psi=psis,
                                 d_pin=d_pin, r_root_planet=r_root_p)
        bodies += bodies_stage

    # floating members g1, f1, g2, f2 (torsion only) and the tooth couplings
    fl = cfg.floating
    for name in ("g1", "f1", "g2", "f2"):
        t = getattr(fl, name)
        r = G.pitch_radius(t.z, t.modules[0], t.helix_angles[0])
        thick = cfg.masses.floating_rim_modules * max(t.modules)
        m, I = annulus(rho, r + thick / 2, r - thick / 2, sum(t.face_widths))
        I = rec(f"inertia.{name}", I, "kg·m²", "thin ring floating_rim_modules·mn thick at the pitch radius, both widths")
        bodies.append(Body(name, "fixed", 0.0, I, r, translation=False))

    # carrier H
    dR = stage_info["differential"]["R"]
    rp1 = G.pitch_radius(cfg.differential.z_planet, cfg.differential.module, cfg.differential.helix_angle)
    t_plate = cfg.masses.carrier_plate_ratio * cfg.differential.face_width
    m_pl, I_pl = annulus(rho, dR + 0.6 * rp1, d_shaft / 2, 2 * t_plate)
    d_pin = stage_info["differential"]["d_pin"]
    m_pin = rho * math.pi * (d_pin / 2) ** 2 * cfg.differential.face_width
    n1 = cfg.differential.n_planets
    mc = rec("mass.c", m_pl + n1 * m_pin, "kg", "two cheek plates (carrier_plate_ratio·b thick, to R + 0.6·r_p) + pins")
    Ic = rec("inertia.c", I_pl + n1 * m_pin * dR ** 2, "kg·m²", "plates ½m(ro²+ri²) + pins m·R²")
    b_d = cfg.differential.face_width
    Idc = rec("inertia_transverse.c", m_pl * ((dR + 0.6 * rp1) ** 2 + (d_shaft / 2) ** 2) / 4
              + m_pl * (t_plate ** 2 / 12 + (b_d / 2 + t_plate / 2) ** 2) + n1 * m_pin * (b_d ** 2 / 12 + dR ** 2 / 2),
              "kg·m²", "plates ¼m(ro²+ri²) + m(t²/12 + (b/2 + t/2)²) + pins m(b²/12 + R²/2), about the differential plane")
    tilt = cfg.coupling.carrier_tilt
    # the carrier is the last gear-train body (paper Eq. 1 order); insert after f2
    bodies.append(Body("c", "carrier", mc, Ic, dR, station=st_.carrier, tilt=tilt, inertia_transverse=Idc if tilt else 0.0))

    def coupling(a: str, b: str, t: G.Toothing | None, j: int, width: float, key: str):
        tt = t
        mnj, bj = tt.modules[j], tt.helix_angles[j]
        c1 = G.iso6336_single_tooth_stiffness(tt.z, tt.z, bj, cfg.differential.pressure_angle, internal=True,
                                              C_M=cfg.mesh.C_M, C_R=cfg.mesh.C_R)
        rb = G.base_radius(tt.z, mnj, cfg.differential.pressure_angle, bj)
        k = rec(f"k_torsion.{key}", fl.engaged_fraction * tt.z * c1 * width * rb ** 2, "N·m/rad",
                "tooth coupling: engaged_fraction·z·c'·b·r_b² (ISO 6336 c', internal)")
        Ia, Ib = next(x for x in bodies if x.name == a).inertia, next(x for x in bodies if x.name == b).inertia
        c = 2 * fl.damping_ratio * math.sqrt(k * Ia * Ib / (Ia + Ib))
        springs.append(TorsionSpring(key, a, b, k, c))

    coupling("r1", "g1", fl.g1, 0, fl.g1.face_widths[0], "r1-g1")
    coupling("g1", "f1", fl.f1, 0, min(fl.g1.face_widths[1], fl.f1.face_widths[0]), "g1-f1")
    coupling("f1", "s2", fl.f1, 1, fl.f1.face_widths[1], "f1-s2")
    coupling("r2", "g2", fl.g2, 0, fl.g2.face_widths[0], "r2-g2")
    coupling("g2", "f2", fl.f2, 0, min(fl.g2.face_widths[1], fl.f2.face_widths[0]), "g2-f2")
    coupling("f2", "c", fl.f2, 1, fl.f2.face_widths[1], "f2-c")
    k_cl = rec("k_torsion.c-load", cfg.material.shear_modulus * math.pi * d_shaft ** 4 / 32 / cfg.masses.output_shaft_length,
               "N·m/rad", "output shaft G·J/L to the (stiff) load, K_cL of Eq. 23")
    springs.append(TorsionSpring("c-load", "c", None, k_cl, 2 * fl.damping_ratio * math.sqrt(k_cl * Ic)))
    ref = cfg.coupling.support_reference
    for name in ("r1", "s2", "r2"):
        bd = next(x for x in bodies if x.name == name)
        k = rec(f"k_support.{name}", fl.support_stiffness, "N/m", "floating.support_stiffness (K_r1, K_s2, K_r2)")
        masters = st_.nearest_masters(bd.station) if ref == "case" else ()
        supports.append(Support(f"{name}-support", name, k, 2 * fl.damping_ratio * math.sqrt(k * bd.mass),
                                reference=ref, masters=masters, frame="fixed"))

    # journal bearings
    from .bearings import JournalBearingGeometry, bearing_coefficients, oil_viscosity
    bc = cfg.bearings
    mu = rec("oil.viscosity", oil_viscosity(bc.oil_iso_vg, bc.oil_temperature, bc.oil_density), "Pa·s",
             "ISO VG grade at the film temperature (Walther / ASTM D341)")
    loads = dict(bearing_loads or {})
    g = cfg.operating.gravity
    bodies_by = {x.name: x for x in bodies}

    def journal(name, journal_body, housing, point, frame, speed, D, L, rigid_load, offset, station, transport=True):
        load = np.asarray(loads.get(name, rigid_load), float)
        if np.linalg.norm(load) < 1.0:  # an unloaded film (e.g. gravity off): coefficients at a 1 N load
            load = np.array([0.0, -1.0])
        if name in cfg.bearing_coefficients:
            v = cfg.bearing_coefficients[name]
            K = np.array([[v["kxx"], v["kxy"]], [v["kyx"], v["kyy"]]])
            C = np.array([[v["cxx"], v["cxy"]], [v["cyx"], v["cyy"]]])
            info = {"source": "given directly"}
        else:
            c_r = (vogelpohl_clearance(D, speed) if bc.clearance_rule == "vogelpohl" else 0.5 * bc.clearance_ratio * D)
            geo = JournalBearingGeometry(D, L, c_r)
            spd = speed if abs(speed) >= bc.speed_floor else math.copysign(bc.speed_floor, speed or 1.0)
            try:
                co = _cached_coefficients(tuple(float(x) for x in load), float(spd), float(mu), geo, theory or bc.theory)
            except ConfigError as e:
                raise ConfigError(f"bearings ({name}): {e}") from None
            K, C = co.K, co.C
            info = {"source": f"{co.theory} journal bearing", "D_m": D, "L_m": L, "c_m": c_r,
                    "eccentricity": co.eccentricity, "sommerfeld": co.sommerfeld, "load_N": load.tolist(),
                    "speed_rad_s": spd}
        bearings.append(Bearing(name, journal_body, housing, point, K, C, frame, offset=offset, info=info,
                                station=station, transport=transport))

    for sname, prefix, frame in (("differential", "planet_diff_", "carrier"), ("encased", "planet_enc_", "fixed")):
        si = stage_info[sname]
        st = cfg.differential if sname == "differential" else cfg.encased
        D = si["d_pin"]
        L = min(bc.planet_length_ratio * D, st.face_width)
        tangential = abs(kin.torque_s1 if sname == "differential" else kin.torque_r1) / (st.n_planets * G.base_radius(
            st.z_sun, st.module, st.pressure_angle, st.helix_angle))
        for i, (psi, pname) in enumerate(zip(si["psi"], si["planets"]), 1):
            pb = bodies_by[pname]
            housing = "c" if sname == "differential" else f"case:m{i}"
            rigid = 2 * tangential * si["sense"] * e_t(psi) + np.array([0.0, -pb.mass * g])
            err = cfg.errors
            tang = err.pin_errors_tangential.get(pname, err.pin_position_error if i == 1 else 0.0)
            off = tang * e_t(psi) + err.pin_errors_radial.get(pname, 0.0) * e_r(psi)
            journal(f"{prefix}{i}", pname, housing, pb.center, frame, pb.speed, D, L, rigid, off, pb.station,
                    transport=cfg.coupling.encased_pins == "rigid_pin")
    wsum = (mc + sum(bodies_by[p].mass for p in stage_info["differential"]["planets"]) + bodies_by["s1"].mass) * g
    span = st_.output_journal - st_.input_journal
    share_out = (st_.carrier - st_.input_journal) / span if tilt and span > 0 else 0.5
    for name, master, share, x_j in (("input", "case:in", 1.0 - share_out, st_.input_journal),
                                      ("output", "case:out", share_out, st_.output_journal)):
        # fixed-frame load estimate: weight of carrier, differential planets and floating sun, by the lever rule
        # about the carrier mass centre (equal shares without tilt); the static solution then replaces it
        journal(name, "c", master, np.zeros(2), "fixed", kin.omega_c, d_shaft,
                bc.carrier_length_ratio * d_shaft, np.array([0.0, -wsum * share]), np.zeros(2), x_j)

    unused = set(cfg.overrides) - rec.used
    if unused:
        key = sorted(unused)[0]
        raise ConfigError(f"overrides.{key}: no derived quantity of that name; see `gearbox info` for the names")

    # body order of the paper's Eq. 1: s1, p, r1, g1, f1, s2, m, r2, g2, f2, c
    order = ["s1"] + stage_info["differential"]["planets"] + ["r1", "g1", "f1", "s2"] + \
        stage_info["encased"]["planets"] + ["r2", "g2", "f2", "c"]
    bodies = [bodies_by[n] for n in order]
    loads_t = [Load("s1", kin.torque_s1), Load("c", -kin.torque_out)]
    return GearTrain(bodies, meshes, bearings, springs, supports, loads_t, carrier_speed=kin.omega_c,
                     gravity=g, case=case, centrifugal=True, frequencies_Hz=kin.frequencies_Hz,
                     stages=stage_info, derivations=rec.rows, frame_coupling=cfg.coupling.carrier_bearing_coupling,
                     drive_line=("c-load",), case_points=dict(st_.case_points))


@lru_cache(maxsize=512)
def _cached_coefficients(load: tuple, speed: float, mu: float, geo, theory: str):
    """Film coefficients are pure functions of their inputs: rebuilding a train with the same loads
    (sweeps over the case, the isolator map) must not solve the Reynolds equation again."""
    from .bearings import bearing_coefficients
    return bearing_coefficients(np.array(load), speed, mu, geo, theory=theory)


def train_kinematics(cfg: GearboxConfig) -> Kinematics:
    return compound_kinematics(cfg)
