"""Two-level substructuring of the twin-layer case.

Level 1 (once per mesh): the inner shell (masters = 7 bores, RBE2) and the outer shell
(bolt holes fixed) are Craig-Bampton reduced separately, each with residual attachment
modes on every *candidate* isolator seat.  The candidate seats are the union over
N = 3..18 of the evenly spaced positions ``phase + 2 pi k / N`` on each isolator row
(102 angles per row), so every allowed isolator count is available; ``Layout.counts`` (the
``isolator_counts`` option) restricts them to the counts a study needs -- e.g. 36 seats for
3, 6, ..., 18 -- and the attachment solves and the projection shrink with them.

Level 2 (per isolator count and stiffness, dense, tens of milliseconds): pick the reduced
coordinates of the N used seats, add the isolator springs/dampers between the seat
functionals of the two shells, and Craig-Bampton reduce the coupled system again onto the
bore masters plus its fixed-interface modes below the cutoff, the second-order constraint
modes and the *dashpot modes* (below).  The fast route (:meth:`TwinLayerCase.with_isolators`)
puts each shell's interior on an M-orthonormal basis once (modal block Ritz-diagonalised,
candidate attachment modes orthogonalised against it; per count only a Cholesky factor of
the used seats' block), so the coupled interior has identity mass and its eigen problem is a
standard one; :func:`final_reduction` on :meth:`TwinLayerCase.coupled_matrices` is the
plain reference route (same subspace, same result to round-off; see the tests).

Dashpot modes: the paper's isolator dampers (6.6e5 N s/m: c w = 2.2e9 N/m at 538 Hz, 300x
the spring) load the seats much harder than the springs, and the fixed-interface modes of
the undamped coupled case do not span the local deformation under those forces.  The static
responses to the dashpot force patterns (3 per isolator with c > 0, minus their modal part)
join the interior basis: bore receptances of the test mesh went from 28 % (200 Hz) and 45 %
(538 Hz) off the unreduced FE model to 0.007 % and 0.5 %.

Foundation force: ``F = foundation_K q + foundation_C q' + foundation_M q''`` on the
superelement DOFs is the force of the case ON the foundation (minus the support reaction on
the feet), by force summation over the whole case (:func:`foundation_rows`: applied master
forces minus the inertia resultant) -- or, with ``foundation="reaction"``, from the outer
shell's level-1 support-reaction rows carried through both levels.  Both are exact for static
loads; the force summation converges 3-5x faster with the modal truncation.

The result is statically exact (the attachment modes span the response to any seat force)
and dynamically equal to a direct reduction of the full FE model with the same isolators
within the modal truncation (see tests/test_reduced_case_reduce.py).

Damping: steel as Rayleigh damping ``C = alpha M + beta K_structure`` fitted to a modal
damping ratio ``zeta`` (default 1 %) at the encased and differential mesh frequencies
(538.3 Hz and 1944.4 Hz) -- Rayleigh damping is basis-invariant, so it is exact at every
reduction level -- plus the isolator dampers (default 6.6e5 N s/m radial) as discrete
dashpots between the seats, projected like the springs.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from mbs.units import ConfigError, to_si

from . import fe
from .reduction import DOF_SUFFIX, Master, Matrices, ReducedBody, craig_bampton, residual_static, seat_functionals
from .superelement import CaseSuperelement

F_ENCASED_MESH = 538.3      # Hz, encased-stage mesh frequency f2
F_DIFF_MESH = 1944.4        # Hz, differential-stage mesh frequency f1
DEFAULT_CUTOFF_HZ = 1.5 * F_DIFF_MESH   # superelement modes kept up to 2917 Hz
LEVEL1_FACTOR = 1.25        # level-1 shells keep modes up to 1.25x the superelement cutoff
N_MIN, N_MAX = 3, 18
ALL_COUNTS = tuple(range(N_MIN, N_MAX + 1))   # isolator counts whose seats the shells carry by default
#: seat patterns of N isolators per row: "even" -- evenly spaced from the layout's phase (the paper's);
#: "bottom" -- the N seats of the finest even pattern the shells carry (that of the largest count,
#: 20 deg pitch for 18) nearest to the bottom of the case (-Y), ties towards +Z: a cradle, the same
#: as "even" at the largest count
SEAT_PATTERNS = ("even", "bottom")
MASTER_ORDER = ("in", "out", "m1", "m2", "m3", "m4", "m5")


@lru_cache(maxsize=None)
def candidate_fractions(counts: tuple[int, ...] = ALL_COUNTS) -> tuple[Fraction, ...]:
    """Seat angles (fractions of a turn) of N evenly spaced isolators, united over N in ``counts``:
    102 for 3..18, 36 for (3, 6, 9, 12, 15, 18)."""
    return tuple(sorted({Fraction(k, n) for n in counts for k in range(n)}))


def check_counts(counts, field: str = "isolator_counts") -> tuple[int, ...]:
    """Validated, sorted isolator counts (integers in 3..18, at least one)."""
    try:
        out = tuple(sorted({int(c) for c in counts}))
        ok = all(float(c) == int(c) and not isinstance(c, bool) for c in counts)
    except (TypeError, ValueError):
        out, ok = (), False
    if not ok or not out or not all(N_MIN <= c <= N_MAX for c in out):
        raise ConfigError(f"{field}: must be a non-empty list of integers in {N_MIN}..{N_MAX}, got {counts!r}")
    return out


@lru_cache(maxsize=None)
def _seat_index(n: int, n_rows: int, counts: tuple[int, ...] = ALL_COUNTS) -> np.ndarray:
    fr = candidate_fractions(counts)
    pos = {f: i for i, f in enumerate(fr)}
    return np.array([r * len(fr) + pos[Fraction(k, n)] for r in range(n_rows) for k in range(n)])


def _write_checkpoint(path, key: str, rb: ReducedBody):
    import json

    from mbs.atomic import atomic_output
    with atomic_output(path, ".tmp.npz") as tmp:
        np.savez(tmp, **rb.arrays(""), checkpoint_key=np.array(key), timings=np.array(json.dumps(rb.timings)))


def _read_checkpoint(path, key: str):
    """The finished shell (with its timings) of a checkpoint with the same content hash, else None."""
    import json
    import os

    if not os.path.exists(path):
        return None
    try:
        with np.load(path, allow_pickle=False) as d:
            if str(d["checkpoint_key"]) != key:
                return None
            rb = ReducedBody.from_arrays(d, "")
            rb.timings = json.loads(str(d["timings"]))
            return rb
    except Exception:
        return None      # unreadable (e.g. from an older version): reduce again


@dataclass(frozen=True)
class Layout:
    """Where the masters and seats are (from the parametric geometry or inferred from a mesh)."""

    master_names: tuple[str, ...]
    master_xyz: np.ndarray
    seat_radius_inner: float
    seat_radius_outer: float
    rows_x: tuple[float, ...]
    phase: float
    patch_radius: float
    counts: tuple[int, ...] = ALL_COUNTS   # isolator counts the candidate seats serve (fewer = cheaper level 1)

    def seats(self) -> list[tuple[float, float]]:
        """Candidate seats (x, angle): rows x candidate angles."""
        return [(x, self.phase + 2 * math.pi * float(fr)) for x in self.rows_x for fr in candidate_fractions(self.counts)]

    def seat_index(self, n: int) -> np.ndarray:
        """Indices into :meth:`seats` of ``n`` evenly spaced isolators on every row."""
        if int(n) not in self.counts:
            raise ConfigError(f"n_isolators: {n} has no seats in these reduced shells (reduced for isolator_counts "
                              f"{list(self.counts)}); reduce again with {n} in isolator_counts")
        return _seat_index(int(n), len(self.rows_x), self.counts)

    def isolator_seats(self, n: int, pattern: str = "even") -> np.ndarray:
        """Indices into :meth:`seats` of ``n`` isolators per row laid out by ``pattern``
        (:data:`SEAT_PATTERNS`)."""
        if pattern == "even":
            return self.seat_index(n)
        if pattern != "bottom":
            raise ConfigError(f"seat_layout: {pattern!r} is not a seat pattern; choose one of {', '.join(SEAT_PATTERNS)}")
        finest = self.seat_index(max(self.counts))
        per_row = len(finest) // len(self.rows_x)
        if int(n) > per_row:
            raise ConfigError(f"n_isolators: {n} seats on the bottom need {n} seats per row in the finest pattern, "
                              f"these shells have {per_row}")
        angles = np.array(self.seat_angles(finest[:per_row]))
        # distance from the bottom; towards +Z (cos > 0) first on ties, by a margin far below the pitch
        rank = np.abs(np.angle(np.exp(1j * (angles + math.pi / 2)))) - 1e-9 * np.cos(angles)
        chosen = np.sort(np.argsort(rank, kind="stable")[:int(n)])
        return np.concatenate([finest[r * per_row + chosen] for r in range(len(self.rows_x))])

    def seat_angles(self, idx) -> list[float]:
        fr = candidate_fractions(self.counts)
        return [self.phase + 2 * math.pi * float(fr[i % len(fr)]) for i in idx]

    def with_counts(self, counts) -> "Layout":
        from dataclasses import replace

        return replace(self, counts=check_counts(counts))

    def to_dict(self) -> dict:
        d = dict(master_names=list(self.master_names), master_xyz=np.asarray(self.master_xyz).tolist(),
                 seat_radius_inner=self.seat_radius_inner, seat_radius_outer=self.seat_radius_outer,
                 rows_x=list(self.rows_x), phase=self.phase, patch_radius=self.patch_radius)
        if self.counts != ALL_COUNTS:     # the default stays out: cache keys of existing shells unchanged
            d["counts"] = list(self.counts)
        return d

    @classmethod
    def from_dict(cls, d) -> "Layout":
        return cls(tuple(d["master_names"]), np.array(d["master_xyz"], float), float(d["seat_radius_inner"]),
                   float(d["seat_radius_outer"]), tuple(d["rows_x"]), float(d["phase"]), float(d["patch_radius"]),
                   tuple(int(c) for c in d.get("counts", ALL_COUNTS)))

    @classmethod
    def from_geometry(cls, g) -> "Layout":
        m = g.masters()
        return cls(tuple(m), np.array([m[k] for k in m]), g.inner_outer_radius, g.outer_tube_inner_radius,
                   tuple(g.isolator_rows_x), g.isolator_phase, g.isolator_diameter / 2)

    @classmethod
    def infer(cls, mesh, phase=math.pi / 2, patch_radius=0.04, rows_x=None) -> "Layout":
        """Documented rule for imported meshes: master = area-weighted centroid of its bore
        group; seat radii = mean radial distance of the seat groups from the X axis; one
        isolator row at the mid-length of ``seat_inner`` unless ``rows_x`` is given."""
        from .reduction import surface_node_weights

        names, xyz = [], []
        for k in MASTER_ORDER:
            if f"bore_{k}" not in mesh.surfaces:
                raise ConfigError(f"mesh: missing bore group 'bore_{k}' (need {', '.join('bore_' + n for n in MASTER_ORDER)})")
            ids, w = surface_node_weights(mesh.nodes, mesh.surfaces[f"bore_{k}"])
            names.append(k)
            xyz.append((mesh.nodes[ids] * w[:, None]).sum(0) / w.sum())
        radii = {}
        for g in ("seat_inner", "seat_outer"):
            if g not in mesh.surfaces:
                raise ConfigError(f"mesh: missing seat group {g!r}")
            p = mesh.nodes[np.unique(mesh.surfaces[g])]
            radii[g] = float(np.mean(np.hypot(p[:, 1], p[:, 2])))
        if rows_x is None:
            p = mesh.nodes[np.unique(mesh.surfaces["seat_inner"])]
            rows_x = (0.5 * (p[:, 0].min() + p[:, 0].max()),)
        return cls(tuple(names), np.array(xyz), radii["seat_inner"], radii["seat_outer"], tuple(rows_x), phase, patch_radius)


@dataclass(frozen=True)
class Isolators:
    n: int
    k_radial: float
    c_radial: float
    k_tangential: float
    k_axial: float
    c_tangential: float
    c_axial: float
    pattern: str = "even"

    @classmethod
    def make(cls, n, k_radial=7.3e6, c_radial=6.6e5, k_tangential=None, k_axial=None,
             c_tangential=None, c_axial=None, pattern: str = "even") -> "Isolators":
        """Validated isolator set.  ``None`` tangential/axial values default to the radial ones
        (the paper gives one stiffness and one damping per spring element); ``pattern`` is the seat
        pattern (:data:`SEAT_PATTERNS`)."""
        if isinstance(n, (float, np.floating)) and float(n).is_integer():
            n = int(n)
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not (N_MIN <= n <= N_MAX):
            raise ConfigError(f"n_isolators: must be an integer in {N_MIN}..{N_MAX}, got {n!r}")
        kr = to_si(k_radial, "stiffness", "isolator.k_radial")
        cr = to_si(c_radial, "damping", "isolator.c_radial")
        kt = kr if k_tangential is None else to_si(k_tangential, "stiffness", "isolator.k_tangential")
        ka = kr if k_axial is None else to_si(k_axial, "stiffness", "isolator.k_axial")
        ct = cr if c_tangential is None else to_si(c_tangential, "damping", "isolator.c_tangential")
        ca = cr if c_axial is None else to_si(c_axial, "damping", "isolator.c_axial")
        for nm, v in (("k_radial", kr), ("k_tangential", kt), ("k_axial", ka)):
            if not (0 < v <= 1e12):
                raise ConfigError(f"isolator.{nm}: must be in (0, 1e12] N/m, got {v!r}")
        for nm, v in (("c_radial", cr), ("c_tangential", ct), ("c_axial", ca)):
            if not (0 <= v <= 1e10):
                raise ConfigError(f"isolator.{nm}: must be in [0, 1e10] N*s/m, got {v!r}")
        if pattern not in SEAT_PATTERNS:
            raise ConfigError(f"seat_layout: {pattern!r} is not a seat pattern; choose one of {', '.join(SEAT_PATTERNS)}")
        return cls(int(n), kr, cr, kt, ka, ct, ca, pattern)

    def key(self) -> dict:
        """The set's identity for content hashes (the even pattern stays out: hashes of even sets unchanged)."""
        d = vars(self).copy()
        if d["pattern"] == "even":
            del d["pattern"]
        return d

    def local_blocks(self, angles) -> tuple[np.ndarray, np.ndarray]:
        """Global 3x3 stiffness [N/m] and damping [N s/m] of each isolator (radial, tangential,
        axial directions at angle ``th`` from +Z toward +Y), block-diagonal (3 n x 3 n)."""
        th = np.asarray(angles, float)
        n = len(th)
        z, o = np.zeros(n), np.ones(n)
        er = np.stack([z, np.sin(th), np.cos(th)], 1)
        et = np.stack([z, np.cos(th), -np.sin(th)], 1)
        ex = np.stack([o, z, z], 1)
        P = [np.einsum("ni,nj->nij", e, e) for e in (er, et, ex)]
        out = []
        for vals in ((self.k_radial, self.k_tangential, self.k_axial), (self.c_radial, self.c_tangential, self.c_axial)):
            blocks = vals[0] * P[0] + vals[1] * P[1] + vals[2] * P[2]
            A = np.zeros((3 * n, 3 * n))
            for i in range(3):
                for j in range(3):
                    A[3 * np.arange(n) + i, 3 * np.arange(n) + j] = blocks[:, i, j]
            out.append(A)
        return out[0], out[1]


