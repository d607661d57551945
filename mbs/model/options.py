"""Declared, validated options (in the spirit of OpenMDAO's ``declare``).

A config section is a frozen dataclass whose fields carry an :func:`option`
declaration: physical kind (for unit parsing), allowed range and a one-line
doc with the unit.  :func:`build` turns a TOML table into such a dataclass,
raising :class:`~gearbox_base.units.ConfigError` with one line naming the dotted field
for unknown keys, wrong types, wrong units, NaN or out-of-range values.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import typing
import warnings
from typing import Any

from gearbox_base.units import SI_UNITS, ConfigError, PlausibilityWarning, to_si


def option(default, kind: str | None = None, lo: float | None = None, hi: float | None = None,
           doc: str = "", lo_open: bool = False, choices: tuple | None = None, integer: bool = False,
           plausible: tuple[float, float, str] | None = None):
    """Declare a config field.

    Parameters
    ----------
    default : value in SI (or a default_factory callable for nested sections; a dict declares a table of
        named values, e.g. one per gear, each converted and range-checked like a scalar of ``kind``)
    kind : physical dimension for unit strings (see :data:`gearbox_base.units.SI_UNITS`), None for non-physical
    lo, hi : allowed closed range (``lo_open`` makes the lower bound strict)
    choices : allowed values for string options
    integer : the value must be an integer
    plausible : (lo, hi, why) SI range of physically plausible values; outside it (but inside the allowed
        range) the value is accepted with a :class:`~gearbox_base.units.PlausibilityWarning`
    """
    meta = dict(kind=kind, lo=lo, hi=hi, doc=doc, lo_open=lo_open, choices=choices, integer=integer,
                plausible=plausible)
    if isinstance(default, dict):       # a table of named values, each checked like a scalar option
        return dataclasses.field(default_factory=lambda d=dict(default): dict(d), metadata=meta)
    if callable(default) and not isinstance(default, (int, float, str)):
        return dataclasses.field(default_factory=default, metadata=meta)
    if isinstance(default, (list, tuple)):
        return dataclasses.field(default_factory=lambda d=tuple(default): d, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _check_number(x: float, meta: dict, path: str) -> float:
    if meta.get("integer"):
        if isinstance(x, float) and not x.is_integer():
            raise ConfigError(f"{path}: must be an integer, got {x}")
        x = int(x)
    lo, hi = meta.get("lo"), meta.get("hi")
    unit = SI_UNITS.get(meta.get("kind") or "", "")
    u = f" {unit}" if unit else ""
    rng = f"[{f'{lo:g}' if lo is not None else '-inf'}, {f'{hi:g}' if hi is not None else 'inf'}]{u}"
    if meta.get("lo_open") and lo is not None:
        rng = "(" + rng[1:]
    if lo is not None and (x < lo or (meta.get("lo_open") and x <= lo)):
        raise ConfigError(f"{path}: {x:g}{u} is out of range, allowed {rng}")
    if hi is not None and x > hi:
        raise ConfigError(f"{path}: {x:g}{u} is out of range, allowed {rng}")
    plaus = meta.get("plausible")
    if plaus and not plaus[0] <= x <= plaus[1]:
        warnings.warn(f"{path} = {x:g}{u} is outside the plausible range [{plaus[0]:g}, {plaus[1]:g}]{u} "
                      f"({plaus[2]}); accepted", PlausibilityWarning, stacklevel=2)
    return x


def _convert(value: Any, ftype, meta: dict, path: str):
    origin = typing.get_origin(ftype)
    if dataclasses.is_dataclass(ftype):
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a table of settings, got {type(value).__name__}")
        return build(ftype, value, path)
    if origin is dict or ftype is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a table of named values like {{ s1 = \"4 um\" }}, "
                              f"got {type(value).__name__}")
        return {str(k): _scalar(v, meta, f"{path}.{k}") for k, v in value.items()}
    if origin is tuple or ftype is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__}")
        return tuple(_scalar(v, meta, f"{path}[{i}]") for i, v in enumerate(value))
    if ftype is str or meta.get("choices"):
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {type(value).__name__}")
        ch = meta.get("choices")
        if ch and value not in ch:
            raise ConfigError(f"{path}: {value!r} is not allowed, choose one of {', '.join(map(str, ch))}")
        return value
    if ftype is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    return _scalar(value, meta, path)


def _scalar(value, meta: dict, path: str):
    kind = meta.get("kind") or "dimensionless"
    if meta.get("integer") and isinstance(value, str):
        raise ConfigError(f"{path}: expected an integer, got {value!r}")
    x = to_si(value, kind, path)
    return _check_number(x, meta, path)


@functools.lru_cache(maxsize=None)
def _schema(cls) -> tuple[dict, dict]:
    """(type hints, fields by name) of a section class: resolving the hints is most of the cost of a build."""
    return typing.get_type_hints(cls), {f.name: f for f in dataclasses.fields(cls)}


def _converted(cls, table: dict, path: str) -> dict:
    hints, fields = _schema(cls)
    unknown = set(table) - set(fields)
    if unknown:
        name = sorted(unknown)[0]
        where = f"{path}.{name}" if path else name
        raise ConfigError(f"{where}: unknown setting; allowed here: {', '.join(sorted(fields))}")
    return {name: _convert(value, hints[name], dict(fields[name].metadata), f"{path}.{name}" if path else name)
            for name, value in table.items()}


def build(cls, table: dict, path: str = ""):
    """Instantiate dataclass ``cls`` from a TOML ``table`` (missing keys take defaults)."""
    return _validated(cls(**_converted(cls, table, path)), path)


def rebuild(obj, table: dict, path: str = ""):
    """``obj`` (a built section) with the fields of ``table`` converted and replaced, checked like :func:`build`
    (what ``build`` gives for obj's own table with ``table`` laid over it, converting only ``table``)."""
    return replaced(obj, _converted(type(obj), table, path), path)


def _validated(obj, path: str):
    check = getattr(obj, "validate", None)
    if check is not None:
        check(path)
    return obj


def to_table(obj) -> dict:
    """Dataclass -> plain nested dict of SI values (for provenance and resolved-config output)."""
    return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}


