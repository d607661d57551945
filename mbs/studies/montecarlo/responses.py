"""Unit responses: one steady state per error degree of freedom, as time histories on the window.

Each is a plain job (picklable dict in, arrays out) so that the executor of ``gearbox sweep`` runs
them.  The film coefficients of every unit, and of every direct solve, are those of the error-free
gearbox at its static loads (``loads``): the Monte Carlo is the linearisation about the nominal
gearbox, in which every steady-state solver is exactly linear in the errors.  The error-free
response (unit 0) carries the loads and the weights; a unit response carries only its own error
(torques, gravity and centrifugal loads removed), so the sum is the response of the sample.

The histories are post-processed by the program's one results code (:mod:`mbs.post.results`), so
each is exactly what ``gearbox run`` would compute from that response: mesh forces (Eq. 14),
bearing forces (global frame, by the coupling law) and the foundation force.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..sweep.threads import single_thread
from ... import api
from ...model.config import from_dict
from ...post.results import bearing_forces, foundation_force, mesh_forces
from ...solvers.exact import run_periodic
from ...model.system import assemble
from ...model.train import build_train


def nominal_loads(system) -> dict:
    """Static bearing loads [N] the film coefficients of ``system`` were computed at (JSON-native)."""
    return {b.name: [float(x) for x in b.info["load_N"]] for b in system.bearings if "load_N" in b.info}


def build_at_loads(cfg, loads: dict, case=None, loaded: bool = True):
    """The linear system of ``cfg`` with the film coefficients at ``loads``; ``loaded=False`` drops the
    torques, the weights and the centrifugal loads (a unit error's response alone)."""
    case = api.load_case(cfg) if case is None else case
    train = build_train(cfg, case, {k: np.asarray(v, float) for k, v in loads.items()}, theory=cfg.bearings.theory)
    if not loaded:
        train = dataclasses.replace(train, loads=[], gravity=0.0, centrifugal=False)
    return assemble(train)


def solve(system, cfg, solver: str):
    """The steady-state :class:`~mbs.solvers.response.Response` on the config's window."""
    grid = dict(n_periods=cfg.solver.n_mesh_periods, samples_per_period=cfg.solver.samples_per_period)
    if solver == "fourier":
        from ...solvers.fourier import run_fourier
        return run_fourier(system, **grid)
    return run_periodic(system, **grid, tol=cfg.solver.exact_tolerance, prune=cfg.solver.exact_tolerance)


def histories(resp) -> dict:
    """Mesh forces (meshes, T), bearing forces (bearings, 2, T) and foundation force (2, T) [N]."""
    mf = mesh_forces(resp)
    bf = bearing_forces(resp)
    fnd = foundation_force(resp, bf)[0]
    return {"mesh": np.array([mf[m.name] for m in resp.system.meshes]),
            "bearing": np.array([bf[b] for b in bf]),
            "foundation": None if fnd is None else np.asarray(fnd)}


def layout(system, resp) -> dict:
    """Names and time grid of the histories (JSON-native; bearings in the order of
    :func:`mbs.post.results.bearing_forces`)."""
    return {"t": resp.kinematic_time.tolist(),
            "meshes": [{"name": m.name, "stage": m.stage, "kind": m.kind, "planet": m.planet, "f_mesh": m.f_mesh}
                       for m in system.meshes],
            "bearings": [b.name for b in system.bearings if b.report]}


def unit_job(job: dict) -> dict:
    """Histories of one unit.  ``job``: ``{"key", "config" (resolved table), "loads", "solver", "loaded"}``."""
    with single_thread():
        cfg = from_dict(job["config"])
        system = build_at_loads(cfg, job["loads"], loaded=job["loaded"])
        resp = solve(system, cfg, job["solver"])
        out = histories(resp)
        if job.get("layout"):
            out["layout"] = layout(system, resp)
    out["key"] = job["key"]
    return out
