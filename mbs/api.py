"""The few calls that the CLI, the notebooks and the sweeps share.

>>> from mbs import api
>>> cfg = api.load_config()                 # the paper's gearbox (embedded default)
>>> system = api.build_system(cfg)          # one assembled linear system
>>> res = api.run(cfg, solver="fourier")    # Results (bearing forces, LSC, spectra)
>>> res.summary()["lsc"]["encased"]["B"]
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .model.case_rules import case_geometry_for
from .model.config import GearboxConfig, load
from .post.results import Results
from .solvers.static import static_element_loads
from .model.system import LinearSystem, assemble
from .model.train import build_train
from gearbox_base.units import ConfigError
from .solvers.modal import growing_roots, run_modal


def load_config(path=None) -> GearboxConfig:
    return load(path)


def load_case(cfg: GearboxConfig):
    """The case superelement the config asks for (``None`` for the rigid-case limit): the one route from a
    config to a case.  The twin-layer case follows the train (:func:`mbs.model.case_rules.case_geometry_for`:
    one pin bore per encased planet, bores and shells sized by the gears; meshed and reduced once per
    geometry, cached); a ``case.file`` must carry the bores the config's train attaches to."""
    if cfg.lumped_stage is not None or cfg.case.model == "rigid":
        return None
    from reduced_case.superelement import CaseSuperelement
    if cfg.case.file:
        return check_case_masters(CaseSuperelement.load(cfg.case.file, "case.file"), cfg, cfg.case.file)
    shells = _shells(cfg).with_inner_mass(cfg.case.inner_shell_mass_scale)
    return shells.with_isolators(cfg.case.n_isolators, cfg.case.isolator_stiffness, cfg.case.isolator_damping,
                                 seat_layout=cfg.case.seat_layout)


def _shells(cfg: GearboxConfig):
    """The level-1 shells of the config's case: of its own mesh (``case.mesh``), else of the twin-layer
    geometry that follows its train."""
    from reduced_case.case_file import geometry_shells, shells_for_mesh
    if not cfg.case.mesh:
        return geometry_shells(case_geometry_for(cfg))
    from reduced_case.mesh_groups import mesh_source
    src = mesh_source(cfg.case.mesh)
    mesh = src.load()
    layout = src.layout(mesh)
    pins = [m for m in layout.master_names if m.startswith("m")]
    if len(pins) != cfg.encased.n_planets:
        raise ConfigError(f"case.mesh: {src.path.name} has {len(pins)} pin bores; the config's encased stage has "
                          f"{cfg.encased.n_planets} planets (encased.n_planets)")
    return shells_for_mesh(mesh, layout, provenance=src.provenance())


def case_masters(cfg: GearboxConfig) -> tuple[str, ...]:
    """The bore masters the gear train attaches to: the carrier journals and one pin per encased planet."""
    return ("in", "out") + tuple(f"m{j}" for j in range(1, cfg.encased.n_planets + 1))


def check_case_masters(case, cfg: GearboxConfig, path):
    """``case`` if its pin bores match the config's encased planets and it carries the Y and Z DOFs of every
    master the train attaches to, else a one-line ConfigError naming both."""
    name = Path(path).name
    pins = sorted({d.split(".")[0] for d in case.dof_names if re.fullmatch(r"m\d+\.[A-Z]+", d)})
    n = cfg.encased.n_planets
    if len(pins) != n:
        raise ConfigError(f"case.file: {name} has {len(pins)} pin bores ({', '.join(pins) or 'none'}); the config's "
                          f"encased stage has {n} planets (encased.n_planets): reduce a case with {n} pin bores")
    names = set(case.dof_names)
    for m in case_masters(cfg):
        if f"{m}.Y" not in names or f"{m}.Z" not in names:
            raise ConfigError(f"case.file: {name} has no master {m!r} (DOFs {m}.Y, {m}.Z); the gear train "
                              f"attaches to {', '.join(case_masters(cfg))}")
    return case


