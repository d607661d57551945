"""Running a built Exudyn model: the simulation settings of one chunk of fixed steps and its solve."""
from __future__ import annotations

import numpy as np

from .handle import ExudynModel

SHOW_HINTS = False


def simulation_settings(h: float, n_steps: int, t0: float, sample_dt: float, rho_inf: float = 0.9):
    """Exudyn settings of ``n_steps`` fixed steps ``h`` [s] from ``t0`` [s], sensors every ``sample_dt``
    [s], generalized-α spectral radius ``rho_inf``, modified Newton, one thread."""
    import exudyn as exu
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.startTime = t0
    ti.endTime = t0 + n_steps * h
    ti.numberOfSteps = n_steps
    ti.verboseMode = 0
    ti.adaptiveStep = False
    ti.generalizedAlpha.spectralRadius = rho_inf
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = 1e-8
    ti.newton.absoluteTolerance = 1e-6
    s.solution.file.write = False
    s.solution.sensors.writePeriod = sample_dt
    s.parallel.numberOfThreads = 1          # trap 1: user functions + threads are silently wrong
    s.linearSolver.solverType = exu.LinearSolverType.EXUdense
    s.show.computationTime = False
    s.show.statistics = False
    return s


def solve_chunk(em: ExudynModel, settings, integrator: str = "generalized_alpha"):
    """One ``SolveDynamic`` over the steps of ``settings`` (state carried on to the next chunk), with the
    condensed case's chunk protocol (:class:`.condensation.CaseCondensation`) around it."""
    import exudyn as exu
    st = {"generalized_alpha": exu.DynamicSolverType.GeneralizedAlpha,
          "trapezoidal": exu.DynamicSolverType.TrapezoidalIndex2,
          "rk44": exu.DynamicSolverType.RK44}[integrator]
    cc = em.condensed
    ti = settings.timeIntegration
    if em.table is not None:
        em.table.set_grid(ti.startTime, ti.endTime, ti.numberOfSteps)
    if cc is not None:
        h = (ti.endTime - ti.startTime) / ti.numberOfSteps
        if integrator != "generalized_alpha" or abs(h - cc.h) > 1e-8 * cc.h \
                or abs(ti.generalizedAlpha.spectralRadius - cc.rho_inf) > 0:
            raise ValueError("condensed case: built for generalized-α at a fixed step and spectral radius")
        cc.begin_chunk(ti.startTime)
        if em.case_object is not None:    # Exudyn's initial accelerations see the physical case force
            u0 = np.asarray(em.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))[em.case_slice]
            em.mbs.SetObjectParameter(em.case_object, "forceVector", cc.initial_force_vector(u0))
    em.mbs.SolveDynamic(settings, solverType=st, updateInitialValues=True, storeSolver=False, showHints=SHOW_HINTS)
    if cc is not None:
        if em.case_object is not None:
            cc.end_chunk(np.asarray(em.mbs.systemData.GetODE2Coordinates())[em.case_slice])
        else:
            cc.end_chunk()
