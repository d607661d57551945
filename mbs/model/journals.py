"""The journal bearings of the train: the planet pins of both stages and the carrier's two journals.

Each bearing's eight coefficients come from its oil film at its static load and speed (the bearing
theory of ``[bearings]``), or are given directly in ``[bearing_coefficients]``.  Called by
:func:`mbs.model.train.build_train` on its builder ``b`` (bodies, stages and stations already made; it
receives the bearings).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import gears as G
from ..bearings import JournalBearingGeometry, bearing_coefficients, oil_viscosity
from gearbox_base.frames import e_r, e_t
from .elements import Bearing
from .train_rules import vogelpohl_clearance
from gearbox_base.units import ConfigError


@dataclass(frozen=True)
class _Film:
    """What the journal-bearing coefficients depend on besides the bearing: the loads, viscosity, theory."""
    loads: dict          # bearing name -> (2,) load [N] from a static solution
    viscosity: float     # [Pa·s]
    theory: str | None   # None: bearings.theory


def build_journal_bearings(b, d_shaft: float, loads: dict, theory: str | None) -> None:
    """Planet journal bearings of both stages, then the carrier's input and output journals."""
    bc = b.cfg.bearings
    mu = b.rec("oil.viscosity", oil_viscosity(bc.oil_iso_vg, bc.oil_temperature, bc.oil_density), "Pa·s",
               "ISO VG grade at the film temperature (Walther / ASTM D341)")
    film = _Film(loads, mu, theory)
    for sname, prefix, frame in (("differential", "planet_diff_", "carrier"), ("encased", "planet_enc_", "fixed")):
        _planet_bearings(b, sname, prefix, frame, film)
    _carrier_bearings(b, d_shaft, film)


def _planet_bearings(b, sname: str, prefix: str, frame: str, film: _Film) -> None:
    cfg, kin, si = b.cfg, b.kin, b.stages[sname]
    st = cfg.differential if sname == "differential" else cfg.encased
    D = si["d_pin"]
    L = min(cfg.bearings.planet_length_ratio * D, st.face_width)
    tangential = abs(kin.torque_s1 if sname == "differential" else kin.torque_r1) / (st.n_planets * G.base_radius(
        st.z_sun, st.module, st.pressure_angle, st.helix_angle))
    err = cfg.errors
    for i, (psi, pname) in enumerate(zip(si["psi"], si["planets"]), 1):
        pb = b.bodies[pname]
        housing = "c" if sname == "differential" else f"case:m{i}"
        rigid = 2 * tangential * si["sense"] * e_t(psi) + np.array([0.0, -pb.mass * cfg.operating.gravity])
        tang = err.pin_errors_tangential.get(pname, err.pin_position_error if i == 1 else 0.0)
        off = tang * e_t(psi) + err.pin_errors_radial.get(pname, 0.0) * e_r(psi)
        _journal(b, film, f"{prefix}{i}", pname, housing, pb.center, frame, pb.speed, D, L, rigid, off, pb.station,
                 transport=cfg.coupling.encased_pins == "rigid_pin")


def _carrier_bearings(b, d_shaft: float, film: _Film) -> None:
    """Input and output journals of the carrier.  Fixed-frame load estimate: the weight of carrier,
    differential planets and floating sun, by the lever rule about the carrier mass centre (equal
    shares without tilt); the static solution then replaces it."""
    cfg, stn = b.cfg, b.stations
    diff_planets = b.stages["differential"]["planets"]
    wsum = (b.bodies["c"].weight_mass + sum(b.bodies[p].mass for p in diff_planets) + b.bodies["s1"].mass) * cfg.operating.gravity
    span = stn.output_journal - stn.input_journal
    x_c = b.bodies["c"].station                           # the carrier body's mass centre (with its output shaft)
    share_out = (x_c - stn.input_journal) / span if cfg.coupling.carrier_tilt and span > 0 else 0.5
    for name, master, share, x_j in (("input", "case:in", 1.0 - share_out, stn.input_journal),
                                      ("output", "case:out", share_out, stn.output_journal)):
        _journal(b, film, name, "c", master, np.zeros(2), "fixed", b.kin.omega_c, d_shaft,
                 cfg.bearings.carrier_length_ratio * d_shaft, np.array([0.0, -wsum * share]), np.zeros(2), x_j)


def _journal(b, film: _Film, name: str, journal_body: str, housing: str, point, frame: str, speed: float,
             D: float, L: float, rigid_load, offset, station: float, transport: bool = True) -> None:
    """One journal bearing: coefficients given in [bearing_coefficients], or of its oil film at its load
    (the static solution's, else ``rigid_load``) and speed [rad/s]; D, L [m]."""
    cfg, bc = b.cfg, b.cfg.bearings
    load = np.asarray(film.loads.get(name, rigid_load), float)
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
            co = _cached_coefficients(tuple(float(x) for x in load), float(spd), float(film.viscosity), geo,
                                      film.theory or bc.theory)
        except ConfigError as e:
            raise ConfigError(f"bearings ({name}): {e}") from None
        K, C = co.K, co.C
        info = {"source": f"{co.theory} journal bearing", "D_m": D, "L_m": L, "c_m": c_r,
                "eccentricity": co.eccentricity, "sommerfeld": co.sommerfeld, "load_N": load.tolist(),
                "speed_rad_s": spd}
    b.bearings.append(Bearing(name, journal_body, housing, point, K, C, frame, offset=offset, info=info,
                              station=station, transport=transport))


@lru_cache(maxsize=512)
def _cached_coefficients(load: tuple, speed: float, mu: float, geo, theory: str):
    """Film coefficients are pure functions of their inputs: rebuilding a train with the same loads
    (sweeps over the case, the isolator map) must not solve the Reynolds equation again."""
    return bearing_coefficients(np.array(load), speed, mu, geo, theory=theory)
