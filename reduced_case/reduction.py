"""Craig-Bampton reduction of one sparse FE body with RBE2 masters, fixed DOFs and seat functionals.

Coordinates of the reduced body, in order: the 6 rigid DOFs of every master
(``X, Y, Z, RX, RY, RZ`` of the master node; its bore nodes follow it rigidly, RBE2),
the fixed-interface normal modes (masters and fixed DOFs clamped) up to a cutoff, and,
optionally, one *residual attachment mode* per seat direction: the static response of the
clamped body to a unit force on the seat functional ``W`` minus its modal part (MacNeal /
Rubin).  With those the reduced body is statically exact for any spring attached to the
seats, so isolators can be added later at the reduced level (two-level substructuring).

The RBE2 maps and seat functionals are in :mod:`.interfaces`.
"""
from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.linalg import get_blas_funcs

from gearbox_base.units import ConfigError

from .interfaces import rbe2_map
from .linalg import SPDSolver, SingularStiffness, blas_threads, lowest_modes, parallel, pardiso_threads

DOF_SUFFIX = ("X", "Y", "Z", "RX", "RY", "RZ")


@dataclass
class Master:
    name: str
    xyz: np.ndarray
    nodes: np.ndarray  # slave node ids (bore surface)


@dataclass
class ReducedBody:
    """Reduced matrices of one body on [master DOFs | modal | attachment] coordinates."""

    M: np.ndarray
    K: np.ndarray
    S: np.ndarray                     # seat functionals in reduced coordinates (3 n_seat, n)
    n_master_dof: int
    n_modes: int       # fixed-interface modes followed by the second-order constraint modes
    n_attach: int
    mode_freqs_Hz: np.ndarray
    master_names: tuple[str, ...] = ()
    master_xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    timings: dict = field(default_factory=dict)
    basis: np.ndarray | None = None   # interior displacement basis (not saved)
    interior: np.ndarray | None = None
    slave_maps: list | None = None    # per master: (slave dofs, R)
    # Foundation-force recovery (bodies with fixed DOFs only), (3, n) each: the total force the body
    # exerts ON its supports (the fixed DOFs) in global X, Y, Z is  F = foundation_K q + foundation_M q''
    # [N], i.e. minus the support reaction on the body,  r_f = K_fa u_a + M_fa u_a''  with u_a = V q.
    foundation_K: np.ndarray | None = None
    foundation_M: np.ndarray | None = None
    # (3, n): resultant of the body's inertia forces per unit acceleration, global X, Y, Z:
    # sum over the nodes of (M V q'')_d -- the body's momentum rows (the force-summation recovery)
    inertia: np.ndarray | None = None
    # total mass of the body [kg], every node counted (fixed ones too): the weight it puts on its supports
    mass_kg: float | None = None

    def arrays(self, prefix: str) -> dict:
        out = {f"{prefix}M": self.M, f"{prefix}K": self.K, f"{prefix}S": self.S,
               f"{prefix}sizes": np.array([self.n_master_dof, self.n_modes, self.n_attach]),
               f"{prefix}freqs": self.mode_freqs_Hz, f"{prefix}master_names": np.array(self.master_names, dtype=str),
               f"{prefix}master_xyz": np.asarray(self.master_xyz, float).reshape(-1, 3)}
        for k in ("foundation_K", "foundation_M", "inertia", "mass_kg"):
            if getattr(self, k) is not None:
                out[f"{prefix}{k}"] = np.asarray(getattr(self, k))
        return out

    @classmethod
    def from_arrays(cls, d, prefix: str) -> "ReducedBody":
        nb, nm, na = (int(v) for v in d[f"{prefix}sizes"])
        fnd = {k: d[f"{prefix}{k}"] for k in ("foundation_K", "foundation_M", "inertia") if f"{prefix}{k}" in d}
        if f"{prefix}mass_kg" in d:
            fnd["mass_kg"] = float(d[f"{prefix}mass_kg"])
        return cls(M=d[f"{prefix}M"], K=d[f"{prefix}K"], S=d[f"{prefix}S"], n_master_dof=nb, n_modes=nm,
                   n_attach=na, mode_freqs_Hz=d[f"{prefix}freqs"],
                   master_names=tuple(str(s) for s in d[f"{prefix}master_names"]), master_xyz=d[f"{prefix}master_xyz"],
                   **fnd)


