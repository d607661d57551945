"""The environment variables of the sparse algebra, each read and checked here.

``REDUCED_CASE_FACTOR_PRECISION`` (auto | single | double), ``REDUCED_CASE_OUT_OF_CORE`` (auto | always |
never), ``REDUCED_CASE_FACTOR_MEMORY_GB`` (> 0), ``REDUCED_CASE_SOLVER`` (pardiso | splu; default by size),
``REDUCED_CASE_EIGEN`` (block | arpack) and ``REDUCED_CASE_SPMM`` (mkl | threads): a bad value is a one-line
ConfigError naming the variable (:mod:`reduced_case.environment` checks them all before a reduction starts).
"""
from __future__ import annotations

from gearbox_base.env import env_choice, env_number

CHOICES = {"REDUCED_CASE_FACTOR_PRECISION": (("auto", "single", "double"), "auto"),
           "REDUCED_CASE_OUT_OF_CORE": (("auto", "always", "never"), "auto"),
           "REDUCED_CASE_SOLVER": (("pardiso", "splu"), ""),
           "REDUCED_CASE_EIGEN": (("block", "arpack"), "block"),
           "REDUCED_CASE_SPMM": (("mkl", "threads"), "mkl")}


def choice(name: str) -> str:
    """The value of one of the :data:`CHOICES` variables (its default when unset)."""
    choices, default = CHOICES[name]
    return env_choice(name, choices, default)


def factor_memory_gb() -> float | None:
    """``REDUCED_CASE_FACTOR_MEMORY_GB`` [GB], None when unset."""
    return env_number("REDUCED_CASE_FACTOR_MEMORY_GB", None, 0.0, None, lo_open=True, unit="GB")


def check_linalg_environment() -> None:
    for name in CHOICES:
        choice(name)
    factor_memory_gb()
