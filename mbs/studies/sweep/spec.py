"""The sweep description: a TOML file, validated into a :class:`SweepSpec`.

.. code-block:: toml

    [sweep]
    title  = "isolator stiffness, 18 isolators"   # optional
    solver = "fourier"          # fourier | exact | transient
    mode   = "product"          # product (full factorial) | zip (parameters advance together)
    base   = "my_gearbox.toml"  # optional gearbox config (relative to this file), laid over the default
    sample = 20                 # optional: that many cases drawn at random from the expansion ...
    seed   = 1                  # ... with this seed (also seeds random parameters)
    save_results = false        # also keep each case's results.nc in the store

    [config]                    # optional inline overrides, same tables as a gearbox TOML
    case.n_isolators = 18

    [parameters]                # dotted config paths
    "case.isolator_stiffness" = { start = "10 N/um", stop = "800 N/um", num = 12, scale = "log" }
    "case.n_isolators"        = [3, 6, 9]                       # a list (unit strings allowed)
    "operating.input_torque"  = { start = "1 kN*m", stop = "3 kN*m", step = "0.5 kN*m" }
    "errors.pin_position_error" = { distribution = "uniform", low = "0 um", high = "10 um", num = 50 }

    [[cases]]                   # optional table of cases: each entry one point of several fields
    "operating.input_speed" = "1500 rpm"
    "operating.input_torque" = "800 N*m"

Every parameter is one factor; the ``[[cases]]`` table, if given, is one more factor whose
points set several fields at once.  ``product`` takes every combination of the factors,
``zip`` needs them all of the same length and advances them together.

Field names are checked against the config schema by building the config with each
parameter's first value; every generated case is built and validated again
(:mod:`.cases`).  Errors are one-line :class:`~gearbox_base.units.ConfigError` naming the field.
"""
from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
import typing
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gearbox_base.files import parse_toml, read_text_file

from ...api import SOLVERS
from ...model.options import known_tables, seed_value, settings_table
from gearbox_base.units import ConfigError, to_si
from ...model.config import (OVERRIDABLE, _merge, anchor_case_file, anchor_path, default_toml_text, from_dict,
                             read_toml)
from ...model.sections import SECTIONS, LumpedStage

MODES = ("product", "zip")
_TABLES = ("sweep", "config", "parameters", "cases")
_SWEEP_KEYS = ("title", "solver", "mode", "base", "sample", "seed", "save_results")
_RANGE_KEYS = ("start", "stop", "num", "step", "scale")
_RANDOM_KEYS = ("distribution", "low", "high", "mean", "std", "num")
DISTRIBUTIONS = ("uniform", "loguniform", "normal")


@dataclass(frozen=True)
class Parameter:
    """One swept field and its values (SI numbers, or the strings/booleans of a list)."""
    path: str
    values: tuple
    scale: str = "list"          # list | linear | log | random
    kind: str | None = None      # physical dimension of the field (gearbox_base.units.SI_UNITS key)


@dataclass(frozen=True)
class SweepSpec:
    parameters: tuple[Parameter, ...]
    base: dict                                   # raw config table every case starts from
    cases: tuple[dict, ...] = ()                 # the [[cases]] table (path -> raw value)
    solver: str = "fourier"
    mode: str = "product"
    sample: int | None = None
    seed: int = 0
    save_results: bool = False
    title: str = ""
    source_text: str = ""
    source_path: str = ""

    @property
    def fields(self) -> list[str]:
        """Every swept dotted path, parameters first, then the fields of the cases table."""
        out = [p.path for p in self.parameters]
        for c in self.cases:
            out += [k for k in c if k not in out]
        return out


# ---------------------------------------------------------------------------------------- schema
def _sections():
    return {**SECTIONS, "lumped_stage": LumpedStage}


