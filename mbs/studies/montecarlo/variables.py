"""The random error variables of a study and the unit responses they superpose.

Every error enters the steady state linearly (the forcing lines of a pin offset, ``k(t)·ε(t)`` of a
run-out or transmission error), so a sample's response is the error-free response plus a linear
combination of *unit responses*, one per error degree of freedom:

* run-out of gear g with amplitude a and phase φ: ``a cos φ`` times the response to a 1 µm run-out at
  phase 0, plus ``a sin φ`` times that at phase π/2 (``a e^{iφ}`` = a cos φ + i a sin φ);
* pin of planet p: tangential and radial components, one unit each;
* transmission error of mesh j: as a run-out (cosine and sine units).

A unit is a gearbox config: the study's base config with every randomised error set to zero
(``errors.eccentricity_values`` etc. written out per member) and the one unit error at 1 µm.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from gearbox_base.units import ConfigError
from .study import MonteCarloStudy
from ...model.config import from_dict, member_names
from ..sweep.cases import resolved_config
from ...model.train_rules import iso1328_tolerances

UNIT = 1e-6   # m: size of every unit error (coefficients are in µm)
#: family -> (config field of the amplitude / components, config field of the phase)
_FIELDS = {"eccentricity": ("eccentricity_values", "eccentricity_phases"),
           "transmission_error": ("te_amplitudes", "te_phases"),
           "pin_position": (("pin_errors_tangential", "pin_errors_radial"), None)}


@dataclass(frozen=True)
class Variable:
    """One member's error: its distributions at the member's tolerance and its unit columns."""
    family: str
    member: str
    tolerance: float                 # m, ISO 1328 rule value of this member's error
    components: dict                 # component -> Distribution
    phase: float | None              # None: uniform random phase
    units: tuple                     # names of its unit responses, e.g. ("eccentricity.s1.cos", ...)

    @property
    def inputs(self) -> tuple:
        """Names of its sampled inputs (SI: m and rad)."""
        if self.family == "pin_position":
            return tuple(f"{self.member}.{c}" for c in self.components)
        return (f"{self.member}.amplitude", f"{self.member}.phase")

    def draw(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(inputs (n, len(inputs)) in m / rad, unit coefficients (n, len(units)) in µm)."""
        if self.family == "pin_position":
            vals = np.column_stack([self.components[c].draw(rng, n, self.tolerance) for c in self.components])
            keep = [i for i, c in enumerate(self.components) if f"{self.family}.{self.member}.{c}" in self.units]
            return vals, vals[:, keep] / UNIT
        a = self.components["amplitude"].draw(rng, n, self.tolerance)
        ph = rng.uniform(0.0, 2 * math.pi, n) if self.phase is None else np.full(n, self.phase)
        coef = np.column_stack([a * np.cos(ph), a * np.sin(ph)]) / UNIT if self.units else np.zeros((n, 0))
        return np.column_stack([a, ph]), coef


def variables(study: MonteCarloStudy, cfg=None) -> list[Variable]:
    """The study's variables in draw order (families as written, members as listed)."""
    cfg = cfg or study.config()
    tol = iso1328_tolerances(cfg, study.grade)
    tol_key = {"eccentricity": "eccentricity", "pin_position": "pin", "transmission_error": "transmission_error"}
    out, seen = [], set()
    for fam in study.families:
        for m in fam.members:
            t = tol[tol_key[fam.family]][m]
            for c, d in fam.components.items():
                p = d.resolve(t)
                if "low" in p and p["low"] > p["high"]:
                    raise ConfigError(f"errors.{fam.family}.{c}: empty range for {m} (low {p['low']:g} m > high "
                                      f"{p['high']:g} m)")
            if (fam.family, m) in seen:
                raise ConfigError(f"errors.{fam.family}: {m} listed twice")
            seen.add((fam.family, m))
            if fam.family == "pin_position":
                units = tuple(f"pin_position.{m}.{c}" for c, d in fam.components.items() if not d.is_zero(t))
            else:
                zero = fam.components["amplitude"].is_zero(t)
                units = () if zero else (f"{fam.family}.{m}.cos", f"{fam.family}.{m}.sin")
            out.append(Variable(fam.family, m, t, dict(fam.components), fam.phase, units))
    return out


def base_table(study: MonteCarloStudy, cfg) -> dict:
    """Resolved config table of the error-free gearbox: the study's base with every randomised error zero."""
    d = resolved_config(cfg)
    err = d["errors"]
    for fam in study.families:
        fields, _ = _FIELDS[fam.family]
        for f in (fields if isinstance(fields, tuple) else (fields,)):
            err[f] = {**err.get(f, {}), **{m: 0.0 for m in fam.members}}
    return d


def unit_table(base: dict, unit: str) -> dict:
    """Config table of one unit error (``family.member.part``) and no other: ``base`` with every error
    of every member zero (also those the study leaves deterministic: they are in the error-free
    response, which is superposed once) and the unit error at 1 µm."""
    family, member, part = unit.split(".")
    d = copy.deepcopy(base)
    err = d["errors"]
    names = member_names(from_table(d))
    err["eccentricity_values"] = {g: 0.0 for g in names["gears"]}
    err["pin_errors_tangential"] = {p: 0.0 for p in names["planets"]}
    err["pin_errors_radial"] = {p: 0.0 for p in names["planets"]}
    err["te_amplitudes"] = {m: 0.0 for m in names["meshes"]}
    if family == "pin_position":
        err[f"pin_errors_{part}"][member] = UNIT
        return d
    amp_field, phase_field = _FIELDS[family]
    err[amp_field][member] = UNIT
    err[phase_field] = {**err.get(phase_field, {}), member: 0.0 if part == "cos" else math.pi / 2}
    return d


def from_table(d: dict):
    return from_dict(d)


def sample_table(base: dict, vars_: list[Variable], inputs: np.ndarray) -> dict:
    """Config table of one sample (its inputs as drawn, one row) -- the direct solve of that gearbox."""
    d = copy.deepcopy(base)
    err, col = d["errors"], 0
    for v in vars_:
        vals = inputs[col:col + len(v.inputs)]
        col += len(v.inputs)
        if v.family == "pin_position":
            for c, x in zip(v.components, vals):
                err[f"pin_errors_{c}"][v.member] = float(x)
            continue
        amp_field, phase_field = _FIELDS[v.family]
        err[amp_field][v.member] = float(vals[0])
        err[phase_field] = {**err.get(phase_field, {}), v.member: float(vals[1])}
    return d


def draw(vars_: list[Variable], seed: int, chunk: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Inputs (n, n_inputs) [m, rad] and superposition coefficients (n, 1 + n_units) of chunk ``chunk``:
    stream ``(seed, chunk)``, so a sample does not depend on the executor or on how many are drawn."""
    rng = np.random.default_rng([seed, chunk])
    ins, coefs = [], [np.ones((n, 1))]
    for v in vars_:
        x, c = v.draw(rng, n)
        ins.append(x)
        coefs.append(c)
    return np.hstack(ins), np.hstack(coefs)
