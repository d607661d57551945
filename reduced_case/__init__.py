"""Twin-layer gearbox case: geometry or mesh -> FE -> Craig-Bampton superelement on named master DOFs.

``default_case(...)`` and ``default_shells().with_isolators(...)`` are the entry points; see
:mod:`reduced_case.case_file` and :mod:`reduced_case.substructure`.  This package is the lower
layer: it imports :mod:`gearbox_base` and never :mod:`mbs`.
"""

from .superelement import CaseSuperelement  # noqa: E402,F401


def __getattr__(name):  # lazy: importing the superelement alone stays light (no gmsh, no MKL)
    if name in ("default_case", "load_superelement", "default_shells"):
        from . import case_file
        return getattr(case_file, name)
    if name == "TwinLayerCase":
        from .substructure import TwinLayerCase
        return TwinLayerCase
    if name in ("Layout", "Isolators"):
        from . import seats
        return getattr(seats, name)
    if name == "CaseGeometry":
        from .geometry import CaseGeometry
        return CaseGeometry
    raise AttributeError(f"module 'reduced_case' has no attribute {name!r}")


__all__ = ["CaseSuperelement", "default_case", "TwinLayerCase", "CaseGeometry", "Layout", "Isolators",
           "load_superelement", "default_shells"]
