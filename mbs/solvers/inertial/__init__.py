"""The gear train in the inertial frame, from the same data as the linear system (numpy only).

:mod:`.model` (:class:`InertialModel`: coordinates, the map to the linear DOFs, the time-varying
force), :mod:`.batched` (that force batched over many instants), :mod:`.layout` (where each body's
coordinates sit, the elements), :mod:`.assembly` (:func:`build_inertial_model`).
"""
from .assembly import build_inertial_model
from .model import InertialModel

__all__ = ["InertialModel", "build_inertial_model"]
