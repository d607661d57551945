"""Reference routes of the reduced case, for the tests and the benchmark only.

* :func:`reference_with_isolators`: the plain dense level-2 route (:meth:`TwinLayerCase.coupled_matrices`
  + :func:`final_reduction`, eagerly computed frequencies), which the fast route of
  :meth:`TwinLayerCase.with_isolators` must equal to round-off.
* :func:`direct_superelement`: the whole FE model (both shells + isolator springs) reduced in one
  Craig-Bampton step, which the two-level reduction must equal within the modal truncation.
"""
from __future__ import annotations

import math
import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from gearbox_base.units import ConfigError
from reduced_case import fe
from reduced_case.level1 import DEFAULT_CUTOFF_HZ
from reduced_case.level2 import foundation_rows, master_dof_names, rayleigh
from reduced_case.linalg import SPDSolver, lowest_modes, pardiso_threads
from reduced_case.interfaces import seat_functionals
from reduced_case.reduction import Master, craig_bampton, residual_static
from reduced_case.seats import Isolators, Layout
from reduced_case.superelement import CaseSuperelement


def final_reduction(M2, K2, C2, nb, cutoff_Hz, reduction="craig-bampton", enrich=True, extra_loads=None):
    """Second Craig-Bampton stage (dense): first ``nb`` coordinates are the masters.

    Interior basis: fixed-interface modes below ``cutoff_Hz`` plus (``enrich``) the
    second-order constraint modes ``K_ii^-1 (M_ii Psi + M_ib)`` minus their modal part --
    the inertia correction of the static constraint modes, which plain CB recovers only
    slowly through high modes for the RBE2 bores (1-2 % errors at half the cutoff on the
    test mesh without it) -- and, the same way, the static responses to ``extra_loads``
    (interior load patterns, n_interior x p; used for the isolator dashpots, see
    :meth:`TwinLayerCase.with_isolators`).  The enriched interior is re-diagonalised, so
    every interior coordinate is a (Ritz) mode: diagonal interior M and K.
    """
    I = slice(nb, None)
    Kii, Kib, Mii, Mib = K2[I, I], K2[I, :nb], M2[I, I], M2[I, :nb]
    cf = sla.cho_factor(Kii)
    Psi = -sla.cho_solve(cf, Kib)
    if reduction == "guyan" or cutoff_Hz <= 0:
        Z = np.zeros((Kii.shape[0], 0))
        fr = np.zeros(0)
    else:
        lam_c = (2 * math.pi * cutoff_Hz) ** 2
        w2, Phi = sla.eigh(Kii, Mii, subset_by_value=(-np.inf, lam_c), driver="gvx")
        if enrich:
            F = Mii @ Psi + Mib
            if extra_loads is not None:
                F = np.hstack([F, extra_loads])
            Y = residual_static(sla.cho_solve(cf, F), F, Phi, w2)
            Y -= Phi @ (Phi.T @ (Mii @ Y))          # M-orthogonal to the modes
            Y /= np.sqrt(np.einsum("ij,ij->j", Y, Mii @ Y))[None, :] + 1e-300
            B = np.hstack([Phi, Y])
            Kb, Mb = B.T @ Kii @ B, B.T @ Mii @ B
            # drop numerically dependent directions, then Ritz-diagonalise
            d, U = np.linalg.eigh(0.5 * (Mb + Mb.T))
            keep = d > 1e-9 * d.max()
            P = U[:, keep] / np.sqrt(d[keep])
            w2, Q = np.linalg.eigh(P.T @ (0.5 * (Kb + Kb.T)) @ P)
            Z = B @ (P @ Q)
        else:
            Z = Phi
        fr = np.sqrt(np.abs(w2)) / (2 * math.pi)
    n = K2.shape[0]
    T = np.zeros((n, nb + Z.shape[1]))
    T[:nb, :nb] = np.eye(nb)
    T[nb:, :nb] = Psi
    T[nb:, nb:] = Z
    proj = lambda A: 0.5 * ((T.T @ A @ T) + (T.T @ A @ T).T)
    return proj(M2), proj(K2), proj(C2), fr, T


