"""The reduced gearbox case as the gear-train model sees it.

A :class:`CaseSuperelement` is a linear structure on named DOFs: the bearing-bore
master DOFs (6 per master: translations ``X, Y, Z`` and rotations ``RX, RY, RZ``
in the global frame; X axial, Y vertical, Z horizontal) followed by modal DOFs
(``mode_1`` ...).  It knows nothing about gears: ``mbs`` attaches bearings to the
``<master>.Y`` / ``<master>.Z`` DOFs by name.

Master names used by ``mbs``: ``in``, ``out`` (carrier journal bearings at the
input and output end) and ``m1`` ... ``m5`` (encased planet pins on the inner
shell).  Units: M in kg (kg·m² for rotations), K in N/m, C in N·s/m.

File format (``.npz``, written atomically): arrays ``dof_names`` (str), ``M``,
``K``, ``C`` (dense, n×n), ``master_names`` (str), ``master_xyz`` (m, k×3),
``frequencies_Hz`` (fixed-feet natural frequencies of the reduced model),
``content_hash`` (str) and ``provenance`` (JSON str), and, when the case has them, the
foundation-force recovery rows ``foundation_K``, ``foundation_C``, ``foundation_M`` (3×n) and the
case's own weight: ``inertia`` (3×n) and ``mass_kg``.

Foundation force: the total force the case exerts ON the foundation through its fixed feet
(bolt holes), global X, Y, Z [N]::

    F_foundation = foundation_K q + foundation_C q̇ + foundation_M q̈

It is minus the support reaction on the case, ``-(K_fa u_a + C_fa u̇_a + M_fa ü_a)`` summed
over the fixed DOFs f.  A static load f on the case therefore gives ``F_foundation = f``
(e.g. a weight W along −Y on the gears gives F_foundation,Y = −W).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gearbox_base.atomic import atomic_output
from gearbox_base.units import ConfigError

from .npz import check_definite, check_matrix, read_npz


class _LazyFrequencies:
    """Data descriptor behind ``CaseSuperelement.frequencies_Hz``: the fixed-feet natural
    frequencies [Hz] are computed from (K, M) on first access unless given (a dense generalised
    eigen solve that most users of a superelement never need)."""

    def __set_name__(self, owner, name):
        self.attr = "_" + name

    def __get__(self, obj, objtype=None):
        if obj is None:
            return None  # the dataclass default: "not given"
        v = obj.__dict__.get(self.attr)
        if v is None:
            import scipy.linalg as sla   # deferred on purpose: gearbox loads this module before its --threads limit

            try:
                w2 = sla.eigh(obj.K, obj.M, eigvals_only=True, driver="gv")
            except np.linalg.LinAlgError:
                raise ValueError("CaseSuperelement.frequencies_Hz: M is not positive definite") from None
            v = np.sqrt(np.abs(w2)) / (2 * np.pi)
            obj.__dict__[self.attr] = v
        return v

    def __set__(self, obj, value):
        obj.__dict__[self.attr] = None if value is None else np.asarray(value, float)


@dataclass(frozen=True)
class CaseSuperelement:
    """Reduced case matrices on named DOFs (SI units)."""

    dof_names: tuple[str, ...]
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    master_names: tuple[str, ...] = ()
    master_xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    frequencies_Hz: np.ndarray | None = _LazyFrequencies()   # None -> computed from (K, M) when first read
    content_hash: str = ""
    provenance: dict = field(default_factory=dict)
    # Foundation-force recovery: total force of the case ON the foundation (feet) in global X, Y, Z [N],
    # F = foundation_K·q + foundation_C·q̇ + foundation_M·q̈ on this superelement's DOFs (3 × n_dof);
    # = minus the support reaction on the case (see the module docstring).
    foundation_K: np.ndarray | None = None
    foundation_C: np.ndarray | None = None
    foundation_M: np.ndarray | None = None
    # The case's own weight: ``inertia`` (3 × n_dof) are the resultants of its inertia forces per unit
    # acceleration of each coordinate (Σ over the FE nodes of (M V)_d, global X, Y, Z), so its weight on
    # its coordinates is −g·inertia[Y]; ``mass_kg`` is the shells' total mass, feet included [kg].
    inertia: np.ndarray | None = None
    mass_kg: float | None = None

    def __post_init__(self):
        n = len(self.dof_names)
        for name in ("M", "K", "C"):
            a = getattr(self, name)
            if a.shape != (n, n):
                raise ValueError(f"CaseSuperelement.{name}: shape {a.shape} does not match {n} DOF names")
        if len(set(self.dof_names)) != n:
            raise ValueError("CaseSuperelement.dof_names: names must be unique")
        given = [k for k in ("foundation_K", "foundation_C", "foundation_M") if getattr(self, k) is not None]
        if given and len(given) != 3:
            raise ValueError("CaseSuperelement: foundation_K, foundation_C and foundation_M go together")
        for name in given + (["inertia"] if self.inertia is not None else []):
            if np.shape(getattr(self, name)) != (3, n):
                raise ValueError(f"CaseSuperelement.{name}: shape {np.shape(getattr(self, name))} is not (3, {n})")
        if (self.inertia is None) != (self.mass_kg is None):
            raise ValueError("CaseSuperelement: inertia and mass_kg go together (the case's weight)")
        if self.mass_kg is not None and not (np.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ValueError(f"CaseSuperelement.mass_kg: {self.mass_kg} is not a positive mass")

    @property
    def has_weight(self) -> bool:
        """Whether the file carries the case's own weight (``inertia`` and ``mass_kg``)."""
        return self.inertia is not None

    def gravity_load(self, g: float) -> np.ndarray:
        """(n_dof,) the case's weight on its coordinates under gravity ``g`` [m/s²] along −Y [N]."""
        return -g * self.inertia[1] if self.has_weight else np.zeros(self.n_dof)

    def foundation_weight_offset(self, g: float) -> np.ndarray:
        """(3,) what the foundation recovery rows miss of the case's own weight [N], global X, Y, Z.

        The recovery is linear in the coordinates and exact for loads at the masters; the weight is
        distributed (and part of it sits on the feet themselves): the foundation carries all of it,
        −g·mass_kg along Y, of which the rows recover ``foundation_K·K⁻¹·gravity_load``."""
        if not self.has_weight or self.foundation_K is None or g == 0:
            return np.zeros(3)
        q = np.linalg.solve(self.K, self.gravity_load(g))
        return np.array([0.0, -g * self.mass_kg, 0.0]) - self.foundation_K @ q

    @property
    def n_dof(self) -> int:
        return len(self.dof_names)

    def index(self, name: str) -> int:
        """Position of DOF ``name`` (e.g. ``"m1.Z"``)."""
        try:
            return self.dof_names.index(name)
        except ValueError:
            raise KeyError(f"case superelement has no DOF {name!r}; it has masters {self.master_names}") from None

    def save(self, path: str | os.PathLike) -> Path:
        """Write atomically to ``path`` (``.npz``); never leaves a partial file."""
        path = Path(path)
        with atomic_output(path, ".tmp.npz") as tmp:
            np.savez_compressed(
                tmp,
                dof_names=np.array(self.dof_names),
                M=self.M, K=self.K, C=self.C,
                master_names=np.array(self.master_names),
                master_xyz=np.asarray(self.master_xyz, float),
                frequencies_Hz=np.asarray(self.frequencies_Hz, float),
                content_hash=np.array(self.content_hash),
                provenance=np.array(json.dumps(self.provenance)),
                **{k: getattr(self, k) for k in ("foundation_K", "foundation_C", "foundation_M", "inertia")
                   if getattr(self, k) is not None},
                **({"mass_kg": np.asarray(self.mass_kg)} if self.mass_kg is not None else {}),
            )
        return path

    @classmethod
    def load(cls, path: str | os.PathLike, field: str = "case file") -> "CaseSuperelement":
        """Read a file written by :meth:`save`; any defect is a one-line ConfigError naming ``field``."""
        what = "a reduced-case file written by gearbox reduce"
        name = Path(path).name
        d = read_npz(path, field, ("dof_names", "M", "K", "C"), what,
                     check_headers=lambda h: _check_headers(h, field, name, what))
        if d["dof_names"].ndim != 1 or d["dof_names"].dtype.kind != "U" or not len(d["dof_names"]):
            raise ConfigError(f"{field}: {name} array 'dof_names' is not a list of DOF names; give {what}")
        n = len(d["dof_names"])
        mats = {k: check_matrix(d[k], k, (n, n), field, name) for k in ("M", "K", "C")}
        for k in ("M", "K", "C"):      # the stiffness of a free case has rigid-body zeros; its mass has none
            check_definite(mats[k], k, field, name, strict=k == "M")
        masters = tuple(str(s) for s in d.get("master_names", np.array([], str)))
        xyz = d.get("master_xyz", np.zeros((len(masters), 3)))
        if len(masters):
            xyz = check_matrix(xyz, "master_xyz", (len(masters), 3), field, name)
        found = {k: check_matrix(d[k], k, (3, n), field, name)
                 for k in ("foundation_K", "foundation_C", "foundation_M", "inertia") if k in d}
        if "mass_kg" in d:
            found["mass_kg"] = float(np.asarray(d["mass_kg"]))
        freqs = d.get("frequencies_Hz")
        try:
            prov = json.loads(str(d["provenance"])) if "provenance" in d else {}
            return cls(dof_names=tuple(str(s) for s in d["dof_names"]), **mats, master_names=masters,
                       master_xyz=np.asarray(xyz, float), frequencies_Hz=freqs,
                       content_hash=str(d.get("content_hash", "")), provenance=prov, **found)
        except (ValueError, TypeError) as e:     # json, unequal DOF names, incomplete foundation rows
            raise ConfigError(f"{field}: {name}: {str(e).splitlines()[0]}") from None


