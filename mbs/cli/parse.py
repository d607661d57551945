"""The one parser of command-line option strings: ranges, lists and single quantities.

Every option that takes a range or a list (``campbell --speeds``, ``isolator-map --stiffness``
and ``--counts``, ``reduce --isolator-counts``) and every option that takes a quantity
(``--mesh-size``, ``--cutoff``, ``--k-radial``, ``--settle`` ...) goes through here, so they all
accept the same forms and fail the same way: one line naming the option, what was read and the
allowed range, before any work.

Forms: ``start:stop:count`` (``count`` values, linear or log-spaced by the option), or a comma
(or space) separated list.  A bare number is in the option's display unit (r/min for speeds,
N/µm for isolator stiffness ...); a number with a unit (``"350 N/um"``) is converted.  Values
come back in SI, ascending.
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass

import numpy as np

from gearbox_base.units import ConfigError, PlausibilityWarning, read_number, to_si, without_grouping

MAX_VALUES = 1000
_BARE = re.compile(r"^[+-]?(?:[0-9][0-9,_]*\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?$|^[+-]?(?:nan|inf|infinity)$", re.I)
FORM = ", as start:stop:count or a comma list"


@dataclass(frozen=True)
class Spec:
    """How an option reads: physical kind, display unit and its SI factor, allowed range."""
    option: str
    kind: str | None = None        # gearbox_base.units kind for values written with a unit
    unit: str = ""                 # display unit of bare numbers (shown in messages)
    factor: float = 1.0            # SI value of one display unit
    lo: float | None = None        # allowed range in display units
    hi: float | None = None
    lo_open: bool = False
    integer: bool = False
    scale: str = "linear"          # spacing of start:stop:count: linear or log
    plausible: tuple | None = None  # (lo, hi, why) in display units: outside, accepted with a warning line

    def range_text(self) -> str:
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        return f"{'(' if self.lo_open else '['}{lo}, {hi}]" + (f" {self.unit}" if self.unit else "")


def _plausible(x: float, spec: Spec) -> None:
    if spec.plausible and not spec.plausible[0] <= x <= spec.plausible[1]:
        lo, hi, why = spec.plausible
        warnings.warn(f"{spec.option} = {x:g} {spec.unit} is outside the plausible range [{lo:g}, {hi:g}] {spec.unit} "
                      f"({why}); accepted", PlausibilityWarning, stacklevel=3)


SPEEDS = Spec("--speeds", "angular_velocity", "r/min", 2 * math.pi / 60, 0.0, 1e5 * 60 / (2 * math.pi), lo_open=True)
ISOLATOR_STIFFNESS = Spec("--stiffness", "stiffness", "N/µm", 1e6, 0.0, 1e6, lo_open=True, scale="log",
                          plausible=(0.1, 1e4, "rubber and wire-rope isolators, as [case] isolator_stiffness"))
ISOLATOR_COUNTS = Spec("--counts", None, "", 1.0, 3, 18, integer=True)


def _number(item: str, spec: Spec, form: str = "") -> float:
    """One value in display units (a bare number) or converted from its unit string."""
    item = without_grouping(item.strip(), spec.option)     # a comma in a number: refused with both readings
    if _BARE.match(item):          # the one strict reader of numbers: comma rule, no NaN or infinity
        return read_number(item, spec.option, f"a finite number{' in ' + spec.unit if spec.unit else ''}")
    if spec.kind is None or not any(ch.isdigit() for ch in item):     # 'a' would be read as a year
        what = "integers" if spec.integer else f"numbers in {spec.unit} or quantities with a unit" if spec.kind else "numbers"
        raise ConfigError(f"{spec.option}: cannot read {item!r}; give {what}{form}")
    try:
        return to_si(item, spec.kind, spec.option) / spec.factor
    except ConfigError as e:
        why = str(e).split(": ", 1)[-1]
        if "wrong unit" in why:
            raise ConfigError(f"{spec.option}: {why}") from None
        raise ConfigError(f"{spec.option}: cannot read {item!r}; give numbers in {spec.unit} or quantities with a "
                          f"unit{form}") from None


def _check(x: float, spec: Spec, shown: str) -> float:
    if not math.isfinite(x):
        raise ConfigError(f"{spec.option}: {shown!r} is not a finite number")
    if spec.integer and not float(x).is_integer():
        raise ConfigError(f"{spec.option}: {shown.strip()} is not an integer; allowed integers in {spec.range_text()}")
    below = spec.lo is not None and (x < spec.lo or (spec.lo_open and x <= spec.lo))
    if below or (spec.hi is not None and x > spec.hi):
        raise ConfigError(f"{spec.option}: {x:g}{' ' + spec.unit if spec.unit else ''} is out of range, "
                          f"allowed {spec.range_text()}")
    _plausible(x, spec)
    return x


def _count(text: str, spec: Spec, whole: str) -> int:
    try:
        n = float(text)
    except ValueError:
        n = float("nan")
    if not (n.is_integer() and 1 <= n <= MAX_VALUES):
        raise ConfigError(f"{spec.option}: the count in {whole!r} must be an integer in [1, {MAX_VALUES}], got {text.strip()!r}")
    return int(n)


def parse_values(text: str, spec: Spec) -> np.ndarray:
    """``start:stop:count`` or ``a,b,c`` -> ascending SI values (see the module docstring)."""
    whole = str(text).strip()
    if not whole:
        raise ConfigError(f"{spec.option}: empty; write start:stop:count or a comma list"
                          + (f" in {spec.unit}" if spec.unit else ""))
    if ":" in whole:
        parts = whole.split(":")
        if len(parts) != 3:
            raise ConfigError(f"{spec.option}: {whole!r} has {len(parts)} parts; write start:stop:count, e.g. 10:800:12")
        a, b = (_check(_number(p, spec, FORM), spec, p) for p in parts[:2])
        n = _count(parts[2], spec, whole)
        if n > 1 and not a < b:
            raise ConfigError(f"{spec.option}: in {whole!r} start must be below stop")
        if n == 1 and a != b:
            raise ConfigError(f"{spec.option}: {whole!r} asks for one value between two different ends; give a count >= 2")
        vals = (np.geomspace(a, b, n) if spec.scale == "log" else np.linspace(a, b, n)) if n > 1 else np.array([a])
        if spec.integer:
            vals = np.round(vals)
            if len(np.unique(vals)) != n:
                raise ConfigError(f"{spec.option}: {whole!r} gives repeated integers; at most {int(b - a + 1)} values fit")
    else:
        items = [s for s in whole.replace(",", " ").split() if s] if spec.kind is None else \
            [s for s in whole.split(",") if s.strip()]
        if not items:
            raise ConfigError(f"{spec.option}: {whole!r} holds no values")
        if len(items) > MAX_VALUES:
            raise ConfigError(f"{spec.option}: {len(items)} values, at most {MAX_VALUES}")
        vals = np.array([_check(_number(s, spec, FORM), spec, s) for s in items])
        u, cnt = np.unique(vals, return_counts=True)
        if (cnt > 1).any():
            raise ConfigError(f"{spec.option}: {u[cnt > 1][0]:g} is given twice")
        vals = np.sort(vals)
    return vals * spec.factor


def parse_quantity(text, spec: Spec) -> float:
    """One value (bare number in the display unit, or a quantity string) -> SI, range-checked."""
    shown = str(text).strip()
    if not shown:
        raise ConfigError(f"{spec.option}: empty; give a number" + (f" in {spec.unit}" if spec.unit else ""))
    return _check(_number(shown, spec), spec, shown) * spec.factor


def parse_count(value: int | None, spec: Spec) -> int | None:
    """An integer option (typer has made it an int) checked against the range."""
    if value is None:
        return None
    _check(float(value), spec, str(value))
    return int(value)


def parse_choice(value, option: str, choices: tuple[str, ...]):
    if value is not None and value not in choices:
        raise ConfigError(f"{option}: {value!r} is not allowed, choose {', '.join(choices[:-1])} or {choices[-1]}")
    return value