def superelement_frequencies(M, K, n=None):
    """Natural frequencies [Hz] of (K, M) (reference route; the fast route leaves them lazy)."""
    w2 = sla.eigh(K, M, eigvals_only=True, driver="gv")
    return np.sqrt(np.abs(w2)) / (2 * math.pi)


def coupled_recovery(case, iso: Isolators) -> dict:
    """Recovery rows of ``case`` on the coordinates of :meth:`TwinLayerCase.coupled_matrices`, each (3, n2):
    ``inertia`` (inertia resultant of the whole case, global X, Y, Z) and ``reaction_K``,
    ``reaction_M`` (force ON the foundation from the outer shell's support reactions);
    a missing entry is None (a cache written before they existed)."""
    idx = case.layout.isolator_seats(iso.n, iso.pattern)
    ci, _ = case._select(case.inner, idx)
    co, _ = case._select(case.outer, idx)
    out = dict(inertia=None, reaction_K=None, reaction_M=None)
    if case.inner.inertia is not None and case.outer.inertia is not None:
        out["inertia"] = np.hstack([case.inner.inertia[:, ci], case.outer.inertia[:, co]])
    if case.outer.foundation_K is not None:
        for k, A in (("reaction_K", case.outer.foundation_K), ("reaction_M", case.outer.foundation_M)):
            F = np.zeros((3, len(ci) + len(co)))
            F[:, len(ci):] = A[:, co]
            out[k] = F
    return out


def reference_with_isolators(case, n_isolators, k_radial_N_m, c_radial_Ns_m, reduction="craig-bampton",
                             damper_modes=True, foundation="force-summation", cutoff_Hz=None, seat_layout="even"):
    """:meth:`TwinLayerCase.with_isolators` by the plain dense route (same subspace as the fast one)."""
    t0 = time.perf_counter()
    iso, fc = case._level2_options(n_isolators, k_radial_N_m, c_radial_Ns_m, None, None, None, None, cutoff_Hz,
                                   reduction, foundation, seat_layout)
    seats = case.layout.isolator_seats(iso.n, iso.pattern)
    nb = case.inner.n_master_dof
    M2, K2, C2 = case.coupled_matrices(iso)
    extra = None
    if damper_modes:
        ci, ri = case._select(case.inner, seats)
        co, ro = case._select(case.outer, seats)
        B = np.hstack([case.inner.S[np.ix_(ri, ci)], -case.outer.S[np.ix_(ro, co)]])
        extra = B[:, nb:].T @ iso.local_blocks(case.layout.seat_angles(seats))[1]
    Mf, Kf, Cf, fr_fixed, T = final_reduction(M2, K2, C2, nb, fc, reduction, extra_loads=extra)
    rec = {k: None if v is None else v @ T for k, v in coupled_recovery(case, iso).items()}
    return case._superelement(iso, fc, reduction, damper_modes, foundation, (Mf, Kf, Cf, fr_fixed, rec),
                              superelement_frequencies(Mf, Kf), t0)