def field_info(path: str) -> dict | None:
    """``{"kind", "integer", "type"}`` of a dotted config path, ``None`` if the schema has no such field."""
    parts = path.split(".")
    if parts[0] == "overrides" and len(parts) >= 3:
        kind = OVERRIDABLE.get(parts[1])
        return None if kind is None else {"kind": kind, "integer": False, "type": float}
    if parts[0] == "bearing_coefficients" and len(parts) == 3:
        kind = {"k": "stiffness", "c": "damping"}.get(parts[2][:1])
        return None if kind is None else {"kind": kind, "integer": False, "type": float}
    cls = _sections().get(parts[0])
    for i, name in enumerate(parts[1:], 1):
        if cls is None or not dataclasses.is_dataclass(cls):
            return None
        fields = {f.name: f for f in dataclasses.fields(cls)}
        if name not in fields:
            return None
        ftype = typing.get_type_hints(cls)[name]
        if i == len(parts) - 1:
            if dataclasses.is_dataclass(ftype):
                return None
            meta = fields[name].metadata
            return {"kind": meta.get("kind"), "integer": bool(meta.get("integer")), "type": ftype}
        cls = ftype
    return None


def set_path(table: dict, path: str, value) -> None:
    """Set dotted ``path`` in a raw config table (``overrides`` keys keep their own dots)."""
    parts = path.split(".")
    if parts[0] == "overrides" and len(parts) >= 3:
        table.setdefault("overrides", {})[".".join(parts[1:])] = value
        return
    node = table
    for name in parts[:-1]:
        nxt = node.setdefault(name, {})
        if not isinstance(nxt, dict):
            raise ConfigError(f"parameters.{path}: {name!r} is a value, not a table")
        node = nxt
    node[parts[-1]] = value


def get_path(table: dict, path: str):
    parts = path.split(".")
    if parts[0] == "overrides" and len(parts) >= 3:
        return table.get("overrides", {}).get(".".join(parts[1:]))
    node = table
    for name in parts:
        node = node[name]
    return node


# ---------------------------------------------------------------------------------------- parsing
def load_spec(path: str | Path) -> SweepSpec:
    p = Path(path)
    return loads_spec(read_text_file(p, "sweep", "a sweep TOML"), base_dir=p.parent, source_path=str(p))


def loads_spec(text: str, base_dir: str | Path = ".", source_path: str = "") -> SweepSpec:
    return spec_from_dict(parse_toml(text, "sweep"), base_dir=base_dir, source_text=text, source_path=source_path)


def _base_table(base_file, inline: dict, base_dir: Path) -> dict:
    user: dict = {}
    if base_file:
        if not isinstance(base_file, str):
            raise ConfigError("sweep.base: expected the path of a gearbox TOML file")
        bp = Path(base_file)
        bp = bp if bp.is_absolute() else base_dir / bp
        user = read_toml(bp, "sweep.base")
    if not isinstance(inline, dict):
        raise ConfigError("config: expected a table of gearbox settings")
    user = _merge(user, anchor_case_file(inline, base_dir))
    if "lumped_stage" in user:
        return user
    return _merge(tomllib.loads(default_toml_text()), user)


def _check_builds(base: dict, path: str, value, where: str):
    """Build the config with ``path = value`` to check the field name against the schema."""
    t = copy.deepcopy(base)
    set_path(t, path, value)
    try:
        from_dict(t)
    except ConfigError as e:
        msg = str(e).splitlines()[0]
        if "unknown" in msg:
            raise ConfigError(f"{where}: not a config field ({msg})") from None
        raise ConfigError(f"{where}: {msg}") from None


