"""Isolator seats and patterns: where the masters and the candidate seats of the twin-layer case are
(:class:`Layout`) and the validated isolator set (:class:`Isolators`).

The candidate seats are the union over N = 3..18 of the evenly spaced positions
``phase + 2 pi k / N`` on each isolator row (102 angles per row), so every allowed isolator count
is available; ``Layout.counts`` (the ``isolator_counts`` option) restricts them to the counts a
study needs -- e.g. 36 seats for 3, 6, ..., 18.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import lru_cache

import numpy as np

from gearbox_base.frames import rotation_hv
from gearbox_base.units import ConfigError, to_si

from .interfaces import surface_node_weights

#: the paper's isolators: 18 per row, radial stiffness [N/m] and damping [N*s/m] (tangential and
#: axial equal to the radial values unless given)
DEFAULT_N_ISOLATORS = 18
DEFAULT_K_RADIAL_N_M = 7.3e6
DEFAULT_C_RADIAL_NS_M = 6.6e5
N_MIN, N_MAX = 3, 18
ALL_COUNTS = tuple(range(N_MIN, N_MAX + 1))   # isolator counts whose seats the shells carry by default
#: seat patterns of N isolators per row: "even" -- evenly spaced from the layout's phase (the paper's);
#: "bottom" -- the N seats of the finest even pattern the shells carry (that of the largest count,
#: 20 deg pitch for 18) nearest to the bottom of the case (-Y), ties towards +Z: a cradle, the same
#: as "even" at the largest count
SEAT_PATTERNS = ("even", "bottom")
MASTER_ORDER = ("in", "out", "m1", "m2", "m3", "m4", "m5")     # the paper's gearbox (five encased planets)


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
        names, xyz = [], []
        pins = sorted((int(g[6:]) for g in mesh.surfaces if re.fullmatch(r"bore_m\d+", g)))
        gaps = sorted(set(range(1, (pins or [0])[-1] + 1)) - set(pins))
        order = ("in", "out") + tuple(f"m{j}" for j in (pins + gaps if gaps else pins or [1]))
        for k in order:
            if f"bore_{k}" not in mesh.surfaces:
                raise ConfigError(f"mesh: missing bore group 'bore_{k}' (need bore_in, bore_out and one bore_m<j> "
                                  "per encased planet)")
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
    """``n`` isolators per row: stiffness [N/m] and damping [N s/m] in the radial, tangential and
    axial directions of each seat, on the seat ``pattern`` (build with :meth:`make`)."""

    n: int
    k_radial: float
    c_radial: float
    k_tangential: float
    k_axial: float
    c_tangential: float
    c_axial: float
    pattern: str = "even"

    @classmethod
    def make(cls, n, k_radial=DEFAULT_K_RADIAL_N_M, c_radial=DEFAULT_C_RADIAL_NS_M, k_tangential=None, k_axial=None,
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
        R = rotation_hv(th)                     # columns: radial, tangential in (H, V) = (Z, Y)
        er = np.stack([z, R[:, 1, 0], R[:, 0, 0]], 1)
        et = np.stack([z, R[:, 1, 1], R[:, 0, 1]], 1)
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