def direct_superelement(mesh, layout: Layout, iso: Isolators, cutoff_Hz=DEFAULT_CUTOFF_HZ, zeta=0.01,
                        material=fe.STEEL, full_modes: float = 0.0, damper_modes: bool = True,
                        foundation: str = "force-summation"):
    """Reduce the full FE model (both shells + isolator springs) in one Craig-Bampton step.

    With ``damper_modes`` (as in :meth:`TwinLayerCase.with_isolators`) the basis also holds the
    residual attachment modes of the isolator seats (static response to the dashpot force
    patterns).  ``foundation``: recovery rows, see :meth:`TwinLayerCase.with_isolators`.
    Returns the superelement and, if ``full_modes`` > 0, all frequencies below
    ``full_modes`` Hz of the unreduced FE model (masters free, feet fixed)."""
    if foundation not in ("force-summation", "reaction"):
        raise ConfigError(f"foundation: must be 'force-summation' or 'reaction', got {foundation!r}")
    t_asm = time.perf_counter()
    subs = {b: mesh.body(b)[0] for b in ("inner", "outer")}
    Ks, Ms, offs = [], [], {}
    off = 0
    for b, sub in subs.items():
        K, M = fe.assemble(sub.nodes, sub.volumes[b], material)
        Ks.append(K); Ms.append(M)
        offs[b] = off
        off += sub.n_nodes
    nodes = np.vstack([subs["inner"].nodes, subs["outer"].nodes])
    idx = layout.isolator_seats(iso.n, iso.pattern)
    seats = [layout.seats()[i] for i in idx]
    Wi = seat_functionals(subs["inner"].nodes, subs["inner"].surfaces["seat_inner"], seats, layout.seat_radius_inner, layout.patch_radius, Ks[0].shape[0])
    Wo = seat_functionals(subs["outer"].nodes, subs["outer"].surfaces["seat_outer"], seats, layout.seat_radius_outer, layout.patch_radius, Ks[1].shape[0])
    B = sp.hstack([Wi, -Wo]).tocsr()
    Kl, Cl = iso.local_blocks([s[1] for s in seats])
    K = sp.block_diag(Ks, format="csr")
    M = sp.block_diag(Ms, format="csr")
    Kfull = (K + B.T @ sp.csr_matrix(Kl) @ B).tocsr()
    del K, Ks
    t_asm = time.perf_counter() - t_asm
    masters = [Master(n, layout.master_xyz[i], subs["inner"].group_nodes(f"bore_{n}")) for i, n in enumerate(layout.master_names)]
    fixed = subs["outer"].group_nodes("bolt_holes") + offs["outer"]
    fixed_dofs = (3 * np.asarray(fixed, np.int64)[:, None] + np.arange(3)).ravel()
    if B[:, fixed_dofs].nnz:
        raise ConfigError("mesh: the 'seat_outer' isolator patches touch the fixed 'bolt_holes' nodes")
    rb, (Kf_full, Mf_full) = craig_bampton(Kfull, M, nodes, masters, fixed, cutoff_Hz, W=B, attachment=damper_modes,
                                           name="twin-layer case", full_matrices=True)
    S = rb.S
    nb = rb.n_master_dof
    Kst = rb.K - S.T @ Kl @ S
    alpha, beta = rayleigh(zeta)
    C = alpha * rb.M + beta * Kst + S.T @ Cl @ S
    extra = S[:, nb:].T @ Cl if damper_modes else None
    Mf, Kf, Cf, fr_fixed, T = final_reduction(rb.M, rb.K, 0.5 * (C + C.T), nb, cutoff_Hz, extra_loads=extra)
    if foundation == "force-summation":
        FK, FC, FM = foundation_rows(Kf, Cf, Mf, nb, rb.inertia @ T, alpha)
    else:  # the isolators do not touch the feet (checked above): the rows of Kfull there are the steel's
        FK, FM = rb.foundation_K @ T, rb.foundation_M @ T
        FC = alpha * FM + beta * FK
    names = master_dof_names(layout.master_names) + [f"mode_{i + 1}" for i in range(len(fr_fixed))]
    se = CaseSuperelement(tuple(names), Mf, Kf, Cf, tuple(layout.master_names), layout.master_xyz,
                          superelement_frequencies(Mf, Kf), "", dict(direct=True, damper_modes=bool(damper_modes),
                                                                     timings=dict(assemble=t_asm, **rb.timings)),
                          foundation_K=FK, foundation_C=FC, foundation_M=FM)
    full = None
    if full_modes:  # unreduced FE (masters free, feet fixed): nonsingular through the isolators
        with pardiso_threads():
            sol = SPDSolver(Kf_full, name="full FE")
            full, _ = lowest_modes(Kf_full, Mf_full, sol, float(full_modes))
            sol.free()
    return se, full
