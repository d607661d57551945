"""The gearbox description: validated, typed, loaded from TOML.

Two forms are accepted:

* the compound planetary gearbox of the paper (tables ``operating``,
  ``differential``, ``encased``, ``floating``, ``masses``, ``mesh``,
  ``bearings``, ``errors``, ``case``, ``solver``) — the embedded default is
  ``mbs/data/default.toml`` (the paper's Table 2 plus every derived assumption
  with its rule);
* a single simple planetary stage with lumped parameters given directly
  (table ``lumped_stage``), the form of the planetary-gear literature.

Every value is SI once loaded; the TOML may carry unit strings (``"350 N/um"``).
Every quantity the paper does not give is derived in :mod:`mbs.model.train` by a named
rule whose parameters live in the sections (:mod:`mbs.model.sections`), and any derived value can be replaced in the
``overrides`` table (see :data:`OVERRIDABLE`).
"""
from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

from gearbox_base.files import parse_toml, read_text_file

from .sections import (SECTIONS, Bearings, Case, Coupling, Errors, Floating, LumpedStage, Masses, Material,
                              MeshSettings, Operating, Solver, Stage, encased_default)
from .options import build, option, to_table
from gearbox_base.units import ConfigError, to_si

#: Derived quantities that an ``[overrides]`` table may replace, with their kind.
OVERRIDABLE = {
    "mass": "mass", "inertia": "inertia", "k_mesh": "stiffness", "c_mesh": "damping",
    "k_torsion": "torsional_stiffness", "k_support": "stiffness", "station": "length",
    "inertia_transverse": "inertia", "mass_carried": "mass",
}


@dataclass(frozen=True)
class GearboxConfig:
    """Whole description of one gearbox; see module docstring."""
    operating: Operating = option(Operating)
    differential: Stage = option(Stage)
    encased: Stage = option(encased_default)
    floating: Floating = option(Floating)
    material: Material = option(Material)
    masses: Masses = option(Masses)
    mesh: MeshSettings = option(MeshSettings)
    bearings: Bearings = option(Bearings)
    errors: Errors = option(Errors)
    case: Case = option(Case)
    solver: Solver = option(Solver)
    coupling: Coupling = option(Coupling)
    overrides: dict = field(default_factory=dict)
    bearing_coefficients: dict = field(default_factory=dict)
    lumped_stage: LumpedStage | None = None

    def as_dict(self) -> dict:
        out = {}
        for name in ("operating", "differential", "encased", "floating", "material", "masses", "mesh",
                     "bearings", "errors", "case", "solver", "coupling", "overrides", "bearing_coefficients"):
            out[name] = section_table(name, getattr(self, name))
        if self.lumped_stage is not None:
            out["lumped_stage"] = section_table("lumped_stage", self.lumped_stage)
        return out

    def with_changes(self, **sections) -> "GearboxConfig":
        return replace(self, **sections)


_BEARING_KEYS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")


def _parse_overrides(table: dict) -> dict:
    out = {}
    for key, value in table.items():
        kind = OVERRIDABLE.get(key.split(".")[0])
        if kind is None or "." not in key:
            raise ConfigError(f"overrides.{key}: unknown override; write '<quantity>.<member>' with quantity one of "
                              f"{', '.join(OVERRIDABLE)}, e.g. 'mass.s1' or 'k_mesh.s1-p1'")
        x = to_si(value, kind, f"overrides.{key}")
        if not math.isfinite(x):
            raise ConfigError(f"overrides.{key}: must be finite, got {x:g}")
        if x <= 0 and not key.startswith(("c_", "station.")):
            raise ConfigError(f"overrides.{key}: must be > 0, got {x:g}")
        out[key] = x
    return out


def _parse_bearings(table: dict) -> dict:
    out = {}
    for name, coeffs in table.items():
        if not isinstance(coeffs, dict):
            raise ConfigError(f"bearing_coefficients.{name}: expected a table with {', '.join(_BEARING_KEYS)}")
        missing = [k for k in _BEARING_KEYS if k not in coeffs]
        extra = [k for k in coeffs if k not in _BEARING_KEYS]
        if missing or extra:
            raise ConfigError(f"bearing_coefficients.{name}: needs exactly {', '.join(_BEARING_KEYS)}"
                              + (f"; missing {', '.join(missing)}" if missing else f"; unknown {', '.join(extra)}"))
        vals = {k: to_si(v, "stiffness" if k[0] == "k" else "damping", f"bearing_coefficients.{name}.{k}")
                for k, v in coeffs.items()}
        for k in ("kxx", "kyy", "cxx", "cyy"):
            if vals[k] <= 0:
                raise ConfigError(f"bearing_coefficients.{name}.{k}: direct coefficients must be > 0, got {vals[k]:g}")
        out[name] = vals
    return out


def _type_name(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list"}.get(
        type(v), type(v).__name__)


def section_table(name: str, value) -> dict:
    """The plain table (SI values) of one section of a :class:`GearboxConfig` (as in :meth:`GearboxConfig.as_dict`)."""
    if name == "overrides":
        return dict(value)
    if name == "bearing_coefficients":
        return {k: dict(v) for k, v in value.items()}
    return to_table(value)


def build_section(name: str, value):
    """One section of a :class:`GearboxConfig` from its table (checked as in :func:`from_dict`, which calls it)."""
    if name == "overrides":
        return _parse_overrides(value)
    if name == "bearing_coefficients":
        return _parse_bearings(value)
    if name == "lumped_stage":
        return build(LumpedStage, value, "lumped_stage")
    if name == "encased":
        return build(SECTIONS[name], {**to_table(encased_default()), **value}, name)
    return build(SECTIONS[name], value, name)