def residual_static(KinvF: np.ndarray, F, Phi: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Static response K⁻¹F without its part in the retained (mass-normalised) modes Phi with
    eigenvalues lam: K⁻¹F − Φ Λ⁻¹ Φᵀ F (attachment, second-order constraint and dashpot modes).
    ``KinvF`` is overwritten with the result; F may be sparse."""
    PtF = (F.T @ Phi).T if sp.issparse(F) else Phi.T @ F
    C = np.asarray(PtF) / lam[:, None]
    # all cores for the large (FE-level) case, called between PARDISO solves, never during one;
    # the level-2 calls are small and must not pay threadpoolctl's ~ms
    with blas_threads() if KinvF.shape[0] > 50_000 else contextlib.nullcontext():
        if KinvF.flags.f_contiguous and KinvF.ndim == 2:
            # a Fortran-ordered block (the seat modes): subtract in its own layout, (Φ C)ᵀ = Cᵀ Φᵀ
            # (the row-major product subtracted across the layouts is far slower at paper scale)
            KT = KinvF.T
            for r in range(0, KinvF.shape[0], _ROW_BLOCK):
                KT[:, r:r + _ROW_BLOCK] -= C.T @ Phi[r:r + _ROW_BLOCK].T
        else:
            for r in range(0, KinvF.shape[0], _ROW_BLOCK):      # (no n x k temporary)
                KinvF[r:r + _ROW_BLOCK] -= Phi[r:r + _ROW_BLOCK] @ C
    return KinvF


def _unit_columns(X: np.ndarray) -> None:
    """Scale every column of X to unit length in place (BLAS nrm2 per column: no squared copy)."""
    nrm2 = get_blas_funcs("nrm2", (X,))
    for j in range(X.shape[1]):
        X[:, j] /= nrm2(X[:, j]) + 1e-300


class Matrices(list):
    """``[K, M]`` handed over to :func:`craig_bampton` in place of ``K, M`` (with ``M=None``):
    the list is emptied once the matrices are partitioned, so the full matrices are freed
    before the factorisation (paper-scale meshes: ~2 GB of the outer shell)."""


def craig_bampton(*args, **kw):
    """Reduce one body (see :func:`_craig_bampton`), under :func:`~reduced_case.linalg.pardiso_threads`."""
    with pardiso_threads():
        return _craig_bampton(*args, **kw)


def _craig_bampton(K: sp.csr_matrix, M: sp.csr_matrix, nodes: np.ndarray, masters: list[Master],
                  fixed_nodes: np.ndarray, f_cut: float, W: sp.csr_matrix | None = None,
                  attachment: bool = True, keep_basis: bool = False, name: str = "body",
                  progress=None, full_matrices: bool = False, inertia_modes: bool = True,
                  f_converge: float | None = None):
    """Reduce one body.  See module docstring.  ``progress(phase, info)`` reports phases.
    ``f_cut`` [Hz]: fixed-interface modes kept up to it; ``f_converge`` [Hz]: they are converged up
    to it only, those between it and ``f_cut`` are kept as they stand (see
    :func:`~reduced_case.linalg.lowest_modes`).

    With ``full_matrices`` also returns the unreduced master-level (K, M) (sparse, on
    [master DOFs | interior DOFs]) for validation.

    If the body has fixed DOFs, the reduced body also carries the foundation-force recovery
    ``foundation_K``, ``foundation_M`` (3 x n): the force the body exerts on its supports in
    global X, Y, Z, ``F = -(K_fa u_a + M_fa u_a'')`` summed per direction over the fixed DOFs f,
    with ``u_a`` the reduced displacement of every other DOF (interior and bore slaves).  It is
    statically exact when the reduced basis spans the static response (attachment modes);
    damping rows follow from the damping law of the caller (e.g. Rayleigh: alpha F_M + beta F_K).
    """
    t0 = time.perf_counter()
    tm = {}
    if isinstance(K, Matrices):
        K, M = K.pop(0), K.pop(0)
    part = _partition(K, M, nodes, masters, fixed_nodes, name, full_matrices)
    del K, M                  # the full matrices go before the factorisation
    tm["partition"] = time.perf_counter() - t0
    solver = _factorise(part, name, tm, progress)
    Psi, freqs, Phi, Y = _interior_modes(part, solver, f_cut, f_converge, inertia_modes, tm, progress)
    Wi = W[:, part.interior] if W is not None else None
    if progress and W is not None and attachment:
        progress("attachment_modes", dict(n=W.shape[0]))
    t = time.perf_counter()
    G = _seat_modes(Wi, solver, Phi, freqs) if W is not None and attachment else np.zeros((len(part.interior), 0))
    tm["attachment_modes"] = time.perf_counter() - t
    solver.free()
    G = np.ascontiguousarray(G, dtype=np.float64)        # row-major double for the projections
    if progress:
        progress("projection", dict(n_basis=Psi.shape[1] + Phi.shape[1] + Y.shape[1] + G.shape[1]))
    t = time.perf_counter()
    V = [Psi, Phi, Y, G]                  # the interior basis, kept as blocks (no stacked copy)
    Kr, Mr, S, FK, FM, inertia = _project(part, V, Wi)
    n_phi, n_y, n_g = Phi.shape[1], Y.shape[1], G.shape[1]
    V = np.hstack(V) if keep_basis else None
    del Psi, Phi, Y, G
    tm["projection"] = time.perf_counter() - t
    tm["total"] = time.perf_counter() - t0
    rb = ReducedBody(M=Mr, K=Kr, S=np.asarray(S), n_master_dof=part.nb, n_modes=n_phi + n_y, n_attach=n_g,
                     mode_freqs_Hz=freqs, master_names=tuple(m.name for m in masters),
                     master_xyz=np.array([m.xyz for m in masters]).reshape(-1, 3), timings=tm,
                     basis=V, interior=part.interior if keep_basis else None,
                     slave_maps=part.slave_maps if keep_basis else None, foundation_K=FK, foundation_M=FM,
                     inertia=inertia, mass_kg=part.mass_kg)
    if full_matrices:
        return rb, part.full
    return rb


@dataclass
class _Partition:
    """One body's matrices split into interior (i) and RBE2 master (s: slaves through R) parts,
    with the recovery rows taken before the full matrices go."""

    interior: np.ndarray            # interior DOFs (neither fixed nor bore slaves)
    nb: int                         # master DOFs (6 per master)
    slave_maps: list                # per master: (slave DOFs, R (3 n_slave, 6))
    K_ii: sp.csr_matrix
    M_ii: sp.csr_matrix
    K_is: np.ndarray | None         # (n_i, nb) interior-master coupling through R
    M_is: np.ndarray | None
    K_ss: np.ndarray | None         # (nb, nb)
    M_ss: np.ndarray | None
    support_rows: tuple | None      # (K, M) force-ON-the-supports rows, bodies with fixed DOFs
    inertia_rows: sp.csc_matrix
    full: tuple | None              # the unreduced master-level (K, M), with full_matrices
    mass_kg: float = 0.0            # total mass (rᵀ M r for a unit translation r, every node) [kg]


def _partition(K, M, nodes, masters, fixed_nodes, name: str, full_matrices: bool) -> _Partition:
    ndof = K.shape[0]
    is_dep = np.zeros(ndof, bool)
    fixed_dofs = (3 * np.asarray(fixed_nodes, np.int64)[:, None] + np.arange(3)).ravel()
    is_dep[fixed_dofs] = True
    slave_maps = []
    for m in masters:
        sd = (3 * m.nodes[:, None] + np.arange(3)).ravel()
        if is_dep[sd].any():
            raise ConfigError(f"{name}: bore {m.name!r} shares nodes with another bore or a fixed group")
        is_dep[sd] = True
        slave_maps.append((sd, rbe2_map(nodes[m.nodes], m.xyz)))
    interior = np.where(~is_dep)[0]
    nb = 6 * len(masters)
    if nb == 0 and len(fixed_dofs) == 0:
        raise SingularStiffness(f"{name}: singular stiffness -- no fixed DOFs and no masters, the body is free")
    K_i, M_i = K[interior], M[interior]
    K_ii = K_i[:, interior].tocsr()
    M_ii = M_i[:, interior].tocsr()
    K_is = M_is = K_ss = M_ss = None
    if nb:
        sl = np.concatenate([s for s, _ in slave_maps])
        R = sp.block_diag([sp.csr_matrix(r) for _, r in slave_maps], format="csr")
        K_is = (K_i[:, sl] @ R).toarray()
        M_is = (M_i[:, sl] @ R).toarray()
        K_ss = (R.T @ (K[sl][:, sl] @ R)).toarray()
        M_ss = (R.T @ (M[sl][:, sl] @ R)).toarray()
    del K_i, M_i
    # the rows the foundation-force and inertia recovery need, taken now so that K and M
    # can go before the factorisation.  The support reaction on the body at the fixed DOFs f is
    # r_f = K_fa u_a + M_fa u_a'' (u_f = 0, no load at f); the force ON the supports is -r_f
    support_rows = (_direction_sum(K, fixed_dofs, -1.0), _direction_sum(M, fixed_dofs, -1.0)) if len(fixed_dofs) else None
    inertia_rows = _direction_sum(M, None, 1.0)
    full = None
    if full_matrices:
        if nb:
            full = (sp.bmat([[sp.csr_matrix(K_ss), sp.csr_matrix(K_is).T], [sp.csr_matrix(K_is), K_ii]], format="csr"),
                    sp.bmat([[sp.csr_matrix(M_ss), sp.csr_matrix(M_is).T], [sp.csr_matrix(M_is), M_ii]], format="csr"))
        else:
            full = (K_ii, M_ii)
    mass = float(inertia_rows[1][:, 1::3].sum())       # Σ_ij M[3i+1, 3j+1]: the Y translation's mass
    return _Partition(interior, nb, slave_maps, K_ii, M_ii, K_is, M_is, K_ss, M_ss, support_rows, inertia_rows,
                      full, mass)


def _factorise(part: _Partition, name: str, tm: dict, progress) -> SPDSolver:
    """The kept factor of the fixed-interface stiffness K_ii."""
    if progress:
        progress("factorise", dict(n=len(part.interior)))
    t = time.perf_counter()
    solver = SPDSolver(part.K_ii, name=f"{name} stiffness (fixed interface)")
    tm["factorise"] = time.perf_counter() - t
    if progress:
        progress("factorised", dict(out_of_core=solver.out_of_core, factor_GB=round(solver.factor_bytes / 1e9, 2),
                                    precision=solver.precision,
                                    **({"solve_error": float(f"{solver.solve_error:.1e}")} if not solver.exact else {}),
                                    **({"note": solver.precision_note} if solver.precision_note else {})))
    return solver


def _interior_modes(part: _Partition, solver: SPDSolver, f_cut, f_converge, inertia_modes: bool, tm: dict, progress):
    """Static constraint modes Psi, fixed-interface modes (frequencies [Hz], Phi) below ``f_cut``
    and the second-order constraint modes Y."""
    n_i, nb = len(part.interior), part.nb
    t = time.perf_counter()
    Psi = -solver.solve(part.K_is) if nb else np.zeros((n_i, 0))
    tm["constraint_modes"] = time.perf_counter() - t
    if progress:
        progress("eigen", dict(f_cut=f_cut))
    t = time.perf_counter()
    if f_cut > 0:
        it = (lambda m, info: progress("eigen_iteration", dict(info, basis=m))) if progress else None
        freqs, Phi = lowest_modes(part.K_ii, part.M_ii, solver, f_cut, progress=it, f_converge=f_converge)
    else:
        freqs, Phi = np.zeros(0), np.zeros((n_i, 0))
    tm["eigen"] = time.perf_counter() - t
    t = time.perf_counter()
    if inertia_modes and nb:
        # second-order constraint modes: static interior response to the inertia loads of
        # unit master accelerations, minus its modal part (converges CB much faster for
        # the RBE2 bores, whose local deformation the retained modes capture poorly)
        F = parallel(part.M_ii) @ Psi + part.M_is          # (MKL's spmm: its own threads)
        Y = residual_static(solver.solve(F), F, Phi, (2 * np.pi * freqs) ** 2)
        _unit_columns(Y)
    else:
        Y = np.zeros((n_i, 0))
    tm["inertia_modes"] = time.perf_counter() - t
    return Psi, freqs, Phi, Y


def _seat_modes(Wi, solver: SPDSolver, Phi, freqs) -> np.ndarray:
    """Residual attachment modes of the seat functionals ``Wi`` (on the interior), unit columns.

    One column block at a time: the dense seat loads, their solves and PARDISO's Fortran copies
    never exist for all seats at once (paper-scale meshes).  Kept in float32 while the factor is
    alive when the solves are single-precision anyway (rounding 6e-8 << their 1e-4; the caller
    returns to double once the factor is freed), Fortran-ordered so that PARDISO writes each
    block's solution straight into it: blocks of _SOLVE_BLOCK columns (fewer solve calls, each of
    which reads the whole factor) at the memory of one dense right-hand side block."""
    lam = (2 * np.pi * freqs) ** 2
    WT = Wi.T.tocsc()
    G = np.empty((Wi.shape[1], WT.shape[1]), np.float64 if solver.exact else np.float32, order="F")
    for s in range(0, WT.shape[1], _SOLVE_BLOCK):
        c = slice(s, min(s + _SOLVE_BLOCK, WT.shape[1]))
        _unit_columns(residual_static(solver.solve(WT[:, c], out=G[:, c]), WT[:, c], Phi, lam))   # (conditioning)
    return G


def _project(part: _Partition, V: list[np.ndarray], Wi):
    """Reduced K, M, seat rows S and the recovery rows (support F_K, F_M or None; inertia) on
    [masters | interior basis blocks V]."""
    nb = part.nb
    Kr = _gram(parallel(part.K_ii), V)
    Mr = _gram(parallel(part.M_ii), V)
    if nb:
        KisV = np.hstack([part.K_is.T @ B for B in V])
        MisV = np.hstack([part.M_is.T @ B for B in V])
        Kr[:nb] += KisV
        Kr[:, :nb] += KisV.T
        Kr[:nb, :nb] += part.K_ss
        Mr[:nb] += MisV
        Mr[:, :nb] += MisV.T
        Mr[:nb, :nb] += part.M_ss
    Kr = 0.5 * (Kr + Kr.T)
    Mr = 0.5 * (Mr + Mr.T)
    S = np.hstack([Wi @ B for B in V]) if Wi is not None else np.zeros((0, sum(B.shape[1] for B in V)))
    FK = FM = None
    if part.support_rows is not None:      # force ON the supports in global X, Y, Z (see _craig_bampton)
        FK, FM = (_rows_times_basis(d, part.interior, V, part.slave_maps) for d in part.support_rows)
    inertia = _rows_times_basis(part.inertia_rows, part.interior, V, part.slave_maps)
    return Kr, Mr, S, FK, FM, inertia


_COLUMN_BLOCK = 64   # columns of a dense interior block handled at once (memory at paper scale)
_SOLVE_BLOCK = 128   # seat loads per solve (fewer calls against the memory of one block)
_ROW_BLOCK = 65536   # rows of a dense update handled at once


def _gram(A, V: list[np.ndarray]) -> np.ndarray:
    """V^T A V for a symmetric A and a basis given as column blocks, computed
    ``_COLUMN_BLOCK`` columns at a time (never forms A V for the whole basis)."""
    sizes = [B.shape[1] for B in V]
    off = np.concatenate([[0], np.cumsum(sizes)])
    out = np.empty((off[-1], off[-1]))
    with blas_threads():     # no PARDISO call runs meanwhile
        for j, Bj in enumerate(V):
            for s in range(0, sizes[j], _COLUMN_BLOCK):
                c = slice(s, min(s + _COLUMN_BLOCK, sizes[j]))
                AB = A @ Bj[:, c]
                cols = slice(off[j] + c.start, off[j] + c.stop)
                for i, Bi in enumerate(V[:j]):              # upper block triangle; A is symmetric
                    out[off[i]:off[i + 1], cols] = Bi.T @ AB
                # diagonal block: its upper triangle only (the seat modes' block is most of the work)
                out[off[j]:off[j] + c.stop, cols] = Bj[:, :c.stop].T @ AB
    for j in range(len(V)):
        for i in range(j + 1, len(V)):
            out[off[i]:off[i + 1], off[j]:off[j + 1]] = out[off[j]:off[j + 1], off[i]:off[i + 1]].T
        D = out[off[j]:off[j + 1], off[j]:off[j + 1]]
        low = np.tril_indices(sizes[j], -1)
        D[low] = D.T[low]
    return out


def _direction_sum(A, rows, sign=1.0) -> sp.csc_matrix:
    """(3, n_dof): ``sign`` x the sum over the DOFs ``rows`` (None: all) of each global
    direction of the rows of A (DOF 3 i + d is direction d of node i)."""
    A = sp.csr_matrix(A)
    rows = np.arange(A.shape[0]) if rows is None else np.asarray(rows, np.int64)
    sub = A if len(rows) == A.shape[0] else A[rows]
    D = sp.csr_matrix((np.full(len(rows), sign), (rows % 3, np.arange(len(rows)))), shape=(3, len(rows)))
    return (D @ sub).tocsc()


def _rows_times_basis(dA, interior, V, slave_maps) -> np.ndarray:
    """(3, n): dA u with u = V q on the interior (V given as column blocks) and R q_master on
    the bore slaves (zero on the fixed DOFs)."""
    dAi = dA[:, interior]
    F = np.hstack([np.asarray(dAi @ B) for B in V])
    for i, (sd, R) in enumerate(slave_maps):
        F[:, 6 * i:6 * i + 6] += dA[:, sd] @ R
    return F


def expand(rb: ReducedBody, q: np.ndarray, n_dof: int) -> np.ndarray:
    """Full nodal displacement (n_dof,) of a reduced body from reduced coordinates ``q``
    (needs ``keep_basis``)."""
    u = np.zeros(n_dof)
    u[rb.interior] = rb.basis @ q
    for i, (sd, R) in enumerate(rb.slave_maps):
        u[sd] = R @ q[6 * i:6 * i + 6]
    return u