#: arrays of a case file besides the matrices, and their shapes for n DOFs and m masters
_SHAPES = {"dof_names": lambda n, m: (n,), "M": lambda n, m: (n, n), "K": lambda n, m: (n, n), "C": lambda n, m: (n, n),
           "master_names": lambda n, m: (m,), "master_xyz": lambda n, m: (m, 3),
           "foundation_K": lambda n, m: (3, n), "foundation_C": lambda n, m: (3, n), "foundation_M": lambda n, m: (3, n)}


def _check_headers(heads: dict, field: str, name: str, what: str) -> None:
    """The shapes of a case file's arrays, from their headers, before any is loaded: each as its DOF names
    say, and all of them within the memory a run may take."""
    from gearbox_base.env import memory_limit_bytes, size_text
    shape = heads["dof_names"][0]
    if len(shape) != 1:
        raise ConfigError(f"{field}: {name} array 'dof_names' has shape {shape}, not a list of DOF names; give {what}")
    n = shape[0]
    mn = heads.get("master_names")
    m = mn[0][0] if mn and len(mn[0]) == 1 else -1
    for k, rule in _SHAPES.items():
        if k in heads and heads[k][0] != rule(n, m):
            raise ConfigError(f"{field}: {name} array {k!r} has shape {heads[k][0]} (read from its header), expected "
                              f"{rule(n, m)} for {n} DOF names; give {what}")
    need = sum(int(np.prod(s, dtype=np.float64)) * dt.itemsize for s, dt in heads.values())
    limit = memory_limit_bytes()
    if need > 0.5 * limit:
        raise ConfigError(f"{field}: {name} holds {n} DOFs whose arrays take {size_text(need)} once loaded; the limit "
                          f"is half the memory a run may take, {size_text(0.5 * limit)}; give {what}")
