"""Unit handling at the edges of the program.

Inside the program every number is SI (m, kg, s, N, rad, Pa·s ...).  Users may
write explicit unit strings in TOML files and on the command line, e.g.
``"350 N/um"``, ``"3000 rpm"``, ``"20 deg"``; :func:`to_si` turns them into SI
floats after checking the dimension.  A bare number is taken as already SI.

Numbers are read strictly, the same way in every file, option and environment variable
(:func:`read_number`): the decimal separator is a point; a comma inside a number is refused with
both readings ("120,5 mm": write 120.5 mm, not 1205 mm), except an unambiguous thousands grouping
with two or more commas ("1,000,000"), which is accepted with an :class:`InputWarning`; NaN and
infinity are refused.
"""
from __future__ import annotations

import math
import re
import warnings
from functools import lru_cache

import pint

__all__ = ["ConfigError", "InputWarning", "PlausibilityWarning", "SI_UNITS", "finite_positive", "read_number",
           "to_si", "without_grouping"]


class ConfigError(ValueError):
    """A bad user input.  The message is one line naming the field."""


class InputWarning(UserWarning):
    """An accepted input read in a way its writer should know (one line naming the field and the reading)."""


class PlausibilityWarning(InputWarning):
    """An accepted input outside the physically plausible range.  The message is one line naming the
    field, the value and the plausible range."""


@lru_cache(maxsize=1)
def _registry() -> pint.UnitRegistry:
    ureg = pint.UnitRegistry()
    ureg.define("rpm = revolution / minute = r_per_min")
    return ureg


# Expected dimension name -> SI unit string.
SI_UNITS: dict[str, str] = {
    "length": "m",
    "mass": "kg",
    "time": "s",
    "frequency": "Hz",
    "angle": "rad",
    "angular_velocity": "rad/s",
    "force": "N",
    "torque": "N*m",
    "stiffness": "N/m",
    "torsional_stiffness": "N*m/rad",
    "damping": "N*s/m",
    "torsional_damping": "N*m*s/rad",
    "density": "kg/m**3",
    "pressure": "Pa",
    "viscosity": "Pa*s",
    "kinematic_viscosity": "m**2/s",
    "temperature": "degC",
    "acceleration": "m/s**2",
    "inertia": "kg*m**2",
    "stiffness_per_width": "N/m**2",
    "dimensionless": "",
}


def to_si(value, kind: str, field: str) -> float:
    """Convert ``value`` (number or unit string) to an SI float of dimension ``kind``.

    Parameters
    ----------
    value : float | int | str
        A number (taken as SI), a bare number as text (also SI) or a string such as ``"350 N/um"``.
    kind : str
        A key of :data:`SI_UNITS`, the expected physical dimension.
    field : str
        Dotted name of the config field, used in error messages.
    """
    if isinstance(value, bool):
        raise ConfigError(f"{field}: expected a number or a quantity string, got a boolean")
    if isinstance(value, (int, float)):
        x = float(value)
    elif isinstance(value, str):
        text = without_grouping(value, field)
        # a bare number in text (e.g. from the command line) is SI, like a number
        x = float(text) if _is_number(text.strip()) else _parse(text, kind, field)
    else:
        raise ConfigError(f"{field}: expected a number or a quantity string like '350 N/um', got {type(value).__name__}")
    if not math.isfinite(x):
        raise ConfigError(f"{field}: must be a finite number, got {value!r}")
    return x


_ANGLE_WORDS = ("rad", "rev", "rpm", "r_per_min", "deg", "turn", "cycle")


def _parse(text: str, kind: str, field: str) -> float:
    ureg = _registry()
    try:
        parts = text.strip().split(None, 1)
        if len(parts) == 2 and _is_number(parts[0]):
            q = ureg.Quantity(float(parts[0]), parts[1])  # offset units (degC) need this form
        else:
            q = ureg.Quantity(text.strip())
    except Exception:
        raise ConfigError(f"{field}: cannot read {text!r} as a quantity (write e.g. '350 N/um')") from None
    target = SI_UNITS[kind]
    if kind == "temperature":
        try:
            return float(q.to("degC").magnitude)
        except Exception:
            raise ConfigError(f"{field}: {text!r} is not a temperature") from None
    if not isinstance(q, pint.Quantity):  # plain number inside a string
        return float(q)
    try:
        if kind == "dimensionless":
            return float(q.to("dimensionless").magnitude)
        if kind in ("angular_velocity", "frequency"):
            # pint treats rad and rev as dimensionless, so "50 Hz" -> rad/s would give 50.
            # Decide by the unit's name whether the user wrote an angle per time or cycles per time.
            angular = any(t in str(q.units) for t in _ANGLE_WORDS)
            per_s = float(q.to("1/s").magnitude)  # rad/s if angular, cycles/s otherwise
            if kind == "angular_velocity":
                return per_s if angular else 2.0 * math.pi * per_s
            return per_s / (2.0 * math.pi) if angular else per_s
        return float(q.to(target).magnitude)
    except pint.DimensionalityError:
        raise ConfigError(f"{field}: {text!r} has the wrong unit, expected a {kind.replace('_', ' ')} (SI: {target or '1'})") from None


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