def plain(v):
    """One field's value as :func:`to_table` writes it (a section as a table, a tuple as a list ...)."""
    if dataclasses.is_dataclass(v):
        return to_table(v)
    if isinstance(v, tuple):
        return list(v)
    if isinstance(v, dict):
        return dict(v)
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return v


def convert_field(cls, name: str, value, path: str):
    """Field ``name`` of section class ``cls`` converted from ``value`` as :func:`build` does (``path``: the
    section's dotted name, for messages)."""
    return _converted(cls, {name: value}, path)[name]


def replaced(obj, converted: dict, path: str = ""):
    """``obj`` with the already converted fields ``converted`` replaced, checked like :func:`build`."""
    return _validated(dataclasses.replace(obj, **converted), path)


# ----------------------------------------------------------------- study files (sweep, optimize, montecarlo)
def known_tables(table: dict, allowed: tuple, what: str) -> None:
    """A one-line ConfigError for the first table of ``table`` that ``allowed`` does not name; ``what`` says
    what the file is ("a sweep file")."""
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ConfigError(f"{unknown[0]}: unknown table of {what}; allowed: {', '.join(allowed)}")


def settings_table(t, where: str, allowed) -> dict:
    """``t`` if it is a table whose keys are all in ``allowed``, else a one-line ConfigError at ``where``."""
    if not isinstance(t, dict):
        raise ConfigError(f"{where}: expected a table")
    bad = sorted(set(t) - set(allowed))
    if bad:
        raise ConfigError(f"{where}.{bad[0]}: unknown setting; allowed here: {', '.join(allowed)}")
    return t


def integer_at_least(value, where: str, lo: int = 1) -> int:
    """``value`` if it is an integer >= ``lo`` (not a bool), else a one-line ConfigError at ``where``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise ConfigError(f"{where}: expected an integer >= {lo}, got {value!r}")
    return value


def seed_value(value, where: str, bits: int = 64) -> int:
    """A random seed: an integer in [0, 2**bits - 1] (the range numpy's generators and the NetCDF attribute take;
    pymoo's legacy seeding takes 32 bits), else a one-line ConfigError at ``where`` before any work."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2 ** bits:
        raise ConfigError(f"{where}: expected an integer in [0, 2**{bits} - 1 = {2 ** bits - 1}], got {value!r}")
    return value
