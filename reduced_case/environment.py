"""The environment variables of the reduced case, checked in one call before a command starts.

``MARINE_GEARBOX_CACHE`` (a folder, see :func:`cache_path`) and the variables of the sparse algebra
(:mod:`reduced_case.linalg.environment`: factor precision, out-of-core mode, factor memory, solver,
eigen solver, sparse products).  A bad one is a one-line ConfigError naming it, before any meshing.
"""
from __future__ import annotations

from pathlib import Path

from gearbox_base.env import env_directory

from .linalg.environment import check_linalg_environment

CACHE_VARIABLE = "MARINE_GEARBOX_CACHE"


def cache_path(path=None, create: bool = True) -> Path:
    """The reduced-case cache folder: ``path``, else ``MARINE_GEARBOX_CACHE``, else ~/.cache/marine-gearbox."""
    if path:
        p = Path(path)
        if create:
            p.mkdir(parents=True, exist_ok=True)
        return p
    return env_directory(CACHE_VARIABLE, Path.home() / ".cache" / "marine-gearbox", create=create)


def check_environment() -> None:
    """Read every variable: a bad one is a one-line ConfigError naming it."""
    check_linalg_environment()
    cache_path(create=False)
