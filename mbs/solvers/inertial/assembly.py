"""Assembly of the :class:`.model.InertialModel` from a linear system's own coupling data."""
from __future__ import annotations

import math

import numpy as np

from gearbox_base.frames import rot
from ...model.system import LinearSystem
from .layout import CoordLayout, Element, elements, layout
from .model import InertialModel


def _const_in_inertial(el: Element, model_A, frames: np.ndarray, omega: float) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray]:
    """(is constant, K_in, C_in, F_in) of one element in Exudyn coordinates (checked at three angles)."""
    def U_in(s):
        U = el.U.copy()
        if el.U.shape[0] == 2 and el.frame == "fixed":
            rows = U[:, frames == 1]
            U[:, frames == 1] = rot(omega * s) @ rows   # carrier-frame bodies seen from a fixed-frame element
        return U @ model_A(s)

    T = 2 * math.pi / omega if omega else 1.0
    mats = []
    for s in (0.0, 0.173 * T, 0.611 * T):
        h = 1e-6 * T
        Ui = U_in(s)
        Ud = (U_in(s + h) - U_in(s - h)) / (2 * h)
        mats.append((Ui.T @ el.K @ Ui + Ui.T @ el.C @ Ud, Ui.T @ el.C @ Ui, Ui.T @ el.K @ el.offset))
    ok = True
    for m in mats[1:]:
        for a, b in zip(m, mats[0]):
            scale = max(np.abs(b).max(), 1e-300)
            if np.abs(a - b).max() > 1e-7 * scale:
                ok = False
    return ok, mats[0][0], mats[0][1], mats[0][2]


def build_inertial_model(system: LinearSystem, contact_loss: bool = False, speed_ratio=None,
                         carrier_bearings: str | None = None, all_in_user: bool = False) -> InertialModel:
    """The inertial-frame model of ``system`` (its ``train`` required).

    ``contact_loss``: tooth separation (P = max(P, 0)); ``speed_ratio``: t -> (s, ṡ) of a run-up
    (None: s = t); ``carrier_bearings`` (None: the system's own law) ``"paper"`` applies fixed-frame
    elements to carrier-frame coordinates as Eq. 5 does, ``"exact"`` with the exact law;
    ``all_in_user`` routes every element through the Python force (tests: C++ and Python paths agree)."""
    if carrier_bearings not in (None, "exact", "paper"):
        raise ValueError(f"carrier_bearings: {carrier_bearings!r}; choose exact or paper")
    tr = system.train
    if tr is None:
        raise ValueError("transient: the linear system carries no GearTrain (system.train is None)")
    lay = layout(system)
    n, ne, W_ = system.n, lay.ne, tr.carrier_speed
    Me = _body_mass_matrix(system, lay)
    Ke, Ce = np.zeros((ne, ne)), np.zeros((ne, ne))
    KR, CR = np.zeros((n, n)), np.zeros((n, n))
    if tr.case is not None:
        ci = lay.case_idx
        Me[np.ix_(ci, ci)] += tr.case.M
        Ke[np.ix_(ci, ci)] += tr.case.K
        Ce[np.ix_(ci, ci)] += tr.case.C
    Fe, FR = _applied_forces(system, lay)
    const, rotating = (Ke, Ce, Fe), (KR, CR, FR)
    k_const, c_const, split = _add_elements(system, lay, carrier_bearings, all_in_user, const, rotating)
    ms = system.meshes
    H = max((len(m.kappa) for m in ms), default=0)
    kappa = np.zeros((len(ms), H), complex)
    for j, m in enumerate(ms):
        kappa[j, :len(m.kappa)] = m.kappa
    ef, ea, ej = [], [], []
    for j, m in enumerate(ms):
        for f, a in zip(m.eps.freqs, m.eps.amps):
            ef.append(f)
            ea.append(a)
            ej.append(j)
    W = np.array([m.w for m in ms]).reshape(len(ms), n)
    return InertialModel(system, lay, Me, Ke, Ce, Fe, KR, CR, FR, W, k_const, c_const,
                         np.array([m.k_mean for m in ms]), np.array([m.c for m in ms]), kappa,
                         np.array([m.f_mesh for m in ms]), np.array(ef, float), np.array(ea, complex),
                         np.array(ej, int), W_, contact_loss, split, speed_ratio)


def _body_mass_matrix(system: LinearSystem, lay: CoordLayout) -> np.ndarray:
    """(ne, ne) diagonal mass [kg] and inertia [kg·m²] of the gear-train bodies in Exudyn coordinates."""
    Me = np.zeros((lay.ne, lay.ne))
    for b in system.train.bodies:
        g = next(gr for gr in lay.groups if gr[0] == b.name)
        idx = g[2]
        if b.translation:
            Me[idx[0], idx[0]] = Me[idx[1], idx[1]] = b.mass
        if b.tilt:     # rigid3d: axial, tilt about H, tilt about V
            Me[idx[2], idx[2]] = b.mass
            Me[idx[3], idx[3]] = Me[idx[4], idx[4]] = b.inertia_transverse
        if b.torsion:
            Me[idx[-1], idx[-1]] = b.inertia
    return Me


