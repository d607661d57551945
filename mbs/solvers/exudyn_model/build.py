"""Assembly of the Exudyn system of an :class:`InertialModel` (:func:`build_exudyn`)."""
from __future__ import annotations

import numpy as np

from ..inertial import InertialModel
from .bodies import add_nodes
from .condensation import CaseCondensation
from .connectors import (add_condensed_case, add_constant_couplings, add_force_couplings, add_prestep_couplings,
                         set_prestep)
from .handle import ExudynModel
from .operator_table import OperatorTable
from .sensors import add_sensors


def case_split(model: InertialModel) -> tuple[np.ndarray, np.ndarray]:
    """(u, w): Exudyn indices of the case DOFs that an element couples to anything outside the case
    (mass, stiffness, damping, forces of the time-varying part), and of the rest."""
    ci = np.asarray(model.lay.case_idx, int)
    if not len(ci):
        return ci, ci
    other = np.setdiff1d(np.arange(model.lay.ne), ci)
    touch = np.zeros(len(ci), bool)
    for A in (model.Me, model.Ke, model.Ce):
        touch |= np.any(A[np.ix_(ci, other)] != 0, axis=1) | np.any(A[np.ix_(other, ci)] != 0, axis=0)
    return ci[touch], ci[~touch]


def initial_accelerations(model: InertialModel, t: float, qe: np.ndarray, ve: np.ndarray) -> np.ndarray:
    """Me q̈ = total force at (t, qe, q̇e): the accelerations Exudyn computes at a start."""
    return np.linalg.solve(model.Me, model.total_force(t, qe, ve))


