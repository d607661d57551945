"""The built Exudyn system and what running and reading it needs (:class:`ExudynModel`)."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..inertial import InertialModel
from .condensation import CaseCondensation
from .operator_table import OperatorTable


@dataclass
class ExudynModel:
    """One built Exudyn system (``SC``, ``mbs``) of ``model``; Exudyn's item numbers are kept here, under
    names, and the items themselves carry names (``gear_train_couplings``, ``time_varying_couplings``,
    ``case_superelement``, ``condensed_case``, ``node_<group>``, ``q_<group>``, ``qt_<group>``)."""

    SC: object
    mbs: object
    model: InertialModel
    node_names: list
    node_coords: list              # exudyn coordinate indices of each node (model.lay order)
    sensors: list                  # (name, coords sensor, velocities sensor, coordinate indices)
    condensed: CaseCondensation | None = None
    table: OperatorTable | None = None
    info: dict = field(default_factory=dict)
    case_object: int | None = None     # condensed case as a linear element (its force vector set per step)
    case_slice: slice | None = None    # its Exudyn ODE2 coordinates
