"""The isolator-design study file: a TOML, validated into a :class:`DesignStudy`.

.. code-block:: toml

    [optimize]
    title = "isolators of the paper's gearbox"
    population = 16              # designs per generation
    generations = 6
    seed = 1
    solver = "fourier"           # fourier | exact (steady state of every design)
    base = "my_gearbox.toml"     # optional gearbox config (relative to this file), laid over the default
    reference = ["../sweeps/paper_isolator_count.toml"]   # sweeps whose isolator settings are evaluated too
    report = 3                   # designs that get a full `gearbox run` report

    [config]                     # optional inline gearbox settings

    [variables]                  # any of the four; the others stay as in the config
    "case.n_isolators" = { low = 3, high = 18 }
    "case.isolator_stiffness" = { low = "10 N/um", high = "800 N/um" }     # log-uniform search
    "case.isolator_damping" = { low = "1e4 N*s/m", high = "1e6 N*s/m" }
    "case.seat_layout" = ["even", "bottom"]

    [objectives]                 # minimised; at least one
    foundation = true            # dynamic RMS of the foundation force [N]
    bearing = true               # the largest dynamic RMS of `bearings` [N]
    mass = true                  # isolator mass [kg] by [mass]
    bearings = ["input", "output", "planet_enc_*"]

    [mass]                       # one isolator: base + spring (k/k_ref)^a + damper (c/c_ref)^b [kg]
    base = "5 kg"
    spring = "10 kg"
    k_ref = "100 N/um"
    spring_exponent = 1.0
    damper = "10 kg"
    c_ref = "6.6e5 N*s/m"
    damper_exponent = 1.0

    [constraints]
    lsc = { differential = 1.14, encased = 1.085 }           # B of the stage <= limit
    bearing_peak = { input = "6 kN", "planet_enc_*" = "70 kN" }   # largest resultant over the window <= limit
    [constraints.resonance]      # isolation modes away from the excitation lines over the speed range
    speed_range = ["2700 rpm", "3300 rpm"]
    orders = ["fH", "fr1", "fs2", "fm", "fp", "fs1"]   # names of mbs.analyses.campbell.ORDERS
    margin = 0.10                # |f_n - f_e| >= margin * f_e for every f_e of the band
    max_frequency = "400 Hz"     # modes considered: below this ...
    case_energy = 0.5            # ... with at least this share of their kinetic energy in the case ...
    amplification = 2.5          # ... and an amplification factor 1/(2 zeta) of at least this (API 684)

Names with ``*`` match several bearings.  Every value is validated here, before anything runs.
"""
from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field
from pathlib import Path

from gearbox_base.files import existing_file, parse_toml, read_text_file

from ...model.options import integer_at_least, known_tables, seed_value, settings_table
from gearbox_base.units import ConfigError, to_si
from ...analyses.campbell import ORDERS
from ...model.config import Case, from_dict
from ..sweep.spec import _base_table

VARIABLES = {"case.n_isolators": ("integer", None), "case.isolator_stiffness": ("log", "stiffness"),
             "case.isolator_damping": ("log", "damping"), "case.seat_layout": ("choice", None)}
OBJECTIVES = ("foundation", "bearing", "mass")
SOLVERS = ("fourier", "exact")
_TABLES = ("optimize", "config", "variables", "objectives", "mass", "constraints")
_KEYS = ("title", "population", "generations", "seed", "solver", "base", "reference", "report")
DEFAULT_BEARINGS = ("input", "output", "planet_enc_*")


@dataclass(frozen=True)
class Variable:
    path: str
    kind: str                    # integer | log | choice
    low: float = 0.0
    high: float = 0.0
    choices: tuple = ()


@dataclass(frozen=True)
class MassRule:
    """Isolator mass [kg]: n·(base + spring·(k/k_ref)^a + damper·(c/c_ref)^b)."""
    base: float = 5.0
    spring: float = 10.0
    k_ref: float = 1e8
    spring_exponent: float = 1.0
    damper: float = 10.0
    c_ref: float = 6.6e5
    damper_exponent: float = 1.0

    def total(self, n: int, k: float, c: float) -> float:
        return n * (self.base + self.spring * (k / self.k_ref) ** self.spring_exponent
                    + self.damper * (c / self.c_ref) ** self.damper_exponent)


@dataclass(frozen=True)
class Resonance:
    speed_range: tuple           # input speeds [rad/s]
    orders: tuple
    margin: float
    max_frequency: float         # Hz
    case_energy: float
    amplification: float


@dataclass(frozen=True)
class DesignStudy:
    variables: tuple
    objectives: tuple
    bearings: tuple              # patterns of the bearing objective
    mass: MassRule
    lsc_limits: dict             # stage -> limit
    peak_limits: dict            # bearing pattern -> N
    resonance: Resonance | None
    base: dict                   # raw gearbox config table
    population: int = 16
    generations: int = 6
    seed: int = 1
    solver: str = "fourier"
    references: tuple = ()       # sweep TOML paths
    report: int = 3
    title: str = ""
    source_text: str = ""
    bearing_names: tuple = field(default=())   # the config's reported bearings

    def config(self):
        return from_dict(self.base)


