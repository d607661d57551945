"""The Exudyn coupling objects: constant couplings, the case superelement, the time-varying couplings
(force user function or prestep-set linear element) and the condensed case's force on its bores.

Exudyn (1.13) has no gear-mesh connector (``exudyn.machines`` holds involute geometry and ball bearings
only), and its connectors carry diagonal or per-coordinate springs, not a full non-symmetric 2x2 film law
between two moving bodies: every coupling is an ``ObjectGenericODE2`` over the nodes it ties, its
matrices as sparse C++ containers.
"""
from __future__ import annotations

import numpy as np

from ..inertial import InertialModel
from .bodies import Nodes
from .condensation import CaseCondensation
from .operator_table import OperatorTable

#: coupling matrices as sparse triplets in C++ (False: dense containers)
SPARSE = True


def matrix(a):
    """An Exudyn ``MatrixContainer`` of the dense array ``a``."""
    import exudyn as exu
    m = exu.MatrixContainer()
    m.SetWithDenseMatrix(np.asarray(a, float), useDenseMatrix=not SPARSE)
    return m


def triplet_matrix(trip, n: int):
    """An (n × n) Exudyn ``MatrixContainer`` from an (k, 3) array of (row, column, value)."""
    import exudyn as exu
    m = exu.MatrixContainer()
    m.SetWithSparseMatrix(trip, numberOfRows=n, numberOfColumns=n, useDenseMatrix=not SPARSE)
    return m


def _generic(mbs, name: str, node_numbers: list, M, K, D, **kw):
    """Add one ``ObjectGenericODE2`` (not shown) and return its object number."""
    from exudyn.itemInterface import ObjectGenericODE2, VObjectGenericODE2
    return mbs.AddObject(ObjectGenericODE2(name=name, nodeNumbers=node_numbers, massMatrix=matrix(M),
                                           stiffnessMatrix=matrix(K), dampingMatrix=matrix(D),
                                           visualization=VObjectGenericODE2(show=False), **kw))


def add_constant_couplings(mbs, model: InertialModel, nodes: Nodes, ex: np.ndarray, case_cols, w_idx) -> int:
    """``case_superelement`` (the case's M, K, C on its node; on ``case_cols`` of the case when condensed,
    None: all) and ``gear_train_couplings`` (every other constant mass, stiffness, damping and force over
    all nodes, ``ex`` the model index of each Exudyn coordinate); returns the latter's object number."""
    Mc = nodes.remaining_mass
    Kc, Cc = model.Ke.copy(), model.Ce.copy()
    case = model.system.train.case
    if case is not None:   # the case superelement as its own object (its M, K, C on its node)
        ci = model.lay.case_idx
        Mc[np.ix_(ci, ci)] -= case.M
        Kc[np.ix_(ci, ci)] -= case.K
        Cc[np.ix_(ci, ci)] -= case.C
        cl = np.arange(len(ci)) if case_cols is None else case_cols
        _generic(mbs, "case_superelement", [nodes.numbers[-1]], case.M[np.ix_(cl, cl)], case.K[np.ix_(cl, cl)],
                 case.C[np.ix_(cl, cl)])
    if case_cols is not None:   # the w-block lives in CaseCondensation; nothing outside the case may touch it
        for A in (Mc, Kc, Cc):
            if np.any(A[w_idx]) or np.any(A[:, w_idx]):
                raise AssertionError("condensed case DOFs are coupled outside the case")
    X = np.ix_(ex, ex)
    return _generic(mbs, "gear_train_couplings", nodes.numbers, Mc[X], Kc[X], Cc[X], forceVector=list(model.Fe[ex]))


