"""Speeds, torques and characteristic frequencies of the compound train.

Topology (paper Fig. 1): sun s1 is driven; the differential carrier H is the
output; ring r1 drives sun s2 through the tooth couplings g1/f1 (same speed);
the encased carrier is fixed; ring r2 drives the carrier H through g2/f2.

Sign convention: angular speeds are positive counter-clockwise about the shaft
axis seen in the (H, V) = (global Z, global Y) plane, i.e. positive from H
towards V; the input s1 turns positive.  Willis' equation of a simple stage:
(ω_s − ω_c)/(ω_r − ω_c) = −z_r/z_s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, asdict

from .config import GearboxConfig


@dataclass(frozen=True)
class Kinematics:
    """Absolute speeds [rad/s], speeds relative to each stage frame, torques [N·m] and frequencies [Hz]."""

    omega_s1: float
    omega_c: float          # differential carrier H = output = frame of the differential stage
    omega_r1: float         # = omega_s2
    omega_s2: float
    omega_r2: float         # = omega_c
    omega_p_rel: float      # differential planet relative to the carrier
    omega_m: float          # encased planet (its carrier is fixed)
    ratio: float            # omega_s1 / omega_c
    torque_s1: float        # external torque on s1
    torque_r1: float        # torque the differential planets exert on r1 (= torque into s2, sign kept)
    torque_r2: float        # torque the encased planets exert on r2 (= torque into the carrier)
    torque_out: float       # load torque taken off the carrier (magnitude, opposing its rotation)

    @property
    def frequencies_Hz(self) -> dict[str, float]:
        """The paper's characteristic frequencies (positive, Hz).

        f1, f2: differential and encased mesh frequencies; fH: carrier; fp: differential
        planet relative to the carrier; fs1, fr1: sun s1 and ring r1 relative to the
        carrier (the frame their meshes live in); fs2, fr2, fm: encased members (fixed
        frame).  ``*_abs`` are absolute rotation frequencies.
        """
        tp = 2 * math.pi
        return {
            "f1": self.f1, "f2": self.f2,
            "fH": abs(self.omega_c) / tp,
            "fp": abs(self.omega_p_rel) / tp,
            "fs1": abs(self.omega_s1 - self.omega_c) / tp,
            "fr1": abs(self.omega_r1 - self.omega_c) / tp,
            "fs2": abs(self.omega_s2) / tp,
            "fm": abs(self.omega_m) / tp,
            "fr2": abs(self.omega_r2) / tp,
            "fs1_abs": abs(self.omega_s1) / tp,
            "fr1_abs": abs(self.omega_r1) / tp,
        }

    f1: float = 0.0
    f2: float = 0.0

    def speeds_rpm(self) -> dict[str, float]:
        k = 60 / (2 * math.pi)
        return {"s1": self.omega_s1 * k, "carrier H (output)": self.omega_c * k, "r1 = g1 = f1 = s2": self.omega_r1 * k,
                "r2 = g2 = f2": self.omega_r2 * k, "planet p (rel. carrier)": self.omega_p_rel * k,
                "planet m": self.omega_m * k}

    def as_dict(self) -> dict:
        d = asdict(self)
        d["frequencies_Hz"] = self.frequencies_Hz
        return d


def compound_kinematics(cfg: GearboxConfig) -> Kinematics:
    """Kinematics of the paper's compound train from the teeth counts (exact, lossless)."""
    d, e = cfg.differential, cfg.encased
    zs1, zp, zr1 = d.z_sun, d.z_planet, d.z_ring
    zs2, zm, zr2 = e.z_sun, e.z_planet, e.z_ring
    # Encased stage, fixed carrier: ω_r2 = −(zs2/zr2) ω_s2; couplings: ω_s2 = ω_r1, ω_c = ω_r2
    # => ω_r1 = −(zr2/zs2) ω_c; Willis for the differential stage gives ω_s1/ω_c:
    ratio = 1.0 + (zr1 / zs1) * (1.0 + zr2 / zs2)
    ws1 = cfg.operating.input_speed
    wc = ws1 / ratio
    wr1 = -(zr2 / zs2) * wc
    ws2 = wr1
    wr2 = wc
    wp_rel = -(zs1 / zp) * (ws1 - wc)
    wm = -(zs2 / zm) * ws2
    T = cfg.operating.input_torque
    # Planets are idlers: the tangential force F on sun and ring is equal, so torque on r1 = −(zr1/zs1)·T
    t_r1 = -(zr1 / zs1) * T
    # r1 drives s2 with its torque (tooth couplings keep the sense); encased ring: −(zr2/zs2)·(torque on s2)
    t_r2 = -(zr2 / zs2) * t_r1
    # mesh torques on sun (−T, reacting the drive), ring (t_r1) and carrier sum to zero
    t_carrier_from_planets = T - t_r1
    t_out = t_carrier_from_planets + t_r2    # equals T·ratio for a lossless train
    f1 = zs1 * abs(ws1 - wc) / (2 * math.pi)
    f2 = zs2 * abs(ws2) / (2 * math.pi)
    return Kinematics(ws1, wc, wr1, ws2, wr2, wp_rel, wm, ratio, T, t_r1, t_r2, t_out, f1=f1, f2=f2)
