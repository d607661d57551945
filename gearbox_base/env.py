"""Environment variables read like every other input.

A variable that is set is parsed by the same strict reader as the options and the files
(:func:`gearbox_base.units.read_number`: a point as the decimal separator, no NaN or infinity) and
checked against its range or choices; anything else is a one-line :class:`ConfigError` naming the
variable, never a silent fallback to the default.  An unset or empty variable takes the default.
"""
from __future__ import annotations

import errno
import os
from pathlib import Path

from .units import ConfigError, read_number

__all__ = ["env_number", "env_choice", "env_directory", "memory_limit_bytes", "size_text"]


def _raw(name: str) -> str | None:
    v = os.environ.get(name)
    return v if v is not None and v.strip() else None


def env_number(name: str, default: float | None, lo: float | None = None, hi: float | None = None,
               lo_open: bool = False, unit: str = "") -> float | None:
    """The number in variable ``name`` (``default`` when unset), within [lo, hi] (``lo_open``: lo excluded);
    ``unit`` names what it counts (e.g. "GB") in the message."""
    v = _raw(name)
    if v is None:
        return default
    u = f" {unit}" if unit else ""
    lo_t = "" if lo is None else f"{'>' if lo_open else '>='} {lo:g}{u}"
    hi_t = "" if hi is None else f"<= {hi:g}{u}"
    allowed = "a finite number" + (f" {lo_t}" if lo_t else "") + (f" and {hi_t}" if lo_t and hi_t else f" {hi_t}" if hi_t else "")
    x = read_number(v, name, allowed)
    if (lo is not None and (x < lo or (lo_open and x <= lo))) or (hi is not None and x > hi):
        raise ConfigError(f"{name}: {v.strip()!r} is out of range; allowed {allowed}")
    return x


def env_choice(name: str, choices: tuple[str, ...], default: str) -> str:
    """The value of variable ``name`` if it is one of ``choices`` (``default`` when unset)."""
    v = _raw(name)
    if v is None:
        return default
    if v.strip() not in choices:
        raise ConfigError(f"{name}: {v!r} is not allowed; choose {', '.join(choices[:-1])} or {choices[-1]}")
    return v.strip()


def env_directory(name: str, default: Path, create: bool = True) -> Path:
    """The folder named by variable ``name`` (``default`` when unset), created if missing; a file, a dangling
    symlink, a symlink loop or a place that cannot be created is a one-line error naming the variable."""
    v = _raw(name)
    p = Path(v).expanduser() if v is not None else Path(default)
    who = repr(str(p)) if v is not None else f"{str(p)!r} (its default)"
    try:
        st_ok = p.is_dir()
    except OSError as e:
        raise ConfigError(f"{name}: {who} cannot be used: {e.strerror}") from None
    if st_ok:
        return p
    if p.is_symlink():
        try:
            os.stat(p)
        except OSError as e:
            why = "is a symlink loop" if e.errno == errno.ELOOP else f"is a symlink to {os.readlink(p)!r}, which does not exist"
            raise ConfigError(f"{name}: {who} {why}; point it at a folder") from None
    if p.exists():
        raise ConfigError(f"{name}: {who} is a file, not a folder; point it at a folder (or unset it)")
    if create:
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise ConfigError(f"{name}: cannot create the folder {who}: {e.strerror}") from None
    return p


def memory_limit_bytes() -> float:
    """The memory a run may take [B]: ``GEARBOX_MEMORY_LIMIT_GB`` (> 0) if set, else the memory available now
    (``MemAvailable``)."""
    limit = env_number("GEARBOX_MEMORY_LIMIT_GB", None, 0.0, None, lo_open=True, unit="GB")
    if limit is not None:
        return limit * 1e9
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


def size_text(b: float) -> str:
    """A size in GB, or in MB where GB would read 0.0, or in kB below 0.1 MB ("0.0 GB" tells nothing)."""
    if b >= 1e13:
        return f"{b / 1e9:.3g} GB"
    if b >= 0.1e9:
        return f"{b / 1e9:.1f} GB"
    if b >= 0.1e6:
        return f"{b / 1e6:.1f} MB"
    return f"{b / 1e3:.0f} kB"