def add_force_couplings(mbs, model: InertialModel, table: OperatorTable | None, cc: CaseCondensation | None,
                        node_numbers: list, nu: int, n_out: int):
    """``time_varying_couplings`` as ONE ``forceUserFunction`` with its exact ``jacobianUserFunction``,
    called every Newton iteration, over the body block (``nu`` coordinates) and, with a condensed case
    ``cc``, its bore node (``n_out`` coordinates in all); ``table`` None: tooth separation (the
    nonlinear force)."""
    out = np.zeros(n_out)

    def f_user(mbs_, t, itemNumber, q, q_t):
        if table is None:                  # tooth separation: the nonlinear force
            out[:nu] = model.force(t, q, q_t)[:nu]
        else:
            model.n_calls += 1
            table.at(t)
            if cc is None:
                return table.f - table.L @ np.array(q + q_t)
            out[:nu] = table.f - table.L @ np.array(q[:nu] + q_t[:nu])
        if cc is not None:
            out[nu:] = cc.force(t, q[nu:], q_t[nu:])
        return out

    def j_user(mbs_, t, itemNumber, q, q_t, fODE2, fODE2_t):
        J = np.zeros((len(out), len(out)))
        if table is None:
            Jq, Jv = model.jacobian(t, np.asarray(q[:nu]), np.asarray(q_t[:nu]))
            J[:nu, :nu] = fODE2 * Jq[:nu, :nu] + fODE2_t * Jv[:nu, :nu]
        else:
            table.at(t)
            J[:nu, :nu] = fODE2 * table.L[:, :nu] + fODE2_t * table.L[:, nu:]
        if cc is not None:
            J[nu:, nu:] = -fODE2 * cc.H
        return matrix(J)

    Z = np.zeros((len(out), len(out)))
    _generic(mbs, "time_varying_couplings", node_numbers, Z, Z, Z, forceUserFunction=f_user,
             jacobianUserFunction=j_user)


def add_condensed_case(mbs, cc: CaseCondensation, node_number: int, linear: bool) -> int | None:
    """``condensed_case``: the condensed case's force on its bores, g + H (u − u_p).  ``linear``: a linear
    element f = f_c − K u with K = −H, its force vector f_c = g − H u_p set by the prestep function
    (returns its object number); else a force user function + Jacobian per Newton iteration (None)."""
    ncu = len(cc.u_idx)
    Zc = np.zeros((ncu, ncu))
    if linear:
        return _generic(mbs, "condensed_case", [node_number], Zc, -cc.H, Zc, forceVector=list(np.zeros(ncu)))

    def fc_user(mbs_, t, itemNumber, q, q_t):
        return cc.force(t, q, q_t)

    def jc_user(mbs_, t, itemNumber, q, q_t, fODE2, fODE2_t):
        return matrix(-fODE2 * cc.H)

    _generic(mbs, "condensed_case", [node_number], Zc, Zc, Zc, forceUserFunction=fc_user, jacobianUserFunction=jc_user)
    return None


def add_prestep_couplings(mbs, table: OperatorTable, node_numbers: list, nu: int) -> int:
    """``time_varying_couplings`` as a linear element over the body block whose stiffness, damping and
    force the prestep function sets once per step (:func:`set_prestep`); returns its object number."""
    table.at(0.0)
    return _generic(mbs, "time_varying_couplings", node_numbers, np.zeros((nu, nu)), table.L[:, :nu],
                    table.L[:, nu:], forceVector=list(table.f))


def set_prestep(mbs, model: InertialModel, table: OperatorTable, tv: int | None, nu: int,
                cc: CaseCondensation | None, case_object: int | None, case_slice: slice | None):
    """ONE ``PreStepUserFunction``: the time-varying element ``tv`` (if any) at the step's end time, and
    the condensed case's force vector (``case_object`` on the Exudyn coordinates ``case_slice``)."""
    sd = mbs.systemData

    def prestep(mbs_, t):
        # Exudyn passes the time the step is solved for (its end time) and still holds the last
        # step's converged state; fresh containers each step: refilling a container that the
        # object holds breaks the Newton consistency
        if tv is not None:
            tK, tD = table.triplets(t)
            model.n_calls += 1
            mbs_.SetObjectParameter(tv, "stiffnessMatrix", triplet_matrix(tK, nu))
            mbs_.SetObjectParameter(tv, "dampingMatrix", triplet_matrix(tD, nu))
            mbs_.SetObjectParameter(tv, "forceVector", table.f)
        if case_object is not None:
            q = np.asarray(sd.GetODE2Coordinates())[case_slice]
            if cc.Xu is None:
                v = np.asarray(sd.GetODE2Coordinates_t())[case_slice]
                a = np.asarray(sd.GetODE2Coordinates_tt())[case_slice]
            else:
                v = a = None
            mbs_.SetObjectParameter(case_object, "forceVector", cc.prestep_linear(t, q, v, a))
        return True

    mbs.SetPreStepUserFunction(prestep)
