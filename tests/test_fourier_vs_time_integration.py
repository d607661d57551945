"""The Fourier (line-by-line) solution of the equations it solves — mean mesh stiffness, the bearing law
as the system writes it (periodic in the carrier angle for the carrier journals under the exact law) —
equals a direct time integration (scipy solve_ivp) of the same equations once transients have decayed."""
import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mbs.model.config import LumpedStage
from mbs.model.lumped import build_lumped_stage
from mbs.solvers.fourier import excitation_lines, frequency_response
from mbs.solvers.static import static_solution
from mbs.model.system import assemble

from conftest import rigid_system


def _ivp(system, lines, q0, v0, t_end, t_eval, rtol=1e-10):
    """Integrate M q̈ + D(t) q̇ + K(t) q = F(t): forcing ``lines`` (DC included), the mesh stiffness at its
    mean, the bearing law's periodic part (if any) exactly."""
    from mbs.solvers.exact import PeriodicModel
    pm = PeriodicModel.of(system, meshes=False)
    Minv = np.linalg.inv(system.M)
    n = system.n
    w = 2 * math.pi * lines.freqs
    A = lines.amps

    def rhs(t, y):
        q, v = y[:n], y[n:]
        K, D = pm.stiffness_at(t)
        F = (A.T @ np.exp(1j * w * t)).real
        return np.concatenate([v, Minv @ (F - D @ v - K @ q)])

    return solve_ivp(rhs, (0.0, t_end), np.concatenate([q0, v0]), method="DOP853", rtol=rtol, atol=1e-16,
                     t_eval=t_eval)


def test_lumped_stage_fourier_equals_time_integration_after_transients():
    """Single stage with a stiffness harmonic, damping, torque, pin error and carrier rotation (gyroscopic
    terms): integrate from the static state until the transient has decayed (e^{-ζωt} < 1e-7), then
    compare two mesh periods.  Tolerance 1e-4 relative to the dynamic amplitude (achieved ~1e-7)."""
    p = dataclasses.replace(LumpedStage(), n_planets=3, sun_torque=200.0, sun_speed=400.0, carrier_speed=60.0,
                            stiffness_harmonic=0.1, mesh_damping_ratio=0.1, ring_phase=0.3,
                            k_torsion_carrier=1e8,  # restrains the rigid torsional mode (see mbs.model.lumped)
                            pin_position_errors=(5e-6, 0.0, -2e-6))
    s = assemble(build_lumped_stage(p))
    # Light bearing damping so every mode decays (the lumped form has none by default)
    s.Cb = s.Cb + 2e-4 * s.Kb
    q0 = static_solution(s)
    lines = excitation_lines(s, q0)
    X = frequency_response(s, lines)
    from mbs.solvers.modal import modes_of
    md = modes_of(s.M, s.D, s.K, s.dof_names)
    decay = min(-md.eigenvalues.real[md.natural_frequencies_Hz > 1e-6])
    assert decay > 0
    T = 1.0 / lines.freqs[lines.freqs > 0].min()
    t_end = (math.ceil((16.0 / decay) / T) + 2) * T   # settle e^-16, then two periods to compare
    t_eval = t_end - 2 * T + np.linspace(0, 2 * T, 201)
    sol = _ivp(s, lines, q0, np.zeros(s.n), t_end, t_eval)
    q_f = X.evaluate(t_eval)
    dyn = np.abs(q_f - q0[:, None]).max()
    err = np.abs(sol.y[: s.n] - q_f).max()
    assert err < 1e-4 * dyn, f"max error {err:.3g} vs dynamic amplitude {dyn:.3g}"


@pytest.mark.slow
def test_full_model_fourier_solution_satisfies_the_lti_equations():
    """Full compound train (rigid case, exact bearing law): start the integrator on the Fourier solution at
    t = 0; if that solution is the particular solution, the trajectory stays on it (no homogeneous part is
    excited).  6 differential mesh periods; tolerance 1e-4 of the dynamic amplitude."""
    cfg, s = rigid_system()
    q0 = static_solution(s)
    lines = excitation_lines(s, q0)
    X = frequency_response(s, lines)
    T1 = 1.0 / s.frequencies_Hz["f1"]
    t_eval = np.linspace(0, 6 * T1, 61)
    qf = X.evaluate(t_eval)
    vf = X.derivative().evaluate(np.array([0.0]))[:, 0]
    sol = _ivp(s, lines, qf[:, 0], vf, t_eval[-1], t_eval, rtol=1e-10)
    dyn = np.abs(qf - q0[:, None]).max()
    err = np.abs(sol.y[: s.n] - qf).max()
    assert err < 1e-4 * dyn, f"max error {err:.3g} vs dynamic amplitude {dyn:.3g}"