def build_exudyn(model: InertialModel, qe0: np.ndarray, ve0: np.ndarray, user_functions: bool = True,
                 mode: str = "force", step: float | None = None, condense_case: bool | None = None,
                 rho_inf: float = 0.9, case_force: str | None = None) -> ExudynModel:
    """Build the Exudyn system; ``user_functions=False`` leaves the time-varying part out
    (only valid for a model without it: used to prove the user function changes nothing).

    ``mode = "force"``: one vectorised ``forceUserFunction`` (+ Jacobian), called every Newton
    iteration; needed for tooth separation.  ``mode = "prestep"``: the time-varying part is
    linear in the coordinates, so it is a second ``ObjectGenericODE2`` on the body block whose
    stiffness, damping and force are set once per step (at the step's end time t + ``step``,
    where generalized-α enforces equilibrium) by ONE ``PreStepUserFunction``; the Newton
    iterations then run without Python (except for a condensed case).

    ``condense_case`` (default: when there is a case and ``step`` is given): see
    :class:`CaseCondensation`; valid for the generalized-α integrator with spectral radius
    ``rho_inf`` and the fixed step ``step`` only.  How the condensed case's force enters without the
    force-mode user function (``case_force``): ``"linear"`` (default) a linear ``ObjectGenericODE2``
    with the constant stiffness −H and its force vector set in the one prestep call (Exudyn's
    u-predictor replicated there, :meth:`CaseCondensation.prestep_linear`: no Python in the Newton
    iterations); ``"user"`` its own ``forceUserFunction`` + Jacobian, called every Newton iteration
    (the reference form)."""
    import exudyn as exu
    case_force = _checked_options(model, user_functions, mode, step, case_force)
    lay, nu = model.lay, model._nu
    case = model.system.train.case
    u_idx, w_idx = case_split(model)
    if condense_case is None:
        condense_case = case is not None and step is not None and len(w_idx) > 0 and nu < lay.ne
    if condense_case and (step is None or nu == lay.ne or not len(w_idx)):
        raise ValueError("build_exudyn: condense_case needs the step size, a case with uncoupled DOFs and no "
                         "time-varying term on the case")
    cc = None
    if condense_case:
        ae0 = initial_accelerations(model, 0.0, qe0, ve0)
        cc = CaseCondensation(model, step, rho_inf, u_idx, w_idx, qe0, ve0, ae0)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes = add_nodes(mbs, model, qe0, ve0, u_idx if condense_case else None)
    ex = np.array([i for c in nodes.coords for i in c], int)     # Exudyn coordinate -> model index
    if not condense_case and not np.array_equal(ex, np.arange(lay.ne)):
        raise AssertionError("exudyn coordinate order differs from the inertial model's layout")
    if np.any(ex[:nu] != np.arange(nu)):
        raise AssertionError("the body coordinates must lead the Exudyn coordinates")
    case_cols = np.searchsorted(lay.case_idx, u_idx) if condense_case else None
    add_constant_couplings(mbs, model, nodes, ex, case_cols, w_idx)
    # the time-varying part on the body block (the leading nu coordinates; the case only when an
    # Eq. 5 journal ties a carrier-frame element to it), plus the condensed case's bore node
    block = [n for n, c in zip(nodes.numbers, nodes.coords) if c and c[0] < nu]
    if sum(len(c) for c in nodes.coords if c and c[0] < nu) != nu:
        raise AssertionError("time-varying block does not match the body coordinates")
    force_mode = user_functions and mode == "force"
    table = OperatorTable(model) if user_functions and not model.contact_loss else None
    if force_mode:   # with a condensed case: one Python call for both
        n_out = nu + (len(u_idx) if cc is not None else 0)
        add_force_couplings(mbs, model, table, cc, block + ([nodes.numbers[-1]] if cc is not None else []), nu, n_out)
    linear_case = cc is not None and not force_mode and case_force == "linear"
    cobj = add_condensed_case(mbs, cc, nodes.numbers[-1], linear_case) if cc is not None and not force_mode else None
    tv = add_prestep_couplings(mbs, table, block, nu) if user_functions and mode == "prestep" else None
    # the bore node's Exudyn ODE2 coordinates: the trailing ones (asserted after Assemble)
    case_slice = slice(len(ex) - len(u_idx), len(ex)) if linear_case else None
    if tv is not None or linear_case:
        set_prestep(mbs, model, table, tv, nu, cc, cobj, case_slice)
    sensors = add_sensors(mbs, nodes)
    mbs.Assemble()
    if case_slice is not None and (mbs.GetNodeODE2Index(nodes.numbers[-1]) != case_slice.start
                                   or len(mbs.systemData.GetODE2Coordinates()) != case_slice.stop):
        raise AssertionError("condensed case: the bore node's coordinates are not the trailing ones")
    info = {"condensed_case_dofs": int(len(w_idx)) if condense_case else 0, "exudyn_coordinates": int(len(ex)),
            "case_force": ("linear" if linear_case else "user" if cc is not None and not force_mode else
                           "merged" if cc is not None else None)}
    return ExudynModel(SC, mbs, model, nodes.names, nodes.coords, sensors, cc, table, info=info,
                       case_object=cobj, case_slice=case_slice)


def _checked_options(model: InertialModel, user_functions: bool, mode: str, step, case_force) -> str:
    """``case_force`` (default "linear") after checking the option combination of :func:`build_exudyn`."""
    if not user_functions and (np.any(model.KR) or np.any(model.CR) or np.any(model.FR) or model.kappa.any()
                               or model.err_a.any() or np.any(model.k_const != model.k_mean)
                               or np.any(model.c_const != model.c_mesh) or model.contact_loss):
        raise ValueError("build_exudyn(user_functions=False): the model has time-varying or carrier-frame terms")
    if mode not in ("force", "prestep"):
        raise ValueError(f"build_exudyn: mode {mode!r}; choose force or prestep")
    if case_force is None:
        case_force = "linear"
    if case_force not in ("linear", "user"):
        raise ValueError(f"build_exudyn: case_force {case_force!r}; choose linear or user")
    if mode == "prestep" and (model.contact_loss or step is None):
        raise ValueError("build_exudyn: prestep mode needs the step size and no tooth separation")
    return case_force