@lru_cache(maxsize=None)
def _blas_controller():
    """One threadpoolctl controller (scanning the loaded libraries costs ~4 ms per
    ``threadpool_limits`` call, 5 % of a level-2 reduction)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def rayleigh(zeta: float, f_a: float = F_ENCASED_MESH, f_b: float = F_DIFF_MESH) -> tuple[float, float]:
    """alpha, beta giving damping ratio ``zeta`` at f_a and f_b."""
    wa, wb = 2 * math.pi * f_a, 2 * math.pi * f_b
    return 2 * zeta * wa * wb / (wa + wb), 2 * zeta / (wa + wb)


def master_dof_names(names) -> list[str]:
    return [f"{m}.{s}" for m in names for s in DOF_SUFFIX]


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


def foundation_rows(K, C, M, nb, inertia, alpha):
    """Force-summation recovery of the force ON the foundation, (F_K, F_C, F_M), each (3, n).

    The whole case (both shells, isolators internal) is in dynamic equilibrium under the
    forces applied at its masters, its inertia and mass-proportional damping forces, and the
    support reactions; steel stiffness (rigid translations are free of strain), the
    ``beta K`` damping and the isolators (seat functionals are averages) add nothing to the
    resultant.  Hence, per global direction d,

        F_d = sum over masters of (M q'' + C q' + K q)[master.d] - m_d (q'' + alpha q'),

    with ``m`` (3 x n) the case's inertia-resultant rows on the superelement coordinates and
    the first ``nb`` coordinates the masters (6 each: X, Y, Z, RX, RY, RZ).  This equals
    minus the support reaction of the FE model for any response in the reduced basis, and
    converges with the modal truncation like the (fast) effective masses instead of like
    the stresses at the feet (see the tests: 3-5x smaller errors than the reaction rows).
    """
    E = np.zeros((3, K.shape[0]))
    for i in range(nb // 6):
        E[:, 6 * i:6 * i + 3] = np.eye(3)
    return E @ K, E @ C - alpha * inertia, E @ M - inertia


def superelement_frequencies(M, K, n=None):
    """Natural frequencies [Hz] of (K, M) (reference route; the fast route leaves them lazy)."""
    w2 = sla.eigh(K, M, eigvals_only=True, driver="gv")
    return np.sqrt(np.abs(w2)) / (2 * math.pi)


def _assemble_timed(sub, bname: str, material) -> tuple["Matrices", float]:
    """K, M of one shell's sub-mesh (a :class:`Matrices`, which craig_bampton empties) and the seconds taken."""
    t = time.perf_counter()
    return Matrices(fe.assemble(sub.nodes, sub.volumes[bname], material)), time.perf_counter() - t


