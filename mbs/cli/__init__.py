"""``gearbox`` command line: parse, call the library, write files.  Nothing more.

Errors in the input are reported as one line naming the field and the allowed
range (exit code 2) and nothing is written to ``--out``.

The app and what the commands share live in :mod:`mbs.cli.app`; each command module registers its
commands on it when imported, in the order ``gearbox --help`` lists them.  The commands import the
library (model, solvers, reduced case, dask) inside their bodies on purpose: ``gearbox --help`` and a
one-line input error answer without loading it.
"""
from __future__ import annotations

import os
import sys

# the command writes figures to files and never shows one: a non-interactive backend unless the user
# chose another (the library itself never chooses)
os.environ.setdefault("MPLBACKEND", "Agg")

from . import analyses  # noqa: F401  (run, modes, info, check, campbell, isolator-map)
from . import reduce  # noqa: F401  (reduce, cache)
from . import sweep  # noqa: F401  (sweep)
from . import transient  # noqa: F401  (transient, compare)
from . import montecarlo  # noqa: F401  (montecarlo)
from . import optimize  # noqa: F401  (optimize)
from . import reproduce  # noqa: F401  (reproduce)
from .app import app

__all__ = ["app", "main"]


def main():  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