def load_study(path) -> DesignStudy:
    p = Path(path)
    return loads_study(read_text_file(p, "optimize", "a study TOML"), base_dir=p.parent)


def loads_study(text: str, base_dir=".") -> DesignStudy:
    return study_from_dict(parse_toml(text, "optimize"), Path(base_dir), text)


def _variable(path: str, t) -> Variable:
    where = f"variables.{path}"
    if path not in VARIABLES:
        raise ConfigError(f"{where}: not a design variable; choose from {', '.join(VARIABLES)}")
    kind, unit = VARIABLES[path]
    if kind == "choice":
        allowed = _layout_choices()
        if not isinstance(t, list) or not t or any(c not in allowed for c in t) or len(set(t)) != len(t):
            raise ConfigError(f"{where}: give a list of distinct seat layouts from {', '.join(allowed)}")
        return Variable(path, kind, choices=tuple(t))
    settings_table(t, where, ("low", "high"))
    if "low" not in t or "high" not in t:
        raise ConfigError(f"{where}: give low and high")
    if kind == "integer":
        lo, hi = integer_at_least(t["low"], f"{where}.low", 3), integer_at_least(t["high"], f"{where}.high", 3)
        if hi > 18 or lo > hi:
            raise ConfigError(f"{where}: isolator counts must satisfy 3 <= low <= high <= 18, got {lo}..{hi}")
        return Variable(path, kind, lo, hi)
    lo, hi = to_si(t["low"], unit, f"{where}.low"), to_si(t["high"], unit, f"{where}.high")
    if not 0 < lo < hi:
        raise ConfigError(f"{where}: need 0 < low < high, got {lo:g} and {hi:g}")
    cap = 1e12 if unit == "stiffness" else 1e10
    if hi > cap:
        raise ConfigError(f"{where}.high: {hi:g} is out of range, allowed up to {cap:g}")
    return Variable(path, kind, lo, hi)


def _mass(t) -> MassRule:
    t = settings_table(t, "mass", ("base", "spring", "k_ref", "spring_exponent", "damper", "c_ref", "damper_exponent"))
    d = MassRule()
    kinds = {"base": "mass", "spring": "mass", "damper": "mass", "k_ref": "stiffness", "c_ref": "damping",
             "spring_exponent": "dimensionless", "damper_exponent": "dimensionless"}
    vals = {k: to_si(t[k], kinds[k], f"mass.{k}") if k in t else getattr(d, k) for k in kinds}
    for k, v in vals.items():
        if v < 0 or (k in ("k_ref", "c_ref") and v <= 0) or (k.endswith("exponent") and v > 4):
            raise ConfigError(f"mass.{k}: {v:g} is out of range (masses >= 0, references > 0, exponents in [0, 4])")
    return MassRule(**vals)


def _limits(t, where: str, names, kind: str) -> dict:
    if not isinstance(t, dict):
        raise ConfigError(f"{where}: expected a table of limits")
    out = {}
    for k, v in t.items():
        if not any(fnmatch.fnmatchcase(n, k) for n in names):
            raise ConfigError(f"{where}.{k}: matches none of {', '.join(names)}")
        x = to_si(v, kind, f"{where}.{k}")
        if x <= 0:
            raise ConfigError(f"{where}.{k}: must be > 0, got {v!r}")
        out[k] = x
    return out


def _resonance(t) -> Resonance:
    t = settings_table(t, "constraints.resonance", ("speed_range", "orders", "margin", "max_frequency", "case_energy",
                                            "amplification"))
    sr = t.get("speed_range")
    if not isinstance(sr, list) or len(sr) != 2:
        raise ConfigError("constraints.resonance.speed_range: give [low, high] input speeds, e.g. [\"2700 rpm\", \"3300 rpm\"]")
    lo, hi = (to_si(v, "angular_velocity", "constraints.resonance.speed_range") for v in sr)
    if not 0 < lo <= hi:
        raise ConfigError(f"constraints.resonance.speed_range: need 0 < low <= high, got {sr!r}")
    orders = t.get("orders", list(ORDERS))
    if not isinstance(orders, list) or not orders or any(o not in ORDERS for o in orders):
        raise ConfigError(f"constraints.resonance.orders: a non-empty list from {', '.join(ORDERS)}")
    vals = {"margin": (0.1, "dimensionless", 0.0, 1.0), "max_frequency": (400.0, "frequency", 0.0, 1e5),
            "case_energy": (0.5, "dimensionless", 0.0, 1.0), "amplification": (2.5, "dimensionless", 0.0, 1e6)}
    got = {}
    for k, (d, kind, a, b) in vals.items():
        x = to_si(t[k], kind, f"constraints.resonance.{k}") if k in t else d
        if not a <= x <= b or (k == "max_frequency" and x <= 0):
            raise ConfigError(f"constraints.resonance.{k}: {x:g} is out of range, allowed [{a:g}, {b:g}]")
        got[k] = x
    return Resonance((lo, hi), tuple(orders), got["margin"], got["max_frequency"], got["case_energy"],
                     got["amplification"])