class TwinLayerCase:
    """Reduced inner and outer shells; isolators are assembled at the reduced level."""

    def __init__(self, inner: ReducedBody, outer: ReducedBody, layout: Layout, provenance: dict, content_hash: str,
                 zeta: float = 0.01):
        self.inner, self.outer, self.layout = inner, outer, layout
        self.provenance = provenance
        self.content_hash = content_hash
        self.zeta = zeta

    # ------------------------------------------------------------------ building
    @classmethod
    def from_mesh(cls, mesh, layout: Layout, cutoff_Hz: float = DEFAULT_CUTOFF_HZ, level1_factor: float = LEVEL1_FACTOR,
                  material=fe.STEEL, progress=None, provenance=None, content_hash="", keep_basis=False,
                  checkpoint=None) -> "TwinLayerCase":
        """Reduce both shells.  ``checkpoint`` (a path prefix, with a non-empty ``content_hash``):
        each reduced shell is written to ``<checkpoint>.<shell>.npz`` as soon as it is done and
        read back by a later call with the same hash instead of being reduced again, so an
        interrupted paper-scale run resumes after the last finished shell (the caller removes the
        files once the whole case is saved).  Not with ``keep_basis`` (bases are not saved)."""
        if not (cutoff_Hz > 0):
            raise ConfigError(f"cutoff_Hz: must be > 0 Hz, got {cutoff_Hz!r}")
        t0 = time.perf_counter()
        need = {"inner": [f"bore_{n}" for n in layout.master_names] + ["seat_inner"], "outer": ["bolt_holes", "seat_outer"]}
        for bname, groups in need.items():
            if bname not in mesh.volumes:
                raise ConfigError(f"mesh: missing volume group {bname!r}; the mesh has {sorted(mesh.volumes)}")
            for gname in groups:
                if gname not in mesh.surfaces and gname not in mesh.node_sets:
                    raise ConfigError(f"mesh: missing group {gname!r} (on volume {bname!r})")
        bodies = {}
        tm = {}
        use_ckpt = checkpoint is not None and bool(content_hash) and not keep_basis
        resumed = []
        todo = []
        for bname in ("inner", "outer"):
            rb = _read_checkpoint(f"{checkpoint}.{bname}.npz", content_hash) if use_ckpt else None
            if rb is not None:
                bodies[bname] = rb
                resumed.append(bname)
                if progress:
                    progress("resumed", dict(body=bname))
            else:
                todo.append(bname)
        from concurrent.futures import ThreadPoolExecutor
        subs = {b: mesh.body(b)[0] for b in todo}
        # the second shell is assembled in a thread while the first is reduced: the assembly is
        # mostly single-threaded numpy (paper scale, both at once: 43.8 -> 29.8 s)
        pool = ThreadPoolExecutor(1, thread_name_prefix="assemble")
        try:
            ahead = {b: pool.submit(_assemble_timed, subs[b], b, material) for b in todo[1:]}
            for bname in todo:
                if progress:
                    progress("assemble", dict(body=bname, n_nodes=subs[bname].n_nodes))
                KM, t_assemble = ahead.pop(bname).result() if bname in ahead else _assemble_timed(subs[bname], bname, material)
                bodies[bname] = cls._reduce_shell(bname, subs.pop(bname), KM, t_assemble, layout, cutoff_Hz,
                                                  level1_factor, keep_basis, progress)
                if use_ckpt:
                    _write_checkpoint(f"{checkpoint}.{bname}.npz", content_hash, bodies[bname])
        finally:                      # an error or Ctrl-C does not wait for the other shell's assembly
            pool.shutdown(wait=False, cancel_futures=True)
        for bname, rb in bodies.items():      # a resumed shell reports its original timings
            tm.update({f"{bname}.{k}": v for k, v in rb.timings.items()})
        prov = dict(provenance or {})
        prov.update(dict(cutoff_Hz=cutoff_Hz, level1_cutoff_Hz=level1_factor * cutoff_Hz, material=vars(material) if hasattr(material, "__dict__") else dict(E=material.E, nu=material.nu, rho=material.rho),
                         n_nodes=int(mesh.n_nodes), order=mesh.order, timings=tm,
                         level1_modes=dict(inner=bodies["inner"].n_modes, outer=bodies["outer"].n_modes),
                         total_s=time.perf_counter() - t0))
        if resumed:
            prov["resumed_shells"] = resumed       # read from their checkpoints (timings: the original run)
        return cls(bodies["inner"], bodies["outer"], layout, prov, content_hash)

    @staticmethod
    def _reduce_shell(bname, sub, KM, t_assemble, layout, cutoff_Hz, level1_factor, keep_basis, progress):
        """Level-1 reduction of one shell from its assembled ``KM`` (a :class:`Matrices`)."""
        n_dof = KM[0].shape[0]
        seat_group, radius = ("seat_inner", layout.seat_radius_inner) if bname == "inner" else ("seat_outer", layout.seat_radius_outer)
        if seat_group not in sub.surfaces:
            raise ConfigError(f"mesh: missing group {seat_group!r} on volume {bname!r}")
        W = seat_functionals(sub.nodes, sub.surfaces[seat_group], layout.seats(), radius, layout.patch_radius, n_dof)
        if bname == "inner":
            masters = [Master(n, layout.master_xyz[i], sub.group_nodes(f"bore_{n}")) for i, n in enumerate(layout.master_names)]
            fixed = np.zeros(0, np.int64)
        else:
            masters = []
            if "bolt_holes" not in sub.surfaces and "bolt_holes" not in sub.node_sets:
                raise ConfigError("mesh: missing group 'bolt_holes' on volume 'outer' (the fixed feet)")
            fixed = sub.group_nodes("bolt_holes")
            fixed_dofs = (3 * np.asarray(fixed, np.int64)[:, None] + np.arange(3)).ravel()
            if W[:, fixed_dofs].nnz:
                raise ConfigError("mesh: the 'seat_outer' isolator patches touch the fixed 'bolt_holes' nodes "
                                  "(their force would bypass the foundation-force recovery)")
        # the modes between the superelement cutoff and the level-1 one are margin (basis vectors
        # for the coupled case): converged up to the superelement cutoff only
        rb = craig_bampton(KM, None, sub.nodes, masters, fixed, level1_factor * cutoff_Hz, W=W, attachment=True,
                           name=f"{bname} shell", keep_basis=keep_basis, f_converge=cutoff_Hz,
                           progress=(lambda ph, info, b=bname: progress(ph, dict(info, body=b))) if progress else None)
        rb.timings = {"assemble": t_assemble, **rb.timings}
        return rb

    def without_bases(self) -> "TwinLayerCase":
        """The same shells without the interior displacement bases (``keep_basis``)."""
        from dataclasses import replace

        strip = lambda rb: replace(rb, basis=None, interior=None, slave_maps=None)
        return TwinLayerCase(strip(self.inner), strip(self.outer), self.layout, self.provenance, self.content_hash,
                             self.zeta)

    # ------------------------------------------------------------------ persistence
    def save(self, path):
        import json
        from pathlib import Path

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {**self.inner.arrays("inner."), **self.outer.arrays("outer.")}
        arrays["layout"] = np.array(json.dumps(self.layout.to_dict()))
        arrays["provenance"] = np.array(json.dumps(self.provenance, default=float))
        arrays["content_hash"] = np.array(self.content_hash)
        from mbs.atomic import atomic_output
        with atomic_output(path, ".tmp.npz") as tmp:
            np.savez(tmp, **arrays)
        return path

    @classmethod
    def load(cls, path) -> "TwinLayerCase":
        import json

        with np.load(path, allow_pickle=False) as d:
            return cls(ReducedBody.from_arrays(d, "inner."), ReducedBody.from_arrays(d, "outer."),
                       Layout.from_dict(json.loads(str(d["layout"]))), json.loads(str(d["provenance"])),
                       str(d["content_hash"]))

    @classmethod
    def load_default(cls, **kw) -> "TwinLayerCase":
        from .case_file import default_shells

        return default_shells(**kw)

    def with_inner_mass(self, scale: float) -> "TwinLayerCase":
        """The same case with the inner shell's density scaled uniformly by ``scale`` (exact at the reduced
        level: the reduction basis of a shell does not depend on its density's scale, only the modal
        frequencies do, and M scales)."""
        import dataclasses as dc
        import hashlib
        if scale == 1.0:
            return self
        inner = dc.replace(self.inner, M=self.inner.M * scale,
                           inertia=None if self.inner.inertia is None else self.inner.inertia * scale,
                           foundation_M=None if self.inner.foundation_M is None else self.inner.foundation_M * scale,
                           mode_freqs_Hz=self.inner.mode_freqs_Hz / np.sqrt(scale))
        prov = dict(self.provenance, inner_shell_mass_scale=float(scale))
        h = hashlib.sha256(f"{self.content_hash}|inner_mass*{scale!r}".encode()).hexdigest()
        return TwinLayerCase(inner, self.outer, self.layout, prov, h, self.zeta)

    # ------------------------------------------------------------------ level 2
    def _select(self, rb: ReducedBody, seat_idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n0 = rb.n_master_dof + rb.n_modes
        att = (n0 + 3 * seat_idx[:, None] + np.arange(3)).ravel()
        cols = np.concatenate([np.arange(n0), att])
        rows = (3 * seat_idx[:, None] + np.arange(3)).ravel()
        return cols, rows

    def _damping_coefficients(self) -> tuple[float, float]:
        return rayleigh(self.zeta)

    def coupled_matrices(self, iso: Isolators):
        """Level-2 system (dense): M2, K2, C2 on [masters | inner modal+attach | outer modal+attach]."""
        idx = self.layout.isolator_seats(iso.n, iso.pattern)
        ci, ri = self._select(self.inner, idx)
        co, ro = self._select(self.outer, idx)
        Mi, Ki = self.inner.M[np.ix_(ci, ci)], self.inner.K[np.ix_(ci, ci)]
        Mo, Ko = self.outer.M[np.ix_(co, co)], self.outer.K[np.ix_(co, co)]
        B = np.hstack([self.inner.S[np.ix_(ri, ci)], -self.outer.S[np.ix_(ro, co)]])
        angles = self.layout.seat_angles(idx)
        Kl, Cl = iso.local_blocks(angles)
        M2 = sla.block_diag(Mi, Mo)
        K2s = sla.block_diag(Ki, Ko)
        Kiso = B.T @ Kl @ B
        alpha, beta = self._damping_coefficients()
        C2 = alpha * M2 + beta * K2s + B.T @ Cl @ B
        return M2, K2s + Kiso, C2

    def coupled_recovery(self, iso: Isolators) -> dict:
        """Recovery rows on the coordinates of :meth:`coupled_matrices`, each (3, n2):
        ``inertia`` (inertia resultant of the whole case, global X, Y, Z) and ``reaction_K``,
        ``reaction_M`` (force ON the foundation from the outer shell's support reactions);
        a missing entry is None (a cache written before they existed)."""
        idx = self.layout.isolator_seats(iso.n, iso.pattern)
        ci, _ = self._select(self.inner, idx)
        co, _ = self._select(self.outer, idx)
        out = dict(inertia=None, reaction_K=None, reaction_M=None)
        if self.inner.inertia is not None and self.outer.inertia is not None:
            out["inertia"] = np.hstack([self.inner.inertia[:, ci], self.outer.inertia[:, co]])
        if self.outer.foundation_K is not None:
            for k, A in (("reaction_K", self.outer.foundation_K), ("reaction_M", self.outer.foundation_M)):
                F = np.zeros((3, len(ci) + len(co)))
                F[:, len(ci):] = A[:, co]
                out[k] = F
        return out

    def _body_level2(self, which: str, seat_idx: np.ndarray) -> "_BodyLevel2":
        """Shell ``which`` restricted to the seats ``seat_idx`` on an M-orthonormal interior
        basis (cached per seat set; the seat-independent part, :class:`_BodyBasis`, once per shell)."""
        cache = self.__dict__.setdefault("_level2_cache", {})
        if which not in cache:
            cache[which] = _BodyBasis.make(getattr(self, which))
        key = (which, tuple(int(i) for i in seat_idx))
        if key not in cache:
            cache[key] = cache[which].select(np.asarray(seat_idx))
        return cache[key]

    def with_isolators(self, *args, **kw) -> CaseSuperelement:
        """Superelement of the case with ``n_isolators`` evenly spaced isolators per row
        (see :meth:`_with_isolators`).  Dense BLAS on one thread: on the shared 2-core
        machine two OpenBLAS threads made this 50x slower under load."""
        with _blas_controller().limit(limits=1, user_api="blas"):
            return self._with_isolators(*args, **kw)

    def _with_isolators(self, n_isolators: int = 18, k_radial_N_m=7.3e6, c_radial_Ns_m=6.6e5, k_tangential_N_m=None,
                       k_axial_N_m=None, c_tangential_Ns_m=None, c_axial_Ns_m=None,
                       cutoff_Hz: float | None = None, reduction: str = "craig-bampton", damper_modes: bool = True,
                       foundation: str = "force-summation", route: str = "fast",
                       seat_layout: str = "even") -> CaseSuperelement:
        """Superelement of the case with ``n_isolators`` evenly spaced isolators per row.

        Parameters
        ----------
        n_isolators : int, 3..18
        k_*_N_m : float or str, N/m;  c_*_Ns_m : float or str, N s/m (``None``: the radial value)
        cutoff_Hz : float, Hz, fixed-interface modes kept (default: the case's cutoff)
        reduction : "craig-bampton" or "guyan"
        damper_modes : bool
            Add the static responses of the clamped coupled case to the isolator dashpot force
            patterns (3 per isolator and row with c > 0) to the interior basis.  The paper's
            dashpots (6.6e5 N s/m, i.e. 2.2e9 N/m at 538 Hz against springs of 7.3e6 N/m) load the
            seats far harder than the springs, and the fixed-interface modes of the undamped case
            do not span that local deformation: without these modes the bore receptances of the
            test mesh were 28 % (200 Hz) to 45 % (538 Hz) off the unreduced FE model, with them
            < 0.01 % and 0.5 % (tests/test_reduced_case_reduce.py).
        foundation : "force-summation" or "reaction"
            Foundation-force recovery rows: the case's dynamic equilibrium
            (:func:`foundation_rows`, default, the more accurate) or the outer shell's level-1
            support-reaction rows carried through level 2 (``-(K_fa u_a + M_fa u_a'')``).
        route : "fast" or "reference"
            The plain dense route (:meth:`coupled_matrices` + :func:`final_reduction`, eagerly
            computed frequencies) is kept for the tests and the benchmark; the default fast
            route gives the same superelement to round-off.
        seat_layout : str
            Seat pattern of the isolators on each row (:data:`SEAT_PATTERNS`, default "even").
        """
        t0 = time.perf_counter()
        iso = Isolators.make(n_isolators, k_radial_N_m, c_radial_Ns_m, k_tangential_N_m, k_axial_N_m, c_tangential_Ns_m,
                             c_axial_Ns_m, seat_layout)
        seats = self.layout.isolator_seats(iso.n, iso.pattern)
        if reduction not in ("craig-bampton", "guyan"):
            raise ConfigError(f"reduction: must be 'craig-bampton' or 'guyan', got {reduction!r}")
        if route not in ("fast", "reference"):
            raise ConfigError(f"route: must be 'fast' or 'reference', got {route!r}")
        if foundation not in ("force-summation", "reaction"):
            raise ConfigError(f"foundation: must be 'force-summation' or 'reaction', got {foundation!r}")
        fc = self.provenance.get("cutoff_Hz", DEFAULT_CUTOFF_HZ) if cutoff_Hz is None else float(cutoff_Hz)
        l1 = self.provenance.get("level1_cutoff_Hz", LEVEL1_FACTOR * fc)
        if not (0 < fc <= l1):
            raise ConfigError(f"cutoff_Hz: must be in (0, {l1:.0f}] Hz (the level-1 shells keep modes to {l1:.0f} Hz), got {fc!r}")
        freqs = None
        nb = self.inner.n_master_dof
        try:
            if route == "fast":
                Mf, Kf, Cf, fr_fixed, rec = self._level2_fast(iso, fc, reduction, damper_modes)
            else:
                M2, K2, C2 = self.coupled_matrices(iso)
                extra = None
                if damper_modes:
                    ci, ri = self._select(self.inner, seats)
                    co, ro = self._select(self.outer, seats)
                    B = np.hstack([self.inner.S[np.ix_(ri, ci)], -self.outer.S[np.ix_(ro, co)]])
                    extra = B[:, nb:].T @ iso.local_blocks(self.layout.seat_angles(seats))[1]
                Mf, Kf, Cf, fr_fixed, T = final_reduction(M2, K2, C2, nb, fc, reduction, extra_loads=extra)
                rec = {k: None if v is None else v @ T for k, v in self.coupled_recovery(iso).items()}
                freqs = superelement_frequencies(Mf, Kf)
        except np.linalg.LinAlgError:
            raise ConfigError("case: singular stiffness after adding the isolators (a shell is not constrained)") from None
        alpha, beta = self._damping_coefficients()
        fK = fC = fM = None
        if foundation == "force-summation" and rec["inertia"] is not None:
            fK, fC, fM = foundation_rows(Kf, Cf, Mf, nb, rec["inertia"], alpha)
        elif foundation == "reaction" and rec["reaction_K"] is not None:
            fK, fM = rec["reaction_K"], rec["reaction_M"]
            fC = alpha * fM + beta * fK      # Rayleigh steel; the isolator dashpots do not touch the feet
        names = master_dof_names(self.layout.master_names) + [f"mode_{i + 1}" for i in range(len(fr_fixed))]
        prov = dict(self.provenance)
        prov.pop("timings", None)
        prov.update(dict(n_isolators=iso.n, isolator=vars(iso), seat_angles_rad=self.layout.seat_angles(seats),
                         reduction=reduction, cutoff_Hz=fc,
                         rayleigh_alpha_beta=(alpha, beta), steel_damping_ratio=self.zeta, damper_modes=bool(damper_modes),
                         foundation_recovery=foundation if fK is not None else None,
                         fixed_interface_modes_Hz=fr_fixed.tolist(), level2_s=time.perf_counter() - t0))
        import hashlib, json

        key = dict(iso=iso.key(), fc=fc, red=reduction, zeta=self.zeta, damper_modes=bool(damper_modes), foundation=foundation)
        h = hashlib.sha256((self.content_hash + json.dumps(key, sort_keys=True)).encode()).hexdigest()
        return CaseSuperelement(tuple(names), Mf, Kf, Cf, tuple(self.layout.master_names), np.asarray(self.layout.master_xyz),
                                freqs, h, prov, foundation_K=fK, foundation_C=fC, foundation_M=fM)

    def _level2_fast(self, iso: Isolators, cutoff_Hz: float, reduction: str, damper_modes: bool = True):
        """The level-2 Craig-Bampton stage on Ritz-diagonalised shells (see module docstring).

        Coordinates before the reduction: masters b (inner shell) | inner interior | outer
        interior, every shell interior on an M-orthonormal basis (M = I, structural K_s).  With
        the isolator seat rows ``B = [B_b | U]`` (r x .) and the local blocks Kl, Cl:
        K_ii = K_s + U^T Kl U, M_ii = I, K_ib = K_ib^shell + U^T Kl B_b.
        (Each shell's interior block is diagonal in its modes and dense only in the border of the
        used seats' attachment modes, see :class:`_BodyLevel2`.)
        The stage is the one of :func:`final_reduction` (constraint modes, fixed-interface
        modes below the cutoff, re-diagonalised second-order constraint and dashpot modes);
        the projections use the block structure instead of forming T^T A T.
        Returns Mf, Kf, Cf, fixed-interface frequencies [Hz] and the recovery rows
        (dict as :meth:`coupled_recovery`, on the superelement coordinates).
        """
        seats = self.layout.isolator_seats(iso.n, iso.pattern)
        bi, bo = self._body_level2("inner", seats), self._body_level2("outer", seats)
        nb = bi.n_master
        ni, no = bi.n, bo.n
        N = ni + no
        Kl, Cl = iso.local_blocks(self.layout.seat_angles(seats))
        alpha, beta = self._damping_coefficients()
        U = np.hstack([bi.S_int, -bo.S_int])            # (r, N)
        Ub = bi.S_b                                      # (r, nb); the outer shell has no masters
        KlU = Kl @ U
        Kii = U.T @ KlU
        bi.add_K(Kii, 0)
        bo.add_K(Kii, ni)

        def ks(X):                                       # structural interior stiffness times X
            return np.vstack([bi.K_times(X[:ni]), bo.K_times(X[ni:])])
        Ks_ib = np.zeros((N, nb))                        # structural (shell) coupling interior-masters
        Ks_ib[:ni] = bi.K_bi.T
        Kib = Ks_ib + KlU.T @ Ub
        Mib = np.zeros((N, nb))
        Mib[:ni] = bi.M_bi.T
        cf = sla.cho_factor(Kii, lower=False, check_finite=False)
        Psi = -sla.cho_solve(cf, Kib, check_finite=False)
        if reduction == "guyan" or cutoff_Hz <= 0:
            Z, w2z = np.zeros((N, 0)), np.zeros(0)
        else:
            lam_c = (2 * math.pi * cutoff_Hz) ** 2
            w2, Phi = np.linalg.eigh(Kii)                # standard problem: M_ii = I
            keep = w2 <= lam_c
            w2, Phi = w2[keep], Phi[:, keep]
            # second-order constraint modes K_ii^-1 (M_ii Psi + M_ib) and dashpot modes K_ii^-1 U^T Cl,
            # minus their modal part, orthonormal to the modes, Ritz-diagonalised among themselves
            F = Psi + Mib
            if damper_modes:
                F = np.hstack([F, U.T @ Cl])
            Y = residual_static(sla.cho_solve(cf, F, check_finite=False), F, Phi, w2)
            Y -= Phi @ (Phi.T @ Y)
            Y /= np.linalg.norm(Y, axis=0, keepdims=True) + 1e-300
            # drop numerically dependent directions (relative to the unit-norm modes, as in final_reduction)
            d, Ug = np.linalg.eigh(Y.T @ Y)
            ok = d > 1e-9 * max(d.max(initial=0.0), 1.0)
            Yo = Y @ (Ug[:, ok] / np.sqrt(d[ok]))
            mu, Q = np.linalg.eigh(Yo.T @ (Kii @ Yo))
            Z = np.hstack([Phi, Yo @ Q])
            w2z = np.concatenate([w2, mu])
            order = np.argsort(w2z, kind="stable")
            Z, w2z = Z[:, order], w2z[order]
        fr = np.sqrt(np.abs(w2z)) / (2 * math.pi)
        nz = Z.shape[1]
        # T = [[I, 0], [Psi, Z]];  structural part first, then the isolators through B T
        lamPsi, lamZ = ks(Psi), ks(Z)
        Ks = np.zeros((nb + nz, nb + nz))
        Ks[:nb, :nb] = bi.K_bb + Ks_ib.T @ Psi + Psi.T @ Ks_ib + Psi.T @ lamPsi
        Ks[:nb, nb:] = Ks_ib.T @ Z + Psi.T @ lamZ
        Ks[nb:, nb:] = Z.T @ lamZ
        Ks[nb:, :nb] = Ks[:nb, nb:].T
        Mf = np.zeros_like(Ks)
        Mf[:nb, :nb] = bi.M_bb + Mib.T @ Psi + Psi.T @ Mib + Psi.T @ Psi
        Mf[:nb, nb:] = Mib.T @ Z + Psi.T @ Z
        Mf[nb:, nb:] = Z.T @ Z
        Mf[nb:, :nb] = Mf[:nb, nb:].T
        BT = np.hstack([Ub + U @ Psi, U @ Z])            # seat rows on the superelement coordinates
        sym = lambda A: 0.5 * (A + A.T)
        Ks, Mf = sym(Ks), sym(Mf)
        Kf = Ks + sym(BT.T @ Kl @ BT)
        Cf = alpha * Mf + beta * Ks + sym(BT.T @ Cl @ BT)
        on_se = lambda A_b, A_int: np.hstack([A_b + A_int @ Psi, A_int @ Z])
        rec = dict(inertia=None, reaction_K=None, reaction_M=None)
        if bi.I_int is not None and bo.I_int is not None:
            rec["inertia"] = on_se(bi.I_b, np.hstack([bi.I_int, bo.I_int]))
        if bo.F_K is not None:
            z = np.zeros((3, ni))
            rec["reaction_K"] = on_se(np.zeros((3, nb)), np.hstack([z, bo.F_K]))
            rec["reaction_M"] = on_se(np.zeros((3, nb)), np.hstack([z, bo.F_M]))
        return Mf, Kf, Cf, fr, rec


@dataclass
class _BodyBasis:
    """Count-independent part of a shell's level-2 basis (computed once per shell).

    The shell's reduced coordinates are [masters b | modal block m (fixed-interface and
    second-order constraint modes) | attachment modes a of all candidate seats].  The modal block
    is Ritz-diagonalised (K = diag(lam_m), M = I, coordinates Xm); every attachment vector is made
    M-orthogonal to it, ``g' = e_a - Xm P`` with ``P = Xm^T M_ma``.  Rows (bilinear-form rows of
    the masters, seat rows, recovery rows) are kept on [m | a'] coordinates.
    """

    n_master: int
    lam_m: np.ndarray        # (nm,)
    K_aa: np.ndarray         # (na, na) on the orthogonalised attachments
    M_aa: np.ndarray
    K_ma: np.ndarray         # (nm, na) modal-attachment coupling (M_ma = 0 by construction)
    K_bb: np.ndarray
    M_bb: np.ndarray
    rows: dict               # name -> (R_m (k, nm), R_a (k, na)); K_b, M_b, S, F_K, F_M, I
    S_b: np.ndarray          # (3 n_candidates, nb) seat rows, master part
    I_b: np.ndarray | None   # (3, nb) inertia rows, master part

    @classmethod
    def make(cls, rb: ReducedBody) -> "_BodyBasis":
        nb, nm, na = rb.n_master_dof, rb.n_modes, rb.n_attach
        b, m, a = np.arange(nb), np.arange(nb, nb + nm), np.arange(nb + nm, nb + nm + na)
        lam_m, Xm = sla.eigh(rb.K[np.ix_(m, m)], rb.M[np.ix_(m, m)], driver="gvd")
        P = Xm.T @ rb.M[np.ix_(m, a)]
        KamX = rb.K[np.ix_(a, m)] @ Xm
        K_aa = rb.K[np.ix_(a, a)] - KamX @ P - P.T @ KamX.T + P.T @ (lam_m[:, None] * P)
        M_aa = rb.M[np.ix_(a, a)] - P.T @ P
        K_ma = KamX.T - lam_m[:, None] * P
        rows = {}
        src = dict(K_b=rb.K[b], M_b=rb.M[b], S=rb.S, F_K=rb.foundation_K, F_M=rb.foundation_M, I=rb.inertia)
        for k, R in src.items():
            if R is None:
                continue
            Rm = R[:, m] @ Xm
            rows[k] = (Rm, R[:, a] - Rm @ P)
        if nb and rb.foundation_K is not None:  # master columns of the reaction rows are not carried
            raise NotImplementedError("support-reaction rows of a shell with both masters and fixed feet")
        return cls(nb, lam_m, 0.5 * (K_aa + K_aa.T), 0.5 * (M_aa + M_aa.T), K_ma, rb.K[np.ix_(b, b)],
                   rb.M[np.ix_(b, b)], rows, rb.S[:, b], None if rb.inertia is None else rb.inertia[:, b])

    def select(self, seat_idx: np.ndarray) -> "_BodyLevel2":
        """The shell with the attachment modes of the seats ``seat_idx`` only, their block made
        orthonormal (Cholesky of its Gram matrix): the same subspace as the plain selection."""
        sel = (3 * np.asarray(seat_idx)[:, None] + np.arange(3)).ravel()
        L = np.linalg.cholesky(self.M_aa[np.ix_(sel, sel)])
        tr = lambda A: sla.solve_triangular(L, A.T, lower=True, check_finite=False).T   # A L^-T
        K_mg = tr(self.K_ma[:, sel])
        K_gg = tr(tr(self.K_aa[np.ix_(sel, sel)]).T)
        on = {k: np.hstack([Rm, tr(Ra[:, sel])]) for k, (Rm, Ra) in self.rows.items()}
        return _BodyLevel2(self.n_master, self.lam_m, K_mg, 0.5 * (K_gg + K_gg.T), self.K_bb, self.M_bb,
                           on["K_b"], on["M_b"], self.S_b[sel], on["S"][sel], on.get("F_K"), on.get("F_M"),
                           self.I_b if "I" in on else None, on.get("I"))


@dataclass
class _BodyLevel2:
    """One shell on [its masters | its interior (modes + used seats' attachment modes)] with an
    M-orthonormal interior basis: M_ii = I, K_ii = [[diag(lam_m), K_mg], [K_mg^T, K_gg]]
    (modal block diagonal, a dense border of 3 per used seat) -- the same subspace as the plain
    selection of :meth:`TwinLayerCase.coupled_matrices`, so nothing is approximated."""

    n_master: int
    lam_m: np.ndarray        # (nm,) modal-block eigenvalues [1/s^2]
    K_mg: np.ndarray         # (nm, g)
    K_gg: np.ndarray         # (g, g)
    K_bb: np.ndarray         # (nb, nb)
    M_bb: np.ndarray
    K_bi: np.ndarray         # (nb, ni) master-interior coupling
    M_bi: np.ndarray
    S_b: np.ndarray          # (r, nb) seat rows of the used seats, master part
    S_int: np.ndarray        # (r, ni) interior part
    F_K: np.ndarray | None   # (3, ni) support-reaction rows on the interior (bodies with fixed DOFs)
    F_M: np.ndarray | None
    I_b: np.ndarray | None   # (3, nb) inertia-resultant rows, master part
    I_int: np.ndarray | None  # (3, ni) interior part

    @property
    def n(self) -> int:
        return len(self.lam_m) + self.K_gg.shape[0]

    def add_K(self, A: np.ndarray, off: int) -> None:
        """A[off:off+n, off:off+n] += the interior structural stiffness."""
        nm = len(self.lam_m)
        m, g = slice(off, off + nm), slice(off + nm, off + self.n)
        A[m, m][np.diag_indices(nm)] += self.lam_m
        A[m, g] += self.K_mg
        A[g, m] += self.K_mg.T
        A[g, g] += self.K_gg

    def K_times(self, X: np.ndarray) -> np.ndarray:
        nm = len(self.lam_m)
        Xm, Xg = X[:nm], X[nm:]
        return np.vstack([self.lam_m[:, None] * Xm + self.K_mg @ Xg, self.K_mg.T @ Xm + self.K_gg @ Xg])


# ====================================================================== direct reduction (validation)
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
        from .solvers import SPDSolver, lowest_modes, pardiso_threads

        with pardiso_threads():
            sol = SPDSolver(Kf_full, name="full FE")
            full, _ = lowest_modes(Kf_full, Mf_full, sol, float(full_modes))
            sol.free()
    return se, full