def from_dict(table: dict) -> GearboxConfig:
    """Build a validated :class:`GearboxConfig` from a TOML-like dict (user values over defaults)."""
    if not isinstance(table, dict):
        raise ConfigError("config: expected a table at top level")
    allowed = set(SECTIONS) | {"overrides", "bearing_coefficients", "lumped_stage", "title"}
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ConfigError(f"{unknown[0]}: unknown section; allowed: {', '.join(sorted(allowed))}")
    for name in (*SECTIONS, "overrides", "bearing_coefficients", "lumped_stage"):
        if name in table and not isinstance(table[name], dict):
            raise ConfigError(f"{name}: expected a table [{name}], got {_type_name(table[name])} ({table[name]!r})")
    if "title" in table and not isinstance(table["title"], str):
        raise ConfigError(f"title: expected a string, got {_type_name(table['title'])}")
    if isinstance(table.get("solver"), dict) and "carrier_bearing_coupling" in table["solver"]:
        raise ConfigError("solver.carrier_bearing_coupling: moved to [coupling] carrier_bearing_coupling "
                          "('exact' or 'paper')")
    kwargs = {}
    for name in (*SECTIONS, "overrides", "bearing_coefficients"):
        if name in table:
            kwargs[name] = build_section(name, table[name])
    if "lumped_stage" in table:
        compound = sorted(set(table) & (set(SECTIONS) - {"solver", "operating", "coupling"}))
        if compound:
            raise ConfigError(f"lumped_stage: a lumped single stage cannot be combined with [{compound[0]}]")
        kwargs["lumped_stage"] = build_section("lumped_stage", table["lumped_stage"])
    cfg = GearboxConfig(**kwargs)
    if cfg.lumped_stage is None:
        _check_error_names(cfg)
    return cfg


def member_names(cfg: GearboxConfig) -> dict[str, list[str]]:
    """Names of the compound train's gears, planets and meshes (as the train builder makes them)."""
    p = [f"p{i}" for i in range(1, cfg.differential.n_planets + 1)]
    m = [f"m{i}" for i in range(1, cfg.encased.n_planets + 1)]
    meshes = [f"{k}{q}" for k in "sr" for q in p] + [f"{k}{q}" for k in "sr" for q in m]   # sun, ring meshes
    return {"gears": ["s1", *p, "r1", "s2", *m, "r2"], "planets": p + m, "meshes": meshes}


def _check_error_names(cfg: GearboxConfig) -> None:
    names = member_names(cfg)
    e = cfg.errors
    for table, kind, one in (("eccentricity_values", "gears", "gear"), ("eccentricity_phases", "gears", "gear"),
                             ("pin_errors_tangential", "planets", "planet"), ("pin_errors_radial", "planets", "planet"),
                             ("te_amplitudes", "meshes", "mesh"), ("te_phases", "meshes", "mesh")):
        bad = [k for k in getattr(e, table) if k not in names[kind]]
        if bad:
            raise ConfigError(f"errors.{table}.{bad[0]}: no {one} of that name; {kind}: {', '.join(names[kind])}")


def default_toml_text() -> str:
    return resources.files("mbs").joinpath("data/default.toml").read_text()


def load(path: str | Path | None = None) -> GearboxConfig:
    """Load a config file; ``None`` gives the embedded default (the paper's gearbox).

    A user file is applied on top of the embedded default, so it needs to hold
    only what differs.
    """
    base = tomllib.loads(default_toml_text())
    if path is None:
        return from_dict(base)
    user = read_toml(path, "config")
    if "lumped_stage" in user:
        return from_dict(user)
    return from_dict(_merge(base, user))


def read_toml(path, field: str) -> dict:
    """A gearbox TOML file as a dict (a relative ``case.file`` in it made absolute against the file's folder);
    a missing file or bad TOML is a one-line ConfigError naming ``field``."""
    p = Path(path)
    return anchor_case_file(parse_toml(read_text_file(p, field), f"{field}: {p.name}"), p.parent)


def anchor_path(value, base_dir: Path):
    """A relative path string ``value`` made absolute against ``base_dir`` (the folder of the file that names it,
    not the current directory); anything else unchanged."""
    if isinstance(value, str) and value.strip() and not Path(value).expanduser().is_absolute():
        return os.path.abspath(Path(base_dir) / value)
    return value


#: [case] fields that name files: relative to the file that names them
CASE_PATHS = ("file", "mesh")


def anchor_case_file(table: dict, base_dir: Path) -> dict:
    """``table`` with its ``[case] file`` and ``mesh`` anchored at ``base_dir`` (:func:`anchor_path`)."""
    case = table.get("case") if isinstance(table, dict) else None
    if isinstance(case, dict) and any(k in case for k in CASE_PATHS):
        return {**table, "case": {**case, **{k: anchor_path(case[k], base_dir) for k in CASE_PATHS if k in case}}}
    return table


def loads(text: str) -> GearboxConfig:
    """Like :func:`load` from a TOML string."""
    base = tomllib.loads(default_toml_text())
    user = parse_toml(text, "config")
    if "lumped_stage" in user:
        return from_dict(user)
    return from_dict(_merge(base, user))


def _merge(base: dict, user: dict) -> dict:
    out = dict(base)
    for k, v in user.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k not in ("bearing_coefficients",):
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out
