"""Exudyn model of the gear train in the inertial frame (built from an :class:`InertialModel`).

Items (names, not handles, in everything public):

* every member with torsion and translation: ``NodeRigidBody2D`` + ``ObjectRigidBody2D``
  (mass, polar inertia; X, Y global with the plane's H = global Z first, φ absolute); a member
  that tilts (the carrier, held at two journals): ``NodeRigidBodyRxyz`` + ``ObjectRigidBody``
  (Exudyn frame x = H, y = V, z = −X axial; ψ0, ψ1 fixed-frame tilts, ψ2 the spin), so its
  gyroscopic moments come from Exudyn's 3D rigid-body dynamics, not from the linear model's G;
* torsion-only members (floating couplings g1, f1, g2, f2): ``NodeGenericODE2`` (φ),
  their inertia in the coupling object's mass matrix;
* the case superelement (if any): ``NodeGenericODE2`` over its named DOFs; with
  ``condense_case`` (the default for generalized-α) only over the DOFs an element couples to
  the gear train (the bore Y, Z masters), see :class:`CaseCondensation`;
* ``case_superelement``: ``ObjectGenericODE2`` with the case's M, K, C on its node (the bore
  block only when condensed);
* ``gear_train_couplings``: ONE ``ObjectGenericODE2`` over all nodes with the constant stiffness
  and damping (fixed-frame meshes' mean stiffness, journal bearings with the housing as
  reference, supports, torsion springs) as sparse C++ matrices, gravity and load torques as its
  force vector;
* ``time_varying_couplings``: ONE ``ObjectGenericODE2`` over the body nodes (and the condensed
  case's bore node) carrying every time-varying term (k(t), errors), the carrier-frame elements
  (differential meshes and planet bearings, whose frames turn) and the condensed case's force on
  its bores, either as one ``forceUserFunction`` with its exact ``jacobianUserFunction``
  (``mode="force"``, needed for tooth separation) or as a linear element whose K, D, f are set
  once per step by a ``PreStepUserFunction`` (``mode="prestep"``, K and D from sparse triplets
  prepared for 64 steps at a time);
* ``condensed_case`` (prestep mode): the condensed case's force on its bores, g + H (u − u_p), as
  a linear element with the constant stiffness −H and the force vector g − H u_p set in the SAME
  prestep call, from Exudyn's u-predictor replicated there (``case_force="linear"``), so no Python
  runs inside the Newton iterations; ``case_force="user"`` keeps it as a force user function
  called every Newton iteration (the reference form).

Modules: :mod:`.bodies` (nodes and rigid bodies), :mod:`.connectors` (the coupling objects: meshes,
journal bearings, supports, the case superelement, the prestep function), :mod:`.condensation`
(the flexible case condensed inside the step), :mod:`.operator_table` (the time-varying part on
the step grid), :mod:`.sensors` (sensors and the histories read back), :mod:`.solve` (settings and
one chunk's solve), :mod:`.build` (:func:`build_exudyn`).  ``exudyn`` itself is imported inside the
functions that use it: a heavy optional dependency that only the transient needs.

Exudyn (1.13.6) with more than one solver thread and any user function gives silently wrong results
(10-900x off, from about 20 items on, measured on models of this kind), so ``numberOfThreads = 1`` is set
here (:func:`simulation_settings`) and nowhere overridden; runs are parallelised across processes.
"""
from .build import build_exudyn, case_split, initial_accelerations
from .condensation import CaseCondensation, ga_constants
from .handle import ExudynModel
from .operator_table import OperatorTable
from .sensors import read_sensors
from .solve import simulation_settings, solve_chunk

__all__ = ["CaseCondensation", "ExudynModel", "OperatorTable", "build_exudyn", "case_split", "ga_constants",
           "initial_accelerations", "read_sensors", "simulation_settings", "solve_chunk"]