# a number at the start of a text, commas and points allowed, then the rest (the unit)
_LEADING = re.compile(r"^(?P<sign>\s*[+-]?)(?P<num>[0-9][0-9,]*(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)(?P<rest>.*)$", re.S)
_GROUPED = re.compile(r"^[0-9]{1,3}(?:,[0-9]{3}){2,}(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?$")


def without_grouping(text: str, field: str) -> str:
    """``text`` with the commas of an unambiguous thousands grouping removed (said with an :class:`InputWarning`);
    any other comma in a number is a :class:`ConfigError` showing both readings."""
    if not re.search(r"[0-9],[0-9]", text):
        return text
    m = _LEADING.match(text)
    if m is None or "," not in m["num"] or re.search(r"[0-9],[0-9]", m["rest"]):
        raise ConfigError(f"{field}: cannot read {text.strip()!r}: a comma inside a number; write it without "
                          "commas, with a point as the decimal separator")
    num, rest = m["num"], m["rest"]
    plain = num.replace(",", "")
    if _GROUPED.match(num):
        warnings.warn(f"{field}: {text.strip()!r} read as {m['sign'].strip()}{plain}{rest} (the commas taken as "
                      "thousands separators)", InputWarning, stacklevel=3)
        return m["sign"] + plain + rest
    head, _, tail = num.partition(",")
    decimal = f"{head}.{tail}" if "," not in tail and "." not in tail else None
    shown = f"{m['sign'].strip()}{{}}{rest}"
    if decimal is None:
        raise ConfigError(f"{field}: cannot read {text.strip()!r}: a comma inside a number (neither a decimal "
                          f"comma nor thousands grouped by threes); write e.g. {shown.format(plain)!r}")
    if re.fullmatch(r"[0-9]{1,3}(?:,[0-9]{3})", num.split(".")[0]) and "." not in num:
        raise ConfigError(f"{field}: {text.strip()!r} is ambiguous: write {shown.format(decimal)} (decimal comma) or "
                          f"{shown.format(plain)} (thousands); the decimal separator is a point")
    raise ConfigError(f"{field}: {text.strip()!r}: write {shown.format(decimal)} (the decimal separator is a point; "
                      f"read with the comma as thousands separator it would be {shown.format(plain)})")


def read_number(text, field: str, allowed: str = "a finite number") -> float:
    """A bare number written as text (an environment variable, an option) read strictly: the comma rule of
    the module docstring, NaN and infinity refused; a one-line :class:`ConfigError` naming ``field`` and
    what is ``allowed`` otherwise."""
    if isinstance(text, bool):
        raise ConfigError(f"{field}: expected {allowed}, got a boolean")
    if isinstance(text, (int, float)):
        x = float(text)
    else:
        s = without_grouping(str(text), field).strip()
        try:
            x = float(s.replace("_", "#"))      # no digit separators other than the grouping commas
        except ValueError:
            raise ConfigError(f"{field}: cannot read {str(text)!r} as a number; expected {allowed}") from None
    if not math.isfinite(x):
        raise ConfigError(f"{field}: must be {allowed}, got {str(text)!r}")
    return x


def finite_positive(value, name: str, allowed: str) -> float:
    """``value`` as a finite float > 0, else a one-line :class:`ConfigError` naming ``name`` and what is
    ``allowed`` (e.g. "a finite number > 0 Pa*s")."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected {allowed}, got {value!r}") from None
    if not math.isfinite(x) or x <= 0.0:
        raise ConfigError(f"{name}: must be {allowed}, got {value!r}")
    return x