def _count(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
    if value < 1:
        raise ConfigError(f"{where}: empty range ({where.rsplit('.', 1)[-1]} = {value})")
    return value


def _as_integers(values, info, where):
    if not info or not info["integer"]:
        return values
    out = []
    for v in values:
        if abs(v - round(v)) > 1e-9 * max(1.0, abs(v)):
            raise ConfigError(f"{where}: the range gives {v:g}, but the field takes integers")
        out.append(int(round(v)))
    return out


def _range(path: str, t: dict, info: dict | None) -> Parameter:
    where = f"parameters.{path}"
    unknown = sorted(set(t) - set(_RANGE_KEYS))
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}: unknown range key; allowed: {', '.join(_RANGE_KEYS)} "
                          f"(or distribution, low, high, mean, std, num for random values)")
    for k in ("start", "stop"):
        if k not in t:
            raise ConfigError(f"{where}: a range needs start and stop (missing {k})")
    kind = (info or {}).get("kind") or "dimensionless"
    if info is not None and info["type"] not in (float, int):
        raise ConfigError(f"{where}: a range needs a numeric field; give a list of values instead")
    start, stop = to_si(t["start"], kind, f"{where}.start"), to_si(t["stop"], kind, f"{where}.stop")
    scale = t.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise ConfigError(f"{where}.scale: {scale!r} is not allowed, choose linear or log")
    if ("num" in t) == ("step" in t):
        raise ConfigError(f"{where}: give exactly one of num and step")
    if "num" in t:
        n = _count(t["num"], f"{where}.num")
        if scale == "log":
            if start <= 0 or stop <= 0:
                raise ConfigError(f"{where}: a log range needs start and stop > 0, got {start:g} and {stop:g}")
            values = np.geomspace(start, stop, n) if n > 1 else np.array([start])
        else:
            values = np.linspace(start, stop, n) if n > 1 else np.array([start])
    else:
        if scale == "log":
            raise ConfigError(f"{where}.step: a log range takes num, not step")
        step = to_si(t["step"], kind, f"{where}.step")
        if step == 0 or (stop - start) / step < -1e-12:
            raise ConfigError(f"{where}: empty range (start {start:g}, stop {stop:g}, step {step:g})")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        values = start + step * np.arange(n)
    values = [float(v) for v in values]
    if scale == "log" and len(values) > 1:   # end points exactly as written
        values[0], values[-1] = start, stop
    return Parameter(path, tuple(_as_integers(values, info, where)), scale, kind)


def _random(path: str, t: dict, info: dict | None, seed: int) -> Parameter:
    where = f"parameters.{path}"
    unknown = sorted(set(t) - set(_RANDOM_KEYS))
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}: unknown key of random values; allowed: {', '.join(_RANDOM_KEYS)}")
    dist = t["distribution"]
    if dist not in DISTRIBUTIONS:
        raise ConfigError(f"{where}.distribution: {dist!r} is not allowed, choose one of {', '.join(DISTRIBUTIONS)}")
    if info is not None and (info["type"] not in (float, int) or info["integer"]):
        raise ConfigError(f"{where}: random values need a real-valued field")
    kind = (info or {}).get("kind") or "dimensionless"
    if "num" not in t:
        raise ConfigError(f"{where}: random values need num (how many to draw)")
    n = _count(t["num"], f"{where}.num")
    need = ("mean", "std") if dist == "normal" else ("low", "high")
    for k in need:
        if k not in t:
            raise ConfigError(f"{where}: a {dist} distribution needs {' and '.join(need)} (missing {k})")
    a, b = (to_si(t[k], kind, f"{where}.{k}") for k in need)
    rng = np.random.default_rng([seed, zlib.crc32(path.encode())])   # per-field stream: stable if fields are added
    if dist == "uniform":
        if not a < b:
            raise ConfigError(f"{where}: empty range (low {a:g} >= high {b:g})")
        v = rng.uniform(a, b, n)
    elif dist == "loguniform":
        if not 0 < a < b:
            raise ConfigError(f"{where}: a loguniform distribution needs 0 < low < high, got {a:g}, {b:g}")
        v = np.exp(rng.uniform(math.log(a), math.log(b), n))
    else:
        if b < 0:
            raise ConfigError(f"{where}.std: must be >= 0, got {b:g}")
        v = rng.normal(a, b, n)
    return Parameter(path, tuple(float(x) for x in v), "random", kind)


def _parameter(path: str, value, base: dict, seed: int) -> Parameter:
    where = f"parameters.{path}"
    if not isinstance(path, str) or "." not in path:
        raise ConfigError(f"{where}: write a dotted config path like case.n_isolators")
    if dataclasses.is_dataclass(_field_type(path)):
        raise ConfigError(f"{where}: is a table of settings, not a field; sweep one of its fields")
    info = field_info(path)
    if isinstance(value, list):
        if not value:
            raise ConfigError(f"{where}: empty list of values")
        par = Parameter(path, tuple(value), "list", (info or {}).get("kind"))
    elif isinstance(value, dict):
        if "distribution" in value:
            par = _random(path, value, info, seed)
        else:
            par = _range(path, value, info)
    else:
        raise ConfigError(f"{where}: expected a list of values, a range {{start, stop, num}} or random values "
                          f"{{distribution, ...}}, got {type(value).__name__}")
    _check_builds(base, path, par.values[0], where)
    if info is None and path.split(".")[0] not in ("overrides", "bearing_coefficients"):
        raise ConfigError(f"{where}: not a config field")
    return par


