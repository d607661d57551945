"""Self-checks of one assembled model (``gearbox check``): invariances and statics that every correct
model satisfies to round-off, whatever its parameters.

* ``rigid_body.<motion>`` — the gear train's elements (meshes, bearings, supports, torsion springs:
  everything but the case superelement), applied to a rigid motion of the whole gearbox (case
  masters moving by their positions and rotations, every train body with it, gear rotations
  included; a rigid case moving as the rigid body it is), give zero force, at carrier angles all
  around a revolution.  Residual ‖f‖ / (‖K_train‖·‖r‖), f the generalised force of those elements.
  Torsion springs to machines outside the gearbox (the drive line: the output shaft to its load) are
  left out of the rotation and named.  This catches an element that references ground instead of the
  case, a member held at two stations that cannot tilt, a bearing read at the wrong station and the
  paper's Eq. 5 law (exact at φ = 0 only).
* ``static.torque_balance`` — the mean torque about the gear axis of every external action on the
  train in the static state (applied torques, weights, case/ground/drive-line reactions) vanishes;
  relative to the input torque.  ``static.case_reaction_torque`` — the reaction torque the case takes
  equals the kinematic one, T_out − T_in (lossless train), within the drive line's share.
* ``static.weight_on_supports`` — the mean force of the train on the case and ground is its weight,
  straight down (relative to the sum of the magnitudes that cancel in it).  ``static.planet_bearings`` — each planet bearing's static load (by the bearing law,
  as the results report it) equals the planet's mesh reactions plus its weight / centrifugal force.
* ``statics.foundation_weight`` — the foundation's static force is the weight of everything the model
  holds (train bodies, the floating members their chains carry, the case's shells), from the masses.
* ``mass.symmetric``, ``mass.positive_definite``.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from gearbox_base.frames import rot
from ..model.train import FLOATING_CHAINS
from ..post.results import foundation_force
from ..solvers.response import coupling_forces
from ..solvers.static import static_element_loads, static_response

MOTIONS = ("translate_X", "translate_Y", "translate_Z", "rotate_X", "tilt_Y", "tilt_Z")
RIGID_TOL = 1e-10       # round-off of sums of products of ~1e10 N/m entries: measured ≤ 1e-15 on the default
STATIC_TOL = 1e-8       # the static state is solved by LU (relative residual ~1e-14) and averaged on 64 samples
N_ANGLES = 5            # carrier angles per revolution the rigid-body checks are evaluated at


@dataclass
class Check:
    name: str
    residual: float
    tolerance: float
    passed: bool
    detail: str = ""


def _check(name, residual, tol, detail="") -> Check:
    r = float(residual)
    return Check(name, r, tol, bool(np.isfinite(r) and r <= tol), detail)


# -- rigid motions ---------------------------------------------------------------------------------
def _unit(motion: str) -> tuple[np.ndarray, np.ndarray]:
    kind, axis = motion.split("_")
    e = np.eye(3)["XYZ".index(axis)]
    return (e, np.zeros(3)) if kind == "translate" else (np.zeros(3), e)


def rigid_motion(system, motion: str, phi: float) -> np.ndarray:
    """Generalised coordinates q of a unit rigid motion (translation 1 m or rotation 1 rad about a global
    axis through the origin) of the whole gearbox, at carrier angle φ (carrier-frame bodies' coordinates
    seen in the frame turned by φ)."""
    t, th = _unit(motion)
    q = np.zeros(system.n)
    tr = system.train
    for b in tr.bodies:
        R_frame = rot(phi) if b.frame == "carrier" else np.eye(2)
        to_dofs = (R_frame @ rot(b.axis_angle)).T            # fixed (H, V) -> the body's DOF axes
        c_fixed = R_frame @ np.asarray(b.center, float)
        P = np.array([b.station, c_fixed[1], c_fixed[0]])
        d = t + np.cross(th, P)
        if b.translation:
            q[[system.index(f"{b.name}.H"), system.index(f"{b.name}.V")]] = to_dofs @ np.array([d[2], d[1]])
        if b.tilt:
            q[[system.index(f"{b.name}.rH"), system.index(f"{b.name}.rV")]] = to_dofs @ np.array([th[2], th[1]])
        if b.torsion:
            q[system.index(f"{b.name}.x")] = -th[0] * b.r_ref     # planar rotations are about −X
    for xyz, cols in system.case_masters.values():
        dm = np.concatenate([t + np.cross(th, xyz), th])
        for j, c in enumerate(cols):
            if c >= 0:
                q[c] = dm[j]
    return q


def _rigid_housing(c, motion: str, phi: float) -> np.ndarray:
    """(H, V) displacement of a rigid case (no DOFs) at an element's housing point, in the element frame
    (a carrier-frame element, e.g. the literature's rotating-frame bearings, sees it turned by −φ)."""
    t, th = _unit(motion)
    R = rot(phi) if c.frame == "carrier" else np.eye(2)
    p = c.housing_xyz.copy()
    p[[2, 1]] = R @ p[[2, 1]]
    d = t + np.cross(th, p)
    return R.T @ np.array([d[2], d[1]])


def _element_forces(system, motion, phi, W, excluded):
    """(generalised force vector, {element: relative force}) of the train's elements at (r(φ), ṙ(φ))."""
    phis = phi + 2 * math.pi * np.arange(8) / 8
    Q = np.array([rigid_motion(system, motion, p) for p in phis])            # (8, n): exact trigonometric fit
    C = np.fft.fft(Q, axis=0) / 8
    k = np.fft.fftfreq(8, 1.0 / 8)
    q, qd = Q[0], W * (1j * k[:, None] * C).sum(axis=0).real
    rigid_case = system.train.case is None
    f = np.zeros(system.n)
    worst = {}
    scale_r = np.linalg.norm(q) + 1e-300
    cs, sn, pd = np.cos([phi]), np.sin([phi]), np.array([W])
    for c in system.couplings:
        Pj, Ph, Vj, Vh = (c.Uj @ q)[:, None], (c.Uh @ q)[:, None], (c.Uj @ qd)[:, None], (c.Uh @ qd)[:, None]
        if rigid_case and c.reference == "case":       # a rigid case moves as the rigid body it is
            Ph = Ph + _rigid_housing(c, motion, phi)[:, None]
        u, ud = c.deflection(Pj, Ph, Vj, Vh, cs, sn, pd)
        u = u + c.offset[:, None]                      # the offset is a load, not a deflection of the motion
        F = (c.K @ u + c.C @ ud)[:, 0]
        f += c.B(phi).T @ F
        worst[c.name] = np.linalg.norm(F) / (np.linalg.norm(c.K) * scale_r)
    for m in system.meshes:
        P = m.k_mean * (m.w @ q) + m.c * (m.w @ qd)
        f += m.w * P
        worst[m.name] = abs(P) / (m.k_mean * np.linalg.norm(m.w) * scale_r + 1e-300)
    for s in system.train.torsion_springs:
        if s.name in excluded:
            continue
        a = q[system.index(f"{s.a}.x")] / system.train.body(s.a).r_ref
        b = (q[system.index(f"{s.b}.x")] / system.train.body(s.b).r_ref) if s.b else -_unit(motion)[1][0]
        T = s.k * (a - b)
        worst[s.name] = abs(T) / (s.k * scale_r + 1e-300)
        f[system.index(f"{s.a}.x")] += T / system.train.body(s.a).r_ref
    return f, worst, scale_r


def _train_stiffness_norm(system) -> float:
    K = system.Kb.copy()
    case = system.train.case
    if case is not None:
        sl = slice(system.index(f"case.{case.dof_names[0]}"), system.n)
        K[sl, sl] -= case.K
    return float(np.linalg.norm(K + system.Km)) + 1e-300


def rigid_body_checks(system) -> list[Check]:
    tr = system.train
    excluded = set(getattr(tr, "drive_line", ()) or ())
    Knorm = _train_stiffness_norm(system)
    W = system.Omega
    out = []
    for motion in MOTIONS:
        res, worst_all = 0.0, {}
        for phi in 2 * math.pi * np.arange(N_ANGLES) / N_ANGLES:
            f, worst, r = _element_forces(system, motion, phi, W, excluded if motion == "rotate_X" else set())
            res = max(res, np.linalg.norm(f) / (Knorm * r))
            for k, v in worst.items():
                worst_all[k] = max(worst_all.get(k, 0.0), v)
        bad = sorted(((v, k) for k, v in worst_all.items() if v > RIGID_TOL), reverse=True)
        detail = ("loaded: " + ", ".join(f"{k} ({v:.1e})" for v, k in bad[:4])) if bad else ""
        if motion == "rotate_X" and excluded:
            detail = (detail + "; " if detail else "") + "drive line left out: " + ", ".join(sorted(excluded))
        out.append(_check(f"rigid_body.{motion}", res, RIGID_TOL, detail))
    return out


# -- statics ---------------------------------------------------------------------------------------
def _mean_fixed_forces(system):
    """Mean global (Z, Y) forces [N] of every coupling over one carrier revolution of the static state,
    the static response, and its mean mesh forces k̄·(w·X̄) (the static state has no mesh-frequency line,
    so that is the mean of k(t)·δ(t) exactly; sampling k(t) on the revolution's grid would alias it)."""
    resp = static_response(system)
    F = {k: v.mean(axis=1) for k, v in coupling_forces(resp, system.couplings).items()}
    P = {m.name: m.k_mean * float(m.w @ resp.q_static) for m in system.meshes}
    return F, resp, P


def _moment(F_zy, point_hv):
    """Moment about the gear axis (planar sense H→V) of a force (Z, Y) at (H, V)."""
    return point_hv[0] * F_zy[1] - point_hv[1] * F_zy[0]


def static_checks(system) -> list[Check]:
    tr = system.train
    if tr is None or not tr.bodies:
        return []
    F, resp, P = _mean_fixed_forces(system)
    g = tr.gravity
    weight = sum(b.weight_mass for b in tr.bodies if b.translation) * g      # the train's, carried members included
    external = [c for c in system.couplings if c.reference in ("case", "ground")]
    out = []
    # the train's force on its supports: its weight, straight down (mean over a revolution)
    tot = sum((F[c.name] for c in external), np.zeros(2))
    gross = sum(np.linalg.norm(F[c.name]) for c in external) + weight   # the cancelling sum's own scale
    if weight > 0:
        out.append(_check("static.weight_on_supports", np.linalg.norm(tot - [0.0, -weight]) / gross, STATIC_TOL,
                          f"force on case and ground (Z, Y) = ({tot[0]:.6g}, {tot[1]:.6g}) N, weight {weight:.6g} N "
                          f"(relative to Σ|F| = {gross:.4g} N)"))
    # torque about the axis: applied torques + reactions of case/ground + drive line (+ weights: their
    # mean moment vanishes for bodies on the axis or turning with the carrier)
    T_in = sum(ld.torque for ld in tr.loads if ld.torque > 0)
    T_applied = sum(ld.torque for ld in tr.loads)
    T_case = sum(_moment(-F[c.name], c.housing_xyz[[2, 1]]) for c in external)   # on the train, from the case
    q0 = resp.q_static
    T_drive = 0.0
    for s in tr.torsion_springs:
        if s.b is None:
            T_drive -= s.k * q0[system.index(f"{s.a}.x")] / tr.body(s.a).r_ref
    T_weight = sum(-b.weight_mass * g * b.center[0] for b in tr.bodies if b.translation and b.frame == "fixed")
    # the linear model's centripetal term Ω²K_ω q̄ on the static twist: the centrifugal force follows a planet
    # that turns with the carrier but acts at its nominal point (the moment of the DC force at the displaced
    # point is second order and not in the model): a real, tiny term of the linear equations (~1e-6 T_out)
    r_rot = rigid_motion(system, "rotate_X", 0.0)
    T_inertia = -float(r_rot @ (system.Omega ** 2 * (system.Komega @ q0)))
    scale = max(abs(T_in), 1e-9)
    total = T_applied + T_case + T_drive + T_weight + T_inertia
    out.append(_check("static.torque_balance", abs(total) / scale, STATIC_TOL,
                      f"applied {T_applied:.9g}, case/ground {T_case:.9g}, drive line {T_drive:.4g}, "
                      f"weights {T_weight:.4g}, centripetal {T_inertia:.4g} N·m"))
    if tr.case_points or tr.case is not None:
        expected = -(T_applied + T_drive + T_weight + T_inertia)
        out.append(_check("static.case_reaction_torque", abs(T_case - expected) / scale, STATIC_TOL,
                          f"case reaction {T_case:.9g} N·m, kinematic {-T_applied:.9g} N·m = T_out − T_in "
                          f"(+ drive line and centripetal shares {expected + T_applied:.3g} N·m)"))
    out.append(_planet_check(system, P, resp.q_static))
    out.append(_foundation_weight_check(system, resp, F))
    return out


def total_weight(system) -> tuple[float, str]:
    """(weight [N], what it counts) of everything the model holds, from its mass matrix: the train's
    translational masses (rᵀMr for a unit vertical translation r of the train) with the floating members
    their chains' ends carry (in M, or as weight only, ``floating.carried``) and the case's shells (their
    total mass: the reduced M, fixed at the feet, cannot show it)."""
    tr = system.train
    r = rigid_motion(system, "translate_Y", 0.0)
    case = tr.case
    if case is not None:
        r[system.index(f"case.{case.dof_names[0]}"):] = 0.0
    m_train = float(r @ system.M @ r) + sum(b.carried_mass for b in tr.bodies if b.translation)
    parts = f"train {m_train:.6g} kg"
    m_case = 0.0
    if case is not None and case.has_weight:
        m_case = case.mass_kg
        parts += f" + case {m_case:.6g} kg"
    elif case is not None:
        parts += " (the case file carries no mass: its weight is not in the model)"
    else:
        parts += " (rigid case: the case is no body of the model)"
    return (m_train + m_case) * tr.gravity, parts


def weight_table(system) -> list[tuple[str, float, float, str]]:
    """(part, mass [kg], weight [N], how it is carried) of every part the model weighs, and the total."""
    tr = system.train
    g = tr.gravity
    carried = {r[0].split(".", 1)[1]: r[1] for r in tr.derivations if r[0].startswith("mass_carried.")}
    own = {r[0].split(".", 1)[1]: r[1] for r in tr.derivations if r[0].startswith("mass.")}
    rows = []
    for b in tr.bodies:
        if b.translation:
            note = f"its own {own.get(b.name, b.mass):.4g} kg + {carried[b.name]:.4g} kg carried" if b.name in carried else ""
            rows.append((b.name, b.weight_mass, b.weight_mass * g, note))
        elif b.name in own:
            ends = next((e for members, e in FLOATING_CHAINS if b.name in members), ())
            rows.append((b.name, own[b.name], own[b.name] * g, f"torsion only: counted in {' and '.join(ends)}, "
                         "the ends of its chain"))
    case = tr.case
    if case is not None and case.has_weight:
        shells = case.provenance.get("shell_masses_kg") or {"case": case.mass_kg}
        for name, m in shells.items():
            rows.append((f"case.{name}", m, m * g, "on the isolators and feet" if name == "inner" else "on the feet"))
    W, parts = total_weight(system)
    rows.append(("total", W / g if g else 0.0, W, parts))
    return rows


def _foundation_weight_check(system, resp, F_elements: dict) -> Check:
    """The foundation's static force (mean over a carrier revolution of the static state) is the total
    weight of what the model holds, straight down; relative to the weight plus the magnitudes of the
    train's forces on the case and ground, which cancel in it (the recovery sums them)."""
    W, parts = total_weight(system)
    fnd = foundation_force(resp)[0]
    if fnd is None:
        return Check("statics.foundation_weight", float("nan"), STATIC_TOL, False,
                     "no foundation recovery in the case file")
    F = fnd.mean(axis=1)
    gross = W + sum(np.linalg.norm(F_elements[c.name]) for c in system.couplings if c.reference in ("case", "ground"))
    gross = max(gross, 1e-9)                      # no gravity: the foundation must carry nothing statically
    return _check("statics.foundation_weight", np.linalg.norm(F - [0.0, -W]) / gross, STATIC_TOL,
                  f"foundation (Z, Y) = ({F[0]:.6g}, {F[1]:.6g}) N, weight {W:.6g} N: {parts} "
                  f"(relative to {gross:.4g} N)")


def _planet_check(system, P, q0) -> Check:
    """Each planet bearing's mean load in its own frame (the results' law) = its mesh reactions + its
    weight (fixed frame) or centrifugal force on its mean position (carrier frame)."""
    tr = system.train
    loads = static_element_loads(system)
    worst, name = 0.0, ""
    for c in system.bearings:
        if not c.name.startswith("planet"):
            continue
        b = tr.body(c.journal)
        expected = np.zeros(2)
        for m in tr.meshes:
            if b.name in (m.a, m.b):                                   # a pushes b along n
                expected += (1.0 if m.b == b.name else -1.0) * P[m.name] * np.asarray(m.direction, float)
        if b.frame == "carrier":
            d = rot(b.axis_angle) @ q0[[system.index(f"{b.name}.H"), system.index(f"{b.name}.V")]]
            expected += b.mass * tr.carrier_speed ** 2 * ((np.asarray(b.center, float) if tr.centrifugal else 0.0) + d)
        if b.frame == "fixed":
            expected += np.array([0.0, -b.mass * tr.gravity])
        r = np.linalg.norm(loads[c.name] - expected) / max(np.linalg.norm(expected), 1e-9)
        if r > worst:
            worst, name = r, c.name
    return _check("static.planet_bearings", worst, STATIC_TOL, f"worst: {name}" if name else "")


def mass_checks(system) -> list[Check]:
    M = system.M
    sym = np.abs(M - M.T).max() / max(np.abs(M).max(), 1e-300)
    try:
        lam_min = float(np.linalg.eigvalsh(0.5 * (M + M.T)).min())
    except np.linalg.LinAlgError:
        lam_min = -math.inf
    lam_rel = lam_min / max(np.abs(M).max(), 1e-300)
    return [_check("mass.symmetric", sym, 1e-14),
            Check("mass.positive_definite", float(max(0.0, -lam_rel)), 0.0, bool(lam_min > 0),
                  f"smallest eigenvalue {lam_min:.3g} (relative {lam_rel:.3g}); passes when > 0")]


def run_checks(system) -> list[Check]:
    """Every self-check of one assembled system."""
    return rigid_body_checks(system) + static_checks(system) + mass_checks(system)


def write_checks(checks: list[Check], path: str | Path) -> Path:
    p = Path(path)
    p.write_text(json.dumps([asdict(c) for c in checks], indent=1))
    return p
