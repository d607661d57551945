"""The Monte-Carlo study file: a TOML, validated into a :class:`MonteCarloStudy`.

.. code-block:: toml

    [montecarlo]
    title = "grade 5 production batch"
    samples = 100000            # default for --samples
    seed = 1                    # default for --seed
    solver = "fourier"          # fourier | exact (both linear in the errors)
    precision = "single"        # single | double: arithmetic of the per-sample time histories
    chunk = 2048                # samples per task
    base = "my_gearbox.toml"    # optional gearbox config (relative to this file), laid over the default

    [config]                    # optional inline gearbox settings (same tables as a gearbox TOML)
    solver.n_mesh_periods = 800

    [tolerances]
    iso1328_grade = 5           # grade of the "tol" values below (default: the config's errors.iso1328_grade)

    [errors.eccentricity]       # run-out of every gear, random phase
    gears = "all"               # or a list, e.g. ["s1", "r1"]
    amplitude = { distribution = "uniform", low = "0 um", high = "1 tol" }
    phase = "random"            # uniform on [0, 2 pi); or a fixed angle, e.g. "0 deg"

    [errors.pin_position]       # every planet's pin, tangential and radial components
    planets = "all"
    tangential = { distribution = "normal", mean = "0 um", std = "0.5 tol" }
    radial = { distribution = "normal", mean = "0 um", std = "2 um" }

    [errors.transmission_error] # profile transmission error at the mesh frequency
    meshes = "all"
    amplitude = { distribution = "uniform", low = "0 um", high = "1 tol" }
    phase = "random"

Lengths are quantity strings ("3 um") or multiples of the member's ISO 1328 tolerance ("0.5 tol":
F_r/2 for an eccentricity, f_pt at the pin circle for a pin, f_fα/2 for a transmission error; see
:func:`mbs.model.train_rules.iso1328_tolerances`).  Distributions: ``uniform`` (low, high), ``normal`` (mean,
std), ``truncnormal`` (mean, std, low, high), ``rayleigh`` (scale: the amplitude of a 2-D isotropic
Gaussian with that standard deviation per axis) and ``fixed`` (value); amplitudes must be >= 0.
A family that the study does not list keeps the gearbox config's deterministic errors; a listed family
replaces them for its listed members (a pin component without a distribution is 0).  Samples are
drawn per chunk from the stream (seed, chunk index): the same seed and chunk size give the same
samples whatever the executor and the number of samples.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gearbox_base.files import parse_toml, read_text_file

from ...model.options import integer_at_least, known_tables, seed_value, settings_table
from gearbox_base.units import ConfigError, read_number, to_si, without_grouping
from ...model.config import from_dict, member_names
from ..sweep.spec import _base_table

SOLVERS = ("fourier", "exact")
PRECISIONS = ("single", "double")
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "truncnormal": ("mean", "std", "low", "high"),
                 "rayleigh": ("scale",), "fixed": ("value",)}
#: family -> (member kind of mbs.model.config.member_names, its random components, amplitude-like components)
FAMILIES = {"eccentricity": ("gears", ("amplitude",), ("amplitude",)),
            "pin_position": ("planets", ("tangential", "radial"), ()),
            "transmission_error": ("meshes", ("amplitude",), ("amplitude",))}
_TABLES = ("montecarlo", "config", "tolerances", "errors")
_KEYS = ("title", "samples", "seed", "solver", "precision", "chunk", "base")


@dataclass(frozen=True)
class Distribution:
    """A distribution of one length [m]; each parameter is (value, in_tolerances)."""
    kind: str
    params: dict

    def resolve(self, tol: float) -> dict:
        """Parameters in metres for a member of ISO 1328 tolerance ``tol`` [m]."""
        return {k: v * tol if in_tol else v for k, (v, in_tol) in self.params.items()}

    def draw(self, rng: np.random.Generator, n: int, tol: float) -> np.ndarray:
        """``n`` values [m]."""
        p = self.resolve(tol)
        if self.kind == "uniform":
            return rng.uniform(p["low"], p["high"], n)
        if self.kind == "normal":
            return rng.normal(p["mean"], p["std"], n)
        if self.kind == "rayleigh":
            return rng.rayleigh(p["scale"], n) if p["scale"] > 0 else np.zeros(n)
        if self.kind == "fixed":
            return np.full(n, p["value"])
        from scipy.stats import truncnorm
        if p["std"] == 0:
            return np.full(n, min(max(p["mean"], p["low"]), p["high"]))
        a, b = (p["low"] - p["mean"]) / p["std"], (p["high"] - p["mean"]) / p["std"]
        return truncnorm.rvs(a, b, loc=p["mean"], scale=p["std"], size=n, random_state=rng)

    def is_zero(self, tol: float) -> bool:
        """Always 0 (the component needs no unit response)."""
        p = self.resolve(tol)
        return (self.kind == "fixed" and p["value"] == 0) or (self.kind == "rayleigh" and p["scale"] == 0) or \
            (self.kind in ("normal", "truncnormal") and p["std"] == 0 and p["mean"] == 0) or \
            (self.kind == "uniform" and p["low"] == p["high"] == 0)


@dataclass(frozen=True)
class ErrorFamily:
    family: str                      # eccentricity | pin_position | transmission_error
    members: tuple                   # member names (resolved against the config)
    components: dict                 # component -> Distribution
    phase: float | None = None       # None: uniform random phase; else a fixed angle [rad]


@dataclass(frozen=True)
class MonteCarloStudy:
    families: tuple
    base: dict                       # raw gearbox config table
    samples: int = 10000
    seed: int = 0
    solver: str = "fourier"
    precision: str = "single"
    chunk: int = 2048
    grade: float | None = None
    title: str = ""
    source_text: str = ""

    def config(self):
        return from_dict(self.base)


# ---------------------------------------------------------------------------------------- parsing
def load_study(path) -> MonteCarloStudy:
    p = Path(path)
    return loads_study(read_text_file(p, "montecarlo", "a study TOML"), base_dir=p.parent)


def loads_study(text: str, base_dir=".") -> MonteCarloStudy:
    return study_from_dict(parse_toml(text, "montecarlo"), base_dir, text)


def _length(value, where: str) -> tuple[float, bool]:
    if isinstance(value, str) and value.strip().endswith("tol"):
        num = without_grouping(value, where).strip()[:-3].strip()
        return read_number(num, where, "a finite multiple of the tolerance, e.g. '0.5 tol'"), True
    return to_si(value, "length", where), False


def _distribution(t, where: str, amplitude: bool) -> Distribution:
    if not isinstance(t, dict) or "distribution" not in t:
        raise ConfigError(f"{where}: expected {{ distribution = ..., ... }} with one of {', '.join(DISTRIBUTIONS)}")
    kind = t["distribution"]
    if kind not in DISTRIBUTIONS:
        raise ConfigError(f"{where}.distribution: {kind!r} is not allowed, choose one of {', '.join(DISTRIBUTIONS)}")
    need = DISTRIBUTIONS[kind]
    extra = sorted(set(t) - set(need) - {"distribution"})
    if extra:
        raise ConfigError(f"{where}.{extra[0]}: not a parameter of a {kind} distribution ({', '.join(need)})")
    for k in need:
        if k not in t:
            raise ConfigError(f"{where}: a {kind} distribution needs {', '.join(need)} (missing {k})")
    p = {k: _length(t[k], f"{where}.{k}") for k in need}
    for k in ("std", "scale"):
        if k in p and p[k][0] < 0:
            raise ConfigError(f"{where}.{k}: must be >= 0, got {t[k]!r}")
    for lo, hi in (("low", "high"),):
        if lo in p and (p[lo][1] == p[hi][1]) and p[lo][0] > p[hi][0]:
            raise ConfigError(f"{where}: empty range (low {t[lo]!r} > high {t[hi]!r})")
    if amplitude:
        low = p.get("low", p.get("value", p.get("scale")))
        if kind == "normal" or low[0] < 0:
            raise ConfigError(f"{where}: an amplitude must be >= 0; use uniform, truncnormal (low >= 0), rayleigh or "
                              f"fixed")
    return Distribution(kind, p)


def _family(name: str, t, names: dict) -> ErrorFamily:
    where = f"errors.{name}"
    if name not in FAMILIES:
        raise ConfigError(f"{where}: unknown error family; choose from {', '.join(FAMILIES)}")
    kind, comps, amp = FAMILIES[name]
    settings_table(t, where, sorted({kind, *comps} | ({"phase"} if amp else set())))
    sel = t.get(kind, "all")
    if sel == "all":
        members = tuple(names[kind])
    elif isinstance(sel, list) and sel and all(isinstance(m, str) for m in sel):
        unknown = [m for m in sel if m not in names[kind]]
        if unknown:
            raise ConfigError(f"{where}.{kind}: no {kind[:-1]} named {unknown[0]!r}; {kind}: {', '.join(names[kind])}")
        members = tuple(dict.fromkeys(sel))
    else:
        raise ConfigError(f"{where}.{kind}: write \"all\" or a non-empty list of names")
    dists = {c: _distribution(t[c], f"{where}.{c}", c in amp) for c in comps if c in t}
    if not dists:
        raise ConfigError(f"{where}: give the distribution of {' and/or '.join(comps)}")
    phase = None
    if amp:
        ph = t.get("phase", "random")
        phase = None if ph == "random" else to_si(ph, "angle", f"{where}.phase")
    return ErrorFamily(name, members, dists, phase)


def study_from_dict(table: dict, base_dir=".", source_text: str = "") -> MonteCarloStudy:
    known_tables(table, _TABLES, "a Monte-Carlo study")
    mc = settings_table(table.get("montecarlo", {}), "montecarlo", _KEYS)
    samples = integer_at_least(mc.get("samples", 10000), "montecarlo.samples")
    seed = seed_value(mc.get("seed", 0), "montecarlo.seed")
    chunk = integer_at_least(mc.get("chunk", 2048), "montecarlo.chunk")
    solver, precision = mc.get("solver", "fourier"), mc.get("precision", "single")
    if solver not in SOLVERS:
        raise ConfigError(f"montecarlo.solver: {solver!r} is not available; choose one of {', '.join(SOLVERS)} "
                          f"(the steady-state solvers, linear in the errors)")
    if precision not in PRECISIONS:
        raise ConfigError(f"montecarlo.precision: {precision!r} is not allowed, choose single or double")
    title = mc.get("title", "")
    if not isinstance(title, str):
        raise ConfigError("montecarlo.title: expected a string")
    base = _base_table(mc.get("base"), table.get("config", {}), Path(base_dir))
    try:
        cfg = from_dict(base)
    except ConfigError as e:
        raise ConfigError(f"config: the gearbox configuration is invalid ({str(e).splitlines()[0]})") from None
    if cfg.lumped_stage is not None:
        raise ConfigError("config: the Monte-Carlo study needs the compound gearbox (no [lumped_stage])")
    tol = table.get("tolerances", {})
    if not isinstance(tol, dict) or sorted(set(tol) - {"iso1328_grade"}):
        raise ConfigError("tolerances: allowed settings: iso1328_grade")
    grade = tol.get("iso1328_grade")
    if grade is not None and (isinstance(grade, bool) or not isinstance(grade, (int, float)) or not 1 <= grade <= 11):
        raise ConfigError(f"tolerances.iso1328_grade: {grade!r} is out of range, allowed [1, 11]")
    errs = table.get("errors", {})
    if not isinstance(errs, dict) or not errs:
        raise ConfigError("errors: give at least one error family ([errors.eccentricity], [errors.pin_position], "
                          "[errors.transmission_error])")
    names = member_names(cfg)
    families = tuple(_family(k, v, names) for k, v in errs.items())
    return MonteCarloStudy(families, base, samples, seed, solver, precision, chunk,
                           None if grade is None else float(grade), title, source_text)