def _field_type(path: str):
    parts = path.split(".")
    cls = _sections().get(parts[0])
    for name in parts[1:]:
        if cls is None or not dataclasses.is_dataclass(cls):
            return None
        hints = typing.get_type_hints(cls)
        if name not in hints:
            return None
        cls = hints[name]
    return cls


def spec_from_dict(table: dict, base_dir: str | Path = ".", source_text: str = "", source_path: str = "") -> SweepSpec:
    known_tables(table, _TABLES, "a sweep file")
    sw = settings_table(table.get("sweep", {}), "sweep", _SWEEP_KEYS)
    solver = sw.get("solver", "fourier")
    if solver not in SOLVERS:
        raise ConfigError(f"sweep.solver: {solver!r} is not available; choose one of {', '.join(SOLVERS)}")
    mode = sw.get("mode", "product")
    if mode not in MODES:
        raise ConfigError(f"sweep.mode: {mode!r} is not allowed, choose product or zip")
    seed = seed_value(sw.get("seed", 0), "sweep.seed")
    sample = sw.get("sample")
    if sample is not None:
        _count(sample, "sweep.sample")
    save = sw.get("save_results", False)
    if not isinstance(save, bool):
        raise ConfigError(f"sweep.save_results: expected true or false, got {save!r}")
    title = sw.get("title", "")
    if not isinstance(title, str):
        raise ConfigError("sweep.title: expected a string")

    base = _base_table(sw.get("base"), table.get("config", {}), Path(base_dir))
    try:
        from ...model.config import from_dict
        from_dict(base)
    except ConfigError as e:
        raise ConfigError(f"config: the base configuration is invalid ({str(e).splitlines()[0]})") from None

    params_t = table.get("parameters", {})
    if not isinstance(params_t, dict):
        raise ConfigError("parameters: expected a table of dotted config paths")
    params_t = {k: [anchor_path(x, base_dir) for x in v] if k in ("case.file", "case.mesh") and isinstance(v, list) else v
                for k, v in params_t.items()}       # case files named in the sweep file: relative to it
    params = tuple(_parameter(k, v, base, seed) for k, v in params_t.items())

    cases_t = table.get("cases", [])
    if not isinstance(cases_t, list) or not all(isinstance(c, dict) for c in cases_t):
        raise ConfigError("cases: expected an array of tables ([[cases]])")
    cases_t = [{k: anchor_path(v, base_dir) if k in ("case.file", "case.mesh") else v for k, v in c.items()}
               for c in cases_t]
    for i, c in enumerate(cases_t):
        if not c:
            raise ConfigError(f"cases[{i}]: empty case")
        for path, v in c.items():
            if path in params_t:
                raise ConfigError(f"cases[{i}].{path}: already swept in [parameters]")
            if isinstance(v, (dict, list)) and field_info(path) is not None and field_info(path)["type"] is not tuple:
                raise ConfigError(f"cases[{i}].{path}: expected one value per case")
            _check_builds(base, path, v, f"cases[{i}].{path}")
    if not params and not cases_t:
        raise ConfigError("parameters: nothing to sweep; give [parameters] or [[cases]]")
    if mode == "zip":
        lengths = {p.path: len(p.values) for p in params}
        if cases_t:
            lengths["[[cases]]"] = len(cases_t)
        if len(set(lengths.values())) > 1:
            raise ConfigError("sweep.mode: zip needs factors of equal length; got "
                              + ", ".join(f"{k} {n}" for k, n in lengths.items()))
    return SweepSpec(params, base, tuple(dict(c) for c in cases_t), solver, mode, sample, seed, save, title,
                     source_text, source_path)
