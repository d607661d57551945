"""Exudyn transient of the coupled gear train in the inertial frame.

The model is built from the linear system's own coupling data (:mod:`.inertial`, built into
Exudyn by :mod:`.exudyn_model`), integrated with the implicit generalized-α method at a fixed
step, and its inertial histories are converted back to the linear model's DOFs and frames, so
the one results path (:mod:`mbs.post.results`) applies.

What differs from the Fourier solver (on purpose: that is what the cross-check measures)
  * ``ΔK_m(t)·ΔX(t)`` is kept (the linear periodically time-varying problem, not Eq. 27);
  * the carrier journals are exact fixed-frame bearings on the turning carrier (the 2fH-periodic
    coupling the paper's Eq. 5 replaces by a constant one);
  * optional tooth separation (``contact_loss``): P = max(P, 0);
  * optional run-up: the nominal speed follows a ramp; everything synchronous follows the
    kinematic time ``s(t) = ∫ speed ratio dt``.

Step size: generalized-α is 2nd-order accurate; its error on a mesh-periodic response is
≈ (ωh)²/12 per line.  ``steps_per_sample = 3`` (96 steps per differential mesh period) gives
3.6e-4 on the 1st mesh harmonic and ≈ 1 % on the 5th (whose amplitude is < 1 % of the 1st);
measured against the exact periodic solution on the rigid-case model (40 mesh periods, started on
the exact state), maximum relative differences:

==================  ==============  =========  ================  ====================
steps/mesh period   bearing RMS     LSC B      LSC per planet    mesh force (of peak)
==================  ==============  =========  ================  ====================
192                 1.3e-4          6e-6       2.0e-5            5.5e-5
96 (default)        5.0e-4          1.5e-5     7.8e-5            2.2e-4
64                  1.1e-3          7e-6       1.8e-4            4.9e-4
==================  ==============  =========  ================  ====================

ρ∞ = 0.9 damps only what the step cannot resolve (the overdamped oil-film modes with |λ| up
to 1.6e7 1/s, which also rule out explicit integrators: RK44 would need h < 0.17 µs).

Cost: the case is condensed exactly inside each step (:class:`.exudyn_model.CaseCondensation`) and
the time-varying part is set once per step as a linear element (``coupling="prestep"``), so the
Newton iterations run without Python; measured µs per step against scipy ``solve_ivp`` are in the
docstring of ``tests/benchmarks/bench_transient.py``.

Drive: the input torque and the output load torque are the train's ``Load``s; the load end of
the output shaft (the ``c-load`` torsion spring of the train) turns at the prescribed nominal
angle Ω·s(t): that spring is the drive spring (a velocity constraint would be ignored by
explicit solvers, and a spring is what the linear system has).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..model.lines import Lines
from .response import Response, coupling_forces
from ..model.system import LinearSystem
from .exact import solve_periodic
from .exudyn_model import build_exudyn, read_sensors, simulation_settings, solve_chunk
from .fourier import excitation_lines, frequency_response
from .static import static_solution
from .inertial import InertialModel, build_inertial_model
from .modal import run_modal


@dataclass
class TransientOptions:
    """Settings of one transient run (SI units)."""

    n_periods: int = 200                 # recorded window, in periods of the fastest mesh frequency
    samples_per_period: int = 32
    steps_per_sample: int = 3            # h = T_mesh / (samples_per_period · steps_per_sample): 96 steps per period
    initial: str = "static"              # "static" (X̄), "fourier" (the Fourier steady state at t = 0) or "exact"
                                         # (the exact periodic steady state, mbs.solvers.exact, at t = 0)
    initial_lines: object = None         # for "fourier"/"exact": that solver's line spectrum of q (DC included),
                                         # when already computed (Response.lines)
    settle: str | float = "auto"         # seconds before recording, or "auto" (steady-state detection)
    settle_tol: float = 1e-3             # change of chunk means (relative to the RMS) that counts as steady
    settle_chunk: float | None = None    # seconds per detection chunk (auto: 1/lowest line, >= 10 mesh periods, <= 1 s)
    max_settle: float = 3.0              # s
    settle_taus: float = 3.0             # from the static state: at least this many slowest-mode time constants
    integrator: str = "generalized_alpha"
    rho_inf: float = 0.9
    contact_loss: bool = False
    runup_time: float = 0.0              # > 0: nominal speed ramps from runup_start to 1 over this time
    runup_start: float = 0.0
    record_runup: bool = False           # True: the ramp is part of the recorded window (no settling)
    carrier_bearings: str | None = None  # None: the system's bearing law; "paper" / "exact" to override (diagnostics)
    all_in_user: bool = False            # every element through the Python force (diagnostics only)
    coupling: str = "prestep"            # "prestep": the time-varying part as a linear element set once per step (the
                                         # Newton iterations then run in C++);
                                         # "force": forceUserFunction per Newton iteration (+ Jacobian), always used
                                         # with tooth separation (nonlinear)
    case_coupling: str = "condensed"     # "condensed": the case DOFs no element touches integrated exactly inside
                                         # each generalized-α step (exudyn_model.CaseCondensation); "full": all in Exudyn
    case_force: str = "linear"           # condensed case without the force-mode user function: "linear" a linear element
                                         # (stiffness −H once, force vector in the one prestep call, no Python in the
                                         # Newton iterations); "user" its own forceUserFunction per Newton iteration
    newton_rel_tol: float = 3e-3         # of the step's initial residual: the differences to the exact periodic solution
                                         # stay at the step's discretisation floor (see tests/benchmarks/bench_transient.py)
    newton_abs_tol: float = 1.0          # N: 1 N against mesh stiffness 1e9 N/m is 1e-9 m
    chunk_steps: int = 600               # steps per Exudyn solve (progress report; the Jacobian is rebuilt per solve,
                                         # which keeps modified Newton near the changing stiffness; each restart resets
                                         # the algorithmic accelerations, a negligible error)


def runup_profile(T: float, r0: float = 0.0):
    """Speed ratio r(t) = r0 + (1 − r0)·smoothstep(t/T); returns t -> (s, ṡ) with s = ∫ r dt."""
    def f(t):
        if t >= T:
            s = T * (r0 + (1 - r0) * 0.5) + (t - T)
            return s, 1.0
        x = t / T
        # smoothstep 3x² − 2x³ and its integral T(x³ − x⁴/2)
        r = r0 + (1 - r0) * (3 * x ** 2 - 2 * x ** 3)
        s = r0 * t + (1 - r0) * T * (x ** 3 - 0.5 * x ** 4)
        return s, r
    return f


def _f_ref(system: LinearSystem) -> float:
    f = max((m.f_mesh for m in system.meshes), default=0.0)
    if f <= 0:
        f = max(abs(system.Omega) / (2 * math.pi), 1.0)
    return f


def _initial_state(system: LinearSystem, model: InertialModel, opts: TransientOptions):
    """(X̄, Exudyn coordinates and velocities at t = 0, the exact orbit's lines when starting on it)."""
    q0 = static_solution(system)
    orbit = None
    if opts.initial == "static":
        q, qd = q0.copy(), np.zeros_like(q0)
    elif opts.initial == "fourier" and opts.initial_lines is None:
        X = frequency_response(system, excitation_lines(system, q0))      # DC included
        q = X.evaluate(np.array([0.0]))[:, 0]
        qd = X.derivative().evaluate(np.array([0.0]))[:, 0]
    elif opts.initial in ("fourier", "exact"):
        if opts.initial_lines is not None:
            X = opts.initial_lines                     # a full spectrum, DC included
        else:
            X = solve_periodic(system).X
        q = X.evaluate(np.array([0.0]))[:, 0]
        qd = X.derivative().evaluate(np.array([0.0]))[:, 0]
        orbit = X if opts.initial == "exact" else None
    else:
        raise ValueError(f"transient.initial: {opts.initial!r}; choose static, fourier or exact")
    if opts.runup_time > 0:
        q, qd, orbit = q0.copy(), np.zeros_like(q0), None   # start of a run-up: the static deflection
    qe, ve = model.from_linear(0.0, q, qd)
    return q0, qe, ve, orbit


def _lowest_line(system: LinearSystem, q0: np.ndarray) -> float:
    ln = excitation_lines(system, q0)
    ln = Lines(ln.freqs[ln.freqs > 0], ln.amps[ln.freqs > 0])
    if not len(ln.freqs):
        return _f_ref(system)
    amp = np.abs(ln.amps).max(axis=1)
    sig = ln.freqs[amp > 1e-3 * amp.max()]
    return float(sig.min()) if len(sig) else _f_ref(system)


def _chunk_metric(model: InertialModel, system: LinearSystem, t, qe, qd, q0) -> tuple[np.ndarray, np.ndarray]:
    """(values, scales) of one chunk: the mean of every bearing-force component and mesh force,
    scaled by that bearing's RMS resultant / that mesh's RMS.  Means over a chunk of one period of
    the lowest line barely move with the other, incommensurate lines of a quasi-periodic response
    (RMS and maxima do), but they carry the decay of the start transient."""
    q, v = model.to_linear(t, qe, qd)
    s, sd = model.kin_array(t)
    resp = Response(system, t, q, v, q0, "transient", s=s, sdot=sd)
    vals, scales = [], []
    forces = coupling_forces(resp, system.bearings)
    for b in system.bearings:
        F = forces[b.name]
        rms = np.sqrt(np.mean(F[0] ** 2 + F[1] ** 2))
        vals += list(F.mean(axis=1))
        scales += [rms, rms]
    P = np.array([model.mesh_force(tk, q[:, k], v[:, k]) for k, tk in enumerate(t)]).T
    if P.size:
        vals += list(P.mean(axis=1))
        scales += list(np.sqrt(np.mean(P ** 2, axis=1)))
    scales = np.maximum(np.array(scales), 1e-12 * max(max(scales, default=1.0), 1e-300))
    return np.array(vals), scales


def run_transient(system: LinearSystem, opts: TransientOptions | None = None, progress=None) -> Response:
    """Integrate the inertial-frame model and return the response on the linear system's DOFs.

    ``progress(t_sim, t_end_estimate, phase)`` is called after every chunk of steps.
    """
    opts = opts or TransientOptions()
    ratio = runup_profile(opts.runup_time, opts.runup_start) if opts.runup_time > 0 else None
    model = build_inertial_model(system, contact_loss=opts.contact_loss, speed_ratio=ratio,
                                 carrier_bearings=opts.carrier_bearings, all_in_user=opts.all_in_user)
    q0, qe, ve, orbit = _initial_state(system, model, opts)
    f_ref = _f_ref(system)
    dt = 1.0 / (f_ref * opts.samples_per_period)
    h = dt / opts.steps_per_sample
    coupling = "force" if opts.contact_loss else opts.coupling
    if opts.case_coupling not in ("condensed", "full"):
        raise ValueError(f"transient.case_coupling: {opts.case_coupling!r}; choose condensed or full")
    condense = None if (opts.integrator == "generalized_alpha" and opts.case_coupling == "condensed") else False
    em = build_exudyn(model, qe, ve, mode=coupling, step=h, condense_case=condense, rho_inf=opts.rho_inf,
                      case_force=opts.case_force)
    T_win = opts.n_periods / f_ref
    run = _ChunkedRun(system, model, em, opts, q0, h, dt, coupling, progress)
    run.orbit = orbit
    if opts.runup_time > 0 and opts.record_runup:
        t, Q, V = run.advance(opts.runup_time + T_win, "run-up", opts.runup_time + T_win)
        return run.response(t, Q, V, True, [])
    if opts.runup_time > 0:
        run.advance(opts.runup_time, "run-up", opts.runup_time + T_win)
    if isinstance(opts.settle, (int, float)) and not isinstance(opts.settle, bool):
        if opts.settle > 0:
            run.advance(float(opts.settle), "settling", run.t + float(opts.settle) + T_win)
        settled, history = None, []          # a fixed settling time: nothing checked whether it sufficed
    else:
        settled, history = _settle_automatically(run, f_ref, T_win)
    t, Q, V = run.advance(T_win, "recording", run.t + T_win)
    return run.response(t, Q, V, settled, history)


class _ChunkedRun:
    """One transient run: Exudyn solves of at most ``opts.chunk_steps`` steps from the current time
    ``t`` [s], the step ``h`` [s] and sample spacing ``dt`` [s], the steps done and the wall clock."""

    def __init__(self, system: LinearSystem, model: InertialModel, em, opts: TransientOptions, q0: np.ndarray,
                 h: float, dt: float, coupling: str, progress):
        self.system, self.model, self.em, self.opts, self.q0 = system, model, em, opts, q0
        self.h, self.dt, self.coupling, self.progress = h, dt, coupling, progress
        self.wall0 = time.perf_counter()
        self.t, self.steps = 0.0, 0
        self.case_coupling = ("condensed" if em.condensed is not None else
                              "full" if system.train.case is not None else "none")
        self.condensed_case_dofs = em.info.get("condensed_case_dofs", 0)
        self.orbit = None          # the exact orbit's lines when the run starts on it (the settling check)

    def advance(self, duration: float, phase: str, t_end_est: float):
        """Integrate ``duration`` seconds; (t, qe, q̇e) of the samples after the start time."""
        opts, h, dt = self.opts, self.h, self.dt
        n_total = int(round(duration / h))
        t, Q, V = [], [], []
        done = 0
        while done < n_total:
            n = min(opts.chunk_steps, n_total - done)
            # whole samples per chunk keep the sample grid exact across chunks
            n = max(opts.steps_per_sample, (n // opts.steps_per_sample) * opts.steps_per_sample) \
                if n_total - done >= opts.steps_per_sample else n
            t0 = self.t
            st = simulation_settings(h, n, t0, dt, opts.rho_inf)
            st.timeIntegration.newton.relativeTolerance = opts.newton_rel_tol
            st.timeIntegration.newton.absoluteTolerance = opts.newton_abs_tol
            solve_chunk(self.em, st, opts.integrator)
            tt, qq, vv = read_sensors(self.em)
            keep = (tt > t0 + 0.5 * dt) & (tt <= t0 + n * h + 0.5 * dt)
            t.append(tt[keep])
            Q.append(qq[:, keep])
            V.append(vv[:, keep])
            done += n
            self.t = t0 + n * h
            self.steps += n
            if self.progress is not None:
                self.progress(self.t, t_end_est, phase)
        return np.concatenate(t), np.hstack(Q), np.hstack(V)

    def response(self, t, Q, V, settled: bool | None, history: list) -> Response:
        """The recorded window on the linear model's DOFs, with the run's metadata."""
        system, model, opts = self.system, self.model, self.opts
        wall = time.perf_counter() - self.wall0
        q, qd = model.to_linear(t, Q, V)
        s, sd = model.kin_array(t)
        meta = {"integrator": opts.integrator, "coupling": self.coupling, "rho_inf": opts.rho_inf,
                "step_s": float(t[1] - t[0]) / opts.steps_per_sample if len(t) > 1 else 0.0,
                "sample_s": float(t[1] - t[0]) if len(t) > 1 else 0.0,
                "steps": self.steps, "wall_s": wall, "us_per_step": 1e6 * wall / max(self.steps, 1),
                "user_calls_per_step": model.n_calls / max(self.steps, 1),
                "t_record_start_s": float(t[0]), "settled": settled, "settle_history": history,
                "initial": opts.initial, "contact_loss": opts.contact_loss,
                "runup_time_s": opts.runup_time, "threads": 1,
                "bearing_law": opts.carrier_bearings or system.train.frame_coupling,
                "case_coupling": self.case_coupling, "condensed_case_dofs": self.condensed_case_dofs,
                "constant_elements": model.split.get("constant", []),
                "carrier_frame_elements": model.split.get("rotating", []),
                "frame": "inertial (Exudyn), converted to the linear model's frames"}
        ramp = model.speed_ratio is not None
        resp = Response(system, t, q, qd, self.q0, "transient", meta=meta, contact_loss=opts.contact_loss,
                        s=s if ramp else None, sdot=sd if ramp else None)
        resp.inertial_model = model
        return resp


def _settle_on_orbit(run: _ChunkedRun, f_ref: float, T_win: float) -> tuple[bool, list]:
    """From the exact orbit: integrate 10 mesh periods and compare every bearing force with the orbit's at
    the same instants; settled when the largest deviation, relative to that bearing's RMS, is below
    10·``opts.settle_tol``.  What remains from the orbit is the step's own error (4e-3 on the reduced
    default at 96 steps per mesh period), which waiting does not remove; a start off the orbit (another
    model, a wrong state) deviates by far more.  Chunk means cannot tell on a quasi-periodic response: its
    incommensurate lines move them by ~3e-3 from chunk to chunk whatever the start."""
    system, opts = run.system, run.opts
    t, Q, V = run.advance(10.0 / f_ref, "settling", run.t + 10.0 / f_ref + T_win)
    q, v = run.model.to_linear(t, Q, V)
    got = coupling_forces(Response(system, t, q, v, run.q0, "transient"), system.bearings)
    ref = coupling_forces(Response(system, t, None, None, run.q0, "exact", lines=run.orbit), system.bearings)
    dev = max(float(np.abs(got[k] - ref[k]).max() / max(np.sqrt(np.mean((ref[k] ** 2).sum(axis=0))), 1e-30))
              for k in ref) if ref else 0.0
    return dev < 10 * opts.settle_tol, [{"check": "exact orbit", "t_s": run.t, "max_rel_change": dev}]


def _settle_automatically(run: _ChunkedRun, f_ref: float, T_win: float) -> tuple[bool, list]:
    """Integrate chunks until the chunk means stop changing (``opts.settle_tol``) or ``opts.max_settle``;
    (settled, history of the relative changes).  A run started on the exact orbit is checked against it."""
    if run.orbit is not None:
        return _settle_on_orbit(run, f_ref, T_win)
    system, opts, q0, dt = run.system, run.opts, run.q0, run.dt
    # chunks cover the period of the lowest significant line (the statistics of a quasi-periodic
    # response then repeat); from the static state the transient must also have decayed for
    # settle_taus time constants of the slowest LTI mode before a chunk counts
    f_low = _lowest_line(system, q0)
    chunk = opts.settle_chunk or min(max(1.0 / f_low, 10.0 / f_ref), 1.0)
    chunk = max(dt * 2, round(chunk / dt) * dt)
    t_min = 0.0
    if opts.initial == "static":
        decay = -run_modal(system).eigenvalues.real
        decay = decay[decay > 1e-9]
        t_min = min(opts.settle_taus / decay.min(), opts.max_settle) if decay.size else 0.0
    history = [{"chunk_s": chunk, "min_settle_s": t_min}]
    prev = None
    while run.t < opts.max_settle:
        est = run.t + 2 * chunk + T_win
        t, Q, V = run.advance(chunk, "settling", est)
        met, scale = _chunk_metric(run.model, system, t, Q, V, q0)
        if prev is not None:
            change = float(np.max(np.abs(met - prev) / scale))
            history.append({"t_s": run.t, "max_rel_change": change})
            if change < opts.settle_tol and run.t >= t_min:
                return True, history
        prev = met
    return False, history


def options_from_config(cfg, **kw) -> TransientOptions:
    """Defaults from the config's [solver] section (window and sampling), overridden by ``kw``."""
    base = dict(n_periods=cfg.solver.n_mesh_periods, samples_per_period=cfg.solver.samples_per_period)
    base.update({k: v for k, v in kw.items() if v is not None})
    return TransientOptions(**base)
