"""Kinematics from the teeth counts and the static torque balance of the whole train."""
import math

import numpy as np
import pytest

from mbs.model.config import load
from mbs.model.kinematics import compound_kinematics
from mbs.solvers.static import static_solution

from conftest import rigid_system


def test_ratio_and_speeds():
    k = compound_kinematics(load())
    assert k.ratio == pytest.approx(1 + (229 / 41) * (300 / 91), rel=1e-15)
    assert k.ratio == pytest.approx(19.41329, abs=5e-6)
    rpm = 60 / (2 * math.pi)
    assert k.omega_c * rpm == pytest.approx(154.533, abs=5e-4)
    assert k.omega_r1 * rpm == pytest.approx(-354.917, abs=5e-4)
    assert k.omega_s2 == k.omega_r1 and k.omega_r2 == k.omega_c


def test_characteristic_frequencies():
    f = compound_kinematics(load()).frequencies_Hz
    assert f["fH"] == pytest.approx(2.57555, abs=5e-6)
    assert f["f1"] == pytest.approx(1944.40, abs=5e-3)
    assert f["f2"] == pytest.approx(538.291, abs=5e-4)
    assert f["f1"] / f["f2"] == pytest.approx(68700 / 19019, rel=1e-12)
    assert f["fp"] == pytest.approx(20.685, abs=5e-4)
    assert f["fm"] == pytest.approx(9.1236, abs=5e-5)
    assert f["fs2"] == pytest.approx(5.9153, abs=5e-5)


def test_ideal_torques():
    k = compound_kinematics(load())
    assert k.torque_r1 == pytest.approx(-(229 / 41) * 3183, rel=1e-14)
    assert k.torque_out == pytest.approx(3183 * k.ratio, rel=1e-12)
    assert k.torque_out == pytest.approx(61793, abs=1)


def test_static_torque_balance_of_whole_train():
    """Static mesh forces times base radii carry exactly the kinematic torques, and the output shaft
    spring K_cL carries nothing (input and load torque balance): relative 1e-9."""
    cfg, s = rigid_system()
    k = compound_kinematics(cfg)
    q = static_solution(s)
    tr = s.train
    P = {m.name: m.k_mean * (m.w @ q) for m in s.meshes}
    assert all(p > 0 for p in P.values()), "every static mesh force must be compressive"
    rb = {b.name: b.r_ref for b in tr.bodies}
    T_s1 = sum(P[f"sp{i}"] for i in (1, 2, 3)) * rb["s1"]
    T_r1 = sum(P[f"rp{i}"] for i in (1, 2, 3)) * rb["r1"]
    T_s2 = sum(P[f"sm{j}"] for j in range(1, 6)) * rb["s2"]
    T_r2 = sum(P[f"rm{j}"] for j in range(1, 6)) * rb["r2"]
    assert T_s1 == pytest.approx(3183.0, rel=1e-9)
    assert T_r1 == pytest.approx(abs(k.torque_r1), rel=1e-9)
    assert T_s2 == pytest.approx(abs(k.torque_r1), rel=1e-9)
    assert T_r2 == pytest.approx(abs(k.torque_r2), rel=1e-9)
    # Whole-train moment balance about the axis: drive + load + output-shaft spring + the moments of the
    # linearised centripetal forces Ω²·M·Δr of carrier-frame bodies (their moment arm is the nominal centre;
    # the linear model has no geometric stiffness, so this term is part of its exact static balance).
    spring = next(sp for sp in tr.torsion_springs if sp.name == "c-load")
    theta_c = q[s.index("c.x")] / rb["c"]
    pseudo = 0.0
    for b in tr.bodies:
        if b.frame == "carrier" and b.translation and np.any(b.center):
            c, sn = math.cos(b.axis_angle), math.sin(b.axis_angle)
            d = np.array([[c, -sn], [sn, c]]) @ q[[s.index(f"{b.name}.H"), s.index(f"{b.name}.V")]]
            f = s.Omega ** 2 * b.mass * d
            pseudo += b.center[0] * f[1] - b.center[1] * f[0]
    # the encased carrier is fixed: its pins (planet bearings on the case) react the encased stage torque
    reaction = 0.0
    for b in s.bearings:
        if b.name.startswith("planet_enc"):
            F = -b.K @ (b.U @ q - b.offset)          # force of the housing on the planet journal
            c = tr.body(b.name.replace("planet_enc_", "m")).center
            reaction += c[0] * F[1] - c[1] * F[0]
    assert reaction == pytest.approx(k.torque_out - k.torque_s1, rel=1e-6)
    residual = k.torque_s1 - k.torque_out + reaction + pseudo - spring.k * theta_c
    assert abs(residual) < 1e-9 * k.torque_out
    assert abs(spring.k * theta_c) < 1e-5 * k.torque_out  # and that correction is tiny
    # whole-train balance: input torque times ratio is the load torque
    assert k.torque_s1 * k.ratio == pytest.approx(k.torque_out, rel=1e-12)