def _layout_choices() -> tuple:
    import dataclasses

    return next(f for f in dataclasses.fields(Case) if f.name == "seat_layout").metadata["choices"]


def _objectives(t, names) -> tuple[tuple, tuple]:
    t = settings_table(t, "objectives", OBJECTIVES + ("bearings",))
    chosen = []
    for k in OBJECTIVES:
        v = t.get(k, False)
        if not isinstance(v, bool):
            raise ConfigError(f"objectives.{k}: expected true or false, got {v!r}")
        if v:
            chosen.append(k)
    if not chosen:
        raise ConfigError(f"objectives: choose at least one of {', '.join(OBJECTIVES)} (= true)")
    pats = t.get("bearings", list(DEFAULT_BEARINGS))
    if not isinstance(pats, list) or not pats or not all(isinstance(p, str) for p in pats):
        raise ConfigError("objectives.bearings: a non-empty list of bearing names (patterns with * allowed)")
    for p in pats:
        if not any(fnmatch.fnmatchcase(n, p) for n in names):
            raise ConfigError(f"objectives.bearings: {p!r} matches none of {', '.join(names)}")
    return tuple(chosen), tuple(pats)


def _references(refs, base_dir: Path) -> tuple:
    if refs is None:
        return ()
    if not isinstance(refs, list) or not all(isinstance(r, str) for r in refs):
        raise ConfigError("optimize.reference: a list of sweep TOML paths")
    out = []
    for r in refs:
        p = Path(r) if Path(r).is_absolute() else base_dir / r
        existing_file(p, "optimize.reference", "a sweep TOML")
        out.append(str(p))
    return tuple(out)


def study_from_dict(table: dict, base_dir: Path = Path("."), source_text: str = "") -> DesignStudy:
    known_tables(table, _TABLES, "an optimisation study")
    opt = settings_table(table.get("optimize", {}), "optimize", _KEYS)
    population = integer_at_least(opt.get("population", 16), "optimize.population", 2)
    generations = integer_at_least(opt.get("generations", 6), "optimize.generations", 1)
    seed = seed_value(opt.get("seed", 1), "optimize.seed", bits=32)      # pymoo seeds numpy's legacy generator
    report = integer_at_least(opt.get("report", 3), "optimize.report", 0)
    solver = opt.get("solver", "fourier")
    if solver not in SOLVERS:
        raise ConfigError(f"optimize.solver: {solver!r} is not available; choose one of {', '.join(SOLVERS)}")
    title = opt.get("title", "")
    if not isinstance(title, str):
        raise ConfigError("optimize.title: expected a string")
    base = _base_table(opt.get("base"), table.get("config", {}), base_dir)
    try:
        cfg = from_dict(base)
    except ConfigError as e:
        raise ConfigError(f"config: the gearbox configuration is invalid ({str(e).splitlines()[0]})") from None
    if cfg.lumped_stage is not None or cfg.case.model != "reduced" or cfg.case.file:
        raise ConfigError("config: the isolator design needs the default reduced twin-layer case "
                          "(case.model = 'reduced', no case.file)")
    names = _bearing_names(cfg)
    vt = table.get("variables", {})
    if not isinstance(vt, dict) or not vt:
        raise ConfigError(f"variables: give at least one design variable from {', '.join(VARIABLES)}")
    variables = tuple(_variable(k, v) for k, v in vt.items())
    objectives, pats = _objectives(table.get("objectives", {"foundation": True}), names)
    con = settings_table(table.get("constraints", {}), "constraints", ("lsc", "bearing_peak", "resonance"))
    lsc = con.get("lsc", {})
    if not isinstance(lsc, dict) or sorted(set(lsc) - {"differential", "encased"}):
        raise ConfigError("constraints.lsc: a table with differential and/or encased limits")
    lsc_limits = {}
    for k, v in lsc.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 1.0 <= v <= 10.0:
            raise ConfigError(f"constraints.lsc.{k}: {v!r} is out of range, allowed [1, 10]")
        lsc_limits[k] = float(v)
    peaks = _limits(con.get("bearing_peak", {}), "constraints.bearing_peak", names, "force")
    resonance = _resonance(con["resonance"]) if "resonance" in con else None
    return DesignStudy(variables, objectives, pats, _mass(table.get("mass", {})), lsc_limits, peaks, resonance, base,
                       population, generations, seed, solver, _references(opt.get("reference"), base_dir), report,
                       title, source_text, tuple(names))


def _bearing_names(cfg) -> list[str]:
    """The reported bearings of the compound train (names as in summary.json)."""
    return ([f"planet_diff_{i}" for i in range(1, cfg.differential.n_planets + 1)]
            + [f"planet_enc_{i}" for i in range(1, cfg.encased.n_planets + 1)] + ["input", "output"])