def build_system(cfg: GearboxConfig, case=None, tol: float | None = None) -> LinearSystem:
    """Assemble the system; journal-bearing coefficients are iterated to the static bearing loads.

    The loads of the planet bearings come from the static state (carrier-frame mean for the
    differential planets, fixed-frame mean for the encased ones), those of the carrier journals
    from its fixed-frame mean under the exact bearing law (the lever-rule estimate with Eq. 5).
    """
    if case is None:
        case = load_case(cfg)
    if cfg.lumped_stage is not None:
        return assemble(build_train(cfg, case))
    # The loads depend weakly on the film coefficients: converge them with the closed-form short-bearing
    # theory first (0.2 ms per bearing), then with the configured theory (usually one more build).
    n = cfg.solver.static_iterations
    tol = cfg.solver.static_tolerance if tol is None else tol
    system, loads = _iterate_loads(cfg, case, None, "short", n, tol)
    if cfg.bearings.theory != "short":
        system, loads = _iterate_loads(cfg, case, loads, cfg.bearings.theory, n, tol)
    return system


def _bearing_loads(system: LinearSystem) -> dict:
    """Static loads [N] of the films whose coefficients depend on them: the planet bearings, and the
    carrier journals when the bearing law is exact (with the paper's Eq. 5 the static state carries the
    carrier's weight as a turning load, so the lever-rule estimate of the train builder is kept)."""
    loads = static_element_loads(system)
    journals = system.train is not None and system.train.frame_coupling == "exact"
    return {b.name: loads[b.name] for b in system.bearings
            if b.name.startswith("planet") or (journals and b.name in ("input", "output"))}


def _iterate_loads(cfg, case, loads, theory, max_iterations, tol):
    system = None
    for _ in range(max_iterations):
        system = assemble(build_train(cfg, case, loads, theory=theory))
        new = _bearing_loads(system)
        done = loads is not None and max(
            np.linalg.norm(new[k] - loads[k]) / max(np.linalg.norm(loads[k]), 1.0) for k in new) < tol
        loads = new
        if done:
            break
    return system, loads


SOLVERS = ("fourier", "exact", "transient")


class UnstableSystem(ValueError):
    """The linear model has a growing mode: no steady state exists, so none is computed."""


def check_stability(system: LinearSystem) -> None:
    """Raise :class:`UnstableSystem` naming the mode if any LTI eigenvalue has a positive real part."""
    if not growing_roots(system.M, system.D, system.K)[0].size:
        return
    bad = run_modal(system).unstable   # name the growing mode(s)
    if bad:
        u = bad[0]
        raise UnstableSystem(f"unstable: mode {u['mode']} grows at Re λ = {u['eigenvalue_real_1_s']:.3g} 1/s "
                             f"({u['frequency_Hz']:.2f} Hz, {', '.join(u['dominant_dofs'])}); no steady state exists")


def run(cfg: GearboxConfig, solver: str = "fourier", system: LinearSystem | None = None, **kw) -> Results:
    """Solve one config with the named solver and post-process into the common results schema.

    ``fourier``: the paper's method (Eq. 27, LTI); ``exact``: harmonic balance of the periodic system
    (ΔK·ΔX and the exact carrier-bearing frame coupling); ``transient``: Exudyn time integration in the
    inertial frame.  Unstable linear models are reported, never solved.
    """
    if solver not in SOLVERS:
        raise ConfigError(f"solver: {solver!r} is not available; choose one of {', '.join(SOLVERS)}")
    system = system or build_system(cfg)
    check_stability(system)
    grid = dict(n_periods=cfg.solver.n_mesh_periods, samples_per_period=cfg.solver.samples_per_period)
    if solver == "fourier":
        from .solvers.fourier import run_fourier
        resp = run_fourier(system, **grid, **kw)
    elif solver == "exact":
        from .solvers.exact import run_periodic
        tol = cfg.solver.exact_tolerance
        resp = run_periodic(system, **grid, **{"tol": tol, "prune": tol, **kw})
    else:
        from .solvers.transient import options_from_config, run_transient
        progress = kw.pop("progress", None)
        opts = kw.pop("options", None) or options_from_config(cfg, **kw)
        return Results.from_response(run_transient(system, opts, progress=progress), cfg.as_dict())
    return Results.from_response(resp, cfg.as_dict())