def _applied_forces(system: LinearSystem, lay: CoordLayout) -> tuple[np.ndarray, np.ndarray]:
    """(Fe (ne,) in Exudyn coordinates: gravity along global −Y [N], load torques [N·m]; FR (n,) on the
    linear DOFs: the cancelled centrifugal force of a train that leaves it out [N])."""
    tr, W_ = system.train, system.train.carrier_speed
    Fe, FR = np.zeros(lay.ne), np.zeros(system.n)
    for b in tr.bodies:
        g = next(gr for gr in lay.groups if gr[0] == b.name)
        if b.translation:
            Fe[g[2][1]] -= b.weight_mass * tr.gravity
    for ld in tr.loads:
        g = next(gr for gr in lay.groups if gr[0] == ld.body)
        Fe[g[2][-1]] += ld.torque
    if tr.case is not None:
        Fe[lay.case_idx] += tr.case.gravity_load(tr.gravity)     # the case's own weight, as the linear system has it
    if not tr.centrifugal:
        # the linear model leaves the centrifugal force out (literature form, mbs.model.lumped): the inertial
        # dynamics produce it, so cancel it here to integrate the same equations
        for b in tr.bodies:
            if b.frame == "carrier" and b.translation and np.any(b.center):
                h, v = system.index(f"{b.name}.H"), system.index(f"{b.name}.V")
                FR[[h, v]] -= rot(b.axis_angle).T @ (b.mass * W_ ** 2 * np.asarray(b.center, float))
    return Fe, FR


def _add_elements(system: LinearSystem, lay: CoordLayout, carrier_bearings, all_in_user: bool, const, rotating):
    """Add every element to the constant inertial matrices ``const = (Ke, Ce, Fe)`` when its inertial
    stiffness and damping are constant, else to the carrier-frame group ``rotating = (KR, CR, FR)`` on
    the linear DOFs (in place); (k_const, c_const of the meshes [N/m, N·s/m], element names by group)."""
    Ke, Ce, Fe = const
    KR, CR, FR = rotating
    W_ = system.train.carrier_speed
    A_of = _linear_map(system, lay)
    frames = _carrier_frame_flags(system)
    mesh_names = [m.name for m in system.meshes]
    k_const = np.zeros(len(mesh_names))
    c_const = np.zeros(len(mesh_names))
    split = {"constant": [], "rotating": []}
    for el in elements(system, carrier_bearings):
        ok, Kin, Cin, Fin = _const_in_inertial(el, A_of, frames, W_)
        mismatched = el.U.shape[0] == 2 and el.frame == "fixed" and np.any(el.U[:, frames == 1])
        if ok and not (all_in_user and not mismatched):
            Ke += Kin
            Ce += Cin
            Fe += Fin
            split["constant"].append(el.name)
            if el.name in mesh_names:
                j = mesh_names.index(el.name)
                k_const[j], c_const[j] = el.K[0, 0], el.C[0, 0]
            continue
        if el.name in mesh_names:   # the whole mesh force of a rotating mesh is in force()
            split["rotating"].append(el.name)
            continue
        if mismatched:
            raise NotImplementedError(f"transient: element {el.name!r} is a fixed-frame element on a carrier-frame "
                                      "body away from the centre; not supported")
        KR += el.U.T @ el.K @ el.U
        CR += el.U.T @ el.C @ el.U
        FR += el.U.T @ el.K @ el.offset
        split["rotating"].append(el.name)
    return k_const, c_const, split


def _linear_map(system: LinearSystem, lay: CoordLayout):
    """s -> A(s), the (n, ne) map from Exudyn displacement perturbations to the linear DOFs, before the
    model exists (a bare :class:`InertialModel` carrying only what :meth:`InertialModel.A` reads)."""
    probe = InertialModel.__new__(InertialModel)
    probe.system, probe.lay, probe.omega = system, lay, system.train.carrier_speed
    probe._A0, probe._Ac, probe._As = (probe._A_part(0.0, False), probe._A_part(0.0, True),
                                       probe._A_part(0.5 * math.pi, True))
    return probe.A


def _carrier_frame_flags(system: LinearSystem) -> np.ndarray:
    """(n,) frame flag of every linear DOF: 1 for a carrier-frame body, 0 otherwise."""
    frames = np.zeros(system.n)
    for b in system.train.bodies:
        if b.frame == "carrier":
            for d in b.dofs:
                frames[system.index(f"{b.name}.{d}")] = 1.0
    return frames
