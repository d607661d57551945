"""The Exudyn nodes and bodies of the gear train and of the case (one node per layout group)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..inertial import InertialModel


@dataclass
class Nodes:
    """The Exudyn nodes in layout order: their numbers, group names and model coordinate indices, and
    the mass matrix left for the coupling objects (the rigid bodies' own blocks removed)."""

    numbers: list
    names: list
    coords: list
    remaining_mass: np.ndarray


def add_nodes(mbs, model: InertialModel, qe0: np.ndarray, ve0: np.ndarray, case_coords=None) -> Nodes:
    """One node per layout group: a planar rigid body (``NodeRigidBody2D`` + ``ObjectRigidBody2D``), a
    tilting rigid body (``NodeRigidBodyRxyz`` + ``ObjectRigidBody``) or a ``NodeGenericODE2`` (torsion-only
    members and the case, whose inertia the coupling objects carry).  ``case_coords``: the model indices
    the case node keeps when the case is condensed (None: all of them)."""
    from exudyn.itemInterface import (NodeGenericODE2, NodeRigidBody2D, NodeRigidBodyRxyz, ObjectRigidBody,
                                      ObjectRigidBody2D, VNodeRigidBody2D, VNodeRigidBodyRxyz, VObjectRigidBody,
                                      VObjectRigidBody2D)
    ref = model.lay.ref
    nodes, names, coords = [], [], []
    Mc = model.Me.copy()
    for name, kind, idx, _lin in model.lay.groups:
        if name == "case" and case_coords is not None:
            idx = list(case_coords)
        if kind == "rigid2d":
            n = mbs.AddNode(NodeRigidBody2D(name=f"node_{name}", referenceCoordinates=list(ref[idx]),
                                            initialCoordinates=list(qe0[idx]), initialVelocities=list(ve0[idx]),
                                            visualization=VNodeRigidBody2D(show=False)))
            body = model.system.train.body(name)
            mbs.AddObject(ObjectRigidBody2D(name=f"body_{name}", nodeNumber=n, mass=body.mass,
                                            inertia=body.inertia, visualization=VObjectRigidBody2D(show=False)))
            Mc[np.ix_(idx, idx)] = 0.0
        elif kind == "rigid3d":
            # Tait-Bryan x-y-z with the spin last: ψ0, ψ1 are fixed-frame tilts about H, V (small), ψ2 the spin;
            # Exudyn's rigid-body dynamics then supply the gyroscopic moments the linear model writes as G, Kω
            n = mbs.AddNode(NodeRigidBodyRxyz(name=f"node_{name}", referenceCoordinates=list(ref[idx]),
                                              initialCoordinates=list(qe0[idx]), initialVelocities=list(ve0[idx]),
                                              visualization=VNodeRigidBodyRxyz(show=False)))
            body = model.system.train.body(name)
            Id = body.inertia_transverse
            mbs.AddObject(ObjectRigidBody(name=f"body_{name}", nodeNumber=n, mass=body.mass,
                                          inertia=[Id, Id, body.inertia, 0.0, 0.0, 0.0],
                                          visualization=VObjectRigidBody(show=False)))
            Mc[np.ix_(idx, idx)] = 0.0
        else:
            n = mbs.AddNode(NodeGenericODE2(name=f"node_{name}", referenceCoordinates=list(ref[idx]),
                                            initialCoordinates=list(qe0[idx]), initialCoordinates_t=list(ve0[idx]),
                                            numberOfODE2Coordinates=len(idx)))
        nodes.append(n)
        names.append(name)
        coords.append(list(idx))
    return Nodes(nodes, names, coords, Mc)
