"""Two-level substructuring of the twin-layer case: :class:`TwinLayerCase`.

Level 1 (once per mesh, :mod:`.level1`): the inner shell (masters = 7 bores, RBE2) and the
outer shell (bolt holes fixed) are Craig-Bampton reduced separately, each with residual
attachment modes on every *candidate* isolator seat (:mod:`.seats`).

Level 2 (per isolator count and stiffness, :mod:`.level2`): the isolator springs/dampers
between the seat functionals of the two shells, and a second Craig-Bampton stage onto the bore
masters plus the coupled case's fixed-interface modes below the cutoff, the second-order
constraint modes and the *dashpot modes*.

Dashpot modes: the paper's isolator dampers (6.6e5 N s/m: c w = 2.2e9 N/m at 538 Hz, 300x
the spring) load the seats much harder than the springs, and the fixed-interface modes of
the undamped coupled case do not span the local deformation under those forces.  The static
responses to the dashpot force patterns (3 per isolator with c > 0, minus their modal part)
join the interior basis: bore receptances of the test mesh went from 28 % (200 Hz) and 45 %
(538 Hz) off the unreduced FE model to 0.007 % and 0.5 %.

Foundation force: ``F = foundation_K q + foundation_C q' + foundation_M q''`` on the
superelement DOFs is the force of the case ON the foundation (minus the support reaction on
the feet), by force summation over the whole case (:func:`~.level2.foundation_rows`: applied
master forces minus the inertia resultant) -- or, with ``foundation="reaction"``, from the outer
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

import dataclasses
import hashlib
import json
import time
from functools import lru_cache
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from threadpoolctl import ThreadpoolController

from gearbox_base.atomic import atomic_output
from gearbox_base.units import ConfigError

from . import fe
from .level1 import DEFAULT_CUTOFF_HZ, LEVEL1_FACTOR, reduce_shells
from .level2 import BodyBasis, BodyLevel2, foundation_rows, level2_fast, master_dof_names, rayleigh
from .reduction import ReducedBody
from .seats import DEFAULT_C_RADIAL_NS_M, DEFAULT_K_RADIAL_N_M, DEFAULT_N_ISOLATORS, Isolators, Layout
from .superelement import CaseSuperelement

REDUCTIONS = ("craig-bampton", "guyan")
FOUNDATION_RECOVERIES = ("force-summation", "reaction")


@lru_cache(maxsize=None)
def _blas_controller():
    """One threadpoolctl controller (scanning the loaded libraries on every ``threadpool_limits``
    call would cost a noticeable part of a level-2 reduction)."""
    return ThreadpoolController()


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
        """Reduce both shells (level 1, :func:`~.level1.reduce_shells`: cutoff [Hz], checkpoints)."""
        bodies, prov = reduce_shells(mesh, layout, cutoff_Hz, level1_factor, material, progress, provenance,
                                     content_hash, keep_basis, checkpoint)
        return cls(bodies["inner"], bodies["outer"], layout, prov, content_hash)

    def without_bases(self) -> "TwinLayerCase":
        """The same shells without the interior displacement bases (``keep_basis``)."""
        strip = lambda rb: dataclasses.replace(rb, basis=None, interior=None, slave_maps=None)
        return TwinLayerCase(strip(self.inner), strip(self.outer), self.layout, self.provenance, self.content_hash,
                             self.zeta)

    # ------------------------------------------------------------------ persistence
    def save(self, path):
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {**self.inner.arrays("inner."), **self.outer.arrays("outer.")}
        arrays["layout"] = np.array(json.dumps(self.layout.to_dict()))
        arrays["provenance"] = np.array(json.dumps(self.provenance, default=float))
        arrays["content_hash"] = np.array(self.content_hash)
        with atomic_output(path, ".tmp.npz") as tmp:
            np.savez(tmp, **arrays)
        return path

    @classmethod
    def load(cls, path) -> "TwinLayerCase":
        with np.load(path, allow_pickle=False) as d:
            return cls(ReducedBody.from_arrays(d, "inner."), ReducedBody.from_arrays(d, "outer."),
                       Layout.from_dict(json.loads(str(d["layout"]))), json.loads(str(d["provenance"])),
                       str(d["content_hash"]))

    def with_inner_mass(self, scale: float) -> "TwinLayerCase":
        """The same case with the inner shell's density scaled uniformly by ``scale`` (exact at the reduced
        level: the reduction basis of a shell does not depend on its density's scale, only the modal
        frequencies do, and M scales)."""
        if scale == 1.0:
            return self
        inner = dataclasses.replace(self.inner, M=self.inner.M * scale,
                                    inertia=None if self.inner.inertia is None else self.inner.inertia * scale,
                                    foundation_M=None if self.inner.foundation_M is None else self.inner.foundation_M * scale,
                                    mass_kg=None if self.inner.mass_kg is None else self.inner.mass_kg * scale,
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

    def _body_level2(self, which: str, seat_idx: np.ndarray) -> "BodyLevel2":
        """Shell ``which`` restricted to the seats ``seat_idx`` on an M-orthonormal interior
        basis (cached per seat set; the seat-independent part, :class:`BodyBasis`, once per shell)."""
        cache = self.__dict__.setdefault("_level2_cache", {})
        if which not in cache:
            cache[which] = BodyBasis.make(getattr(self, which))
        key = (which, tuple(int(i) for i in seat_idx))
        if key not in cache:
            cache[key] = cache[which].select(np.asarray(seat_idx))
        return cache[key]

    def with_isolators(self, n_isolators: int = DEFAULT_N_ISOLATORS, k_radial_N_m=DEFAULT_K_RADIAL_N_M,
                       c_radial_Ns_m=DEFAULT_C_RADIAL_NS_M, k_tangential_N_m=None, k_axial_N_m=None,
                       c_tangential_Ns_m=None, c_axial_Ns_m=None, cutoff_Hz: float | None = None,
                       reduction: str = "craig-bampton", damper_modes: bool = True,
                       foundation: str = "force-summation", seat_layout: str = "even") -> CaseSuperelement:
        """Superelement of the case with ``n_isolators`` isolators per row.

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
            (:func:`~.level2.foundation_rows`, default, the more accurate) or the outer shell's level-1
            support-reaction rows carried through level 2 (``-(K_fa u_a + M_fa u_a'')``).
        seat_layout : str
            Seat pattern of the isolators on each row (:data:`~.seats.SEAT_PATTERNS`, default "even").

        Dense BLAS runs on one thread: on the shared 2-core machine two OpenBLAS threads made this
        many times slower under load.
        """
        with _blas_controller().limit(limits=1, user_api="blas"):
            t0 = time.perf_counter()
            iso, fc = self._level2_options(n_isolators, k_radial_N_m, c_radial_Ns_m, k_tangential_N_m, k_axial_N_m,
                                           c_tangential_Ns_m, c_axial_Ns_m, cutoff_Hz, reduction, foundation, seat_layout)
            try:
                level2 = self._level2_fast(iso, fc, reduction, damper_modes)
            except np.linalg.LinAlgError:
                raise ConfigError("case: singular stiffness after adding the isolators (a shell is not constrained)") from None
            return self._superelement(iso, fc, reduction, damper_modes, foundation, level2, None, t0)

    def _level2_options(self, n_isolators, k_radial_N_m, c_radial_Ns_m, k_tangential_N_m, k_axial_N_m,
                        c_tangential_Ns_m, c_axial_Ns_m, cutoff_Hz, reduction, foundation, seat_layout):
        """The validated isolator set and cutoff [Hz] of :meth:`with_isolators`."""
        iso = Isolators.make(n_isolators, k_radial_N_m, c_radial_Ns_m, k_tangential_N_m, k_axial_N_m, c_tangential_Ns_m,
                             c_axial_Ns_m, seat_layout)
        self.layout.isolator_seats(iso.n, iso.pattern)      # the shells carry these seats
        if reduction not in REDUCTIONS:
            raise ConfigError(f"reduction: must be 'craig-bampton' or 'guyan', got {reduction!r}")
        if foundation not in FOUNDATION_RECOVERIES:
            raise ConfigError(f"foundation: must be 'force-summation' or 'reaction', got {foundation!r}")
        fc = self.provenance.get("cutoff_Hz", DEFAULT_CUTOFF_HZ) if cutoff_Hz is None else float(cutoff_Hz)
        l1 = self.provenance.get("level1_cutoff_Hz", LEVEL1_FACTOR * fc)
        if not (0 < fc <= l1):
            raise ConfigError(f"cutoff_Hz: must be in (0, {l1:.0f}] Hz (the level-1 shells keep modes to {l1:.0f} Hz), got {fc!r}")
        return iso, fc

    def _level2_fast(self, iso: Isolators, cutoff_Hz: float, reduction: str, damper_modes: bool = True):
        """:func:`~.level2.level2_fast` on this case's shells: Mf, Kf, Cf, fixed-interface frequencies
        [Hz] and the recovery rows."""
        seats = self.layout.isolator_seats(iso.n, iso.pattern)
        Kl, Cl = iso.local_blocks(self.layout.seat_angles(seats))
        alpha, beta = self._damping_coefficients()
        return level2_fast(self._body_level2("inner", seats), self._body_level2("outer", seats), Kl, Cl, alpha, beta,
                           cutoff_Hz, reduction, damper_modes)

    def _superelement(self, iso: Isolators, fc: float, reduction: str, damper_modes: bool, foundation: str, level2,
                      freqs, t0: float) -> CaseSuperelement:
        """The superelement of the level-2 matrices ``level2`` = (Mf, Kf, Cf, fixed-interface
        frequencies [Hz], recovery rows): foundation rows, DOF names, provenance and content hash.
        ``freqs`` [Hz]: its natural frequencies if known (else computed lazily)."""
        Mf, Kf, Cf, fr_fixed, rec = level2
        nb = self.inner.n_master_dof
        seats = self.layout.isolator_seats(iso.n, iso.pattern)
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
        key = dict(iso=iso.key(), fc=fc, red=reduction, zeta=self.zeta, damper_modes=bool(damper_modes), foundation=foundation)
        h = hashlib.sha256((self.content_hash + json.dumps(key, sort_keys=True)).encode()).hexdigest()
        masses = (self.inner.mass_kg, self.outer.mass_kg)
        if None not in masses:
            prov["shell_masses_kg"] = {"inner": float(masses[0]), "outer": float(masses[1])}
        return CaseSuperelement(tuple(names), Mf, Kf, Cf, tuple(self.layout.master_names), np.asarray(self.layout.master_xyz),
                                freqs, h, prov, foundation_K=fK, foundation_C=fC, foundation_M=fM,
                                inertia=rec["inertia"], mass_kg=None if None in masses else float(sum(masses)))
