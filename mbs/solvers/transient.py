"""Exudyn transient of the coupled gear train in the inertial frame (issue 4).

The model is built from the linear system's own coupling data (:mod:`.inertial`, built into
Exudyn by :mod:`.exudyn_model`), integrated with the implicit generalized-α method at a fixed
step, and its inertial histories are converted back to the linear model's DOFs and frames, so
the one results path (:mod:`mbs.results`) applies.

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

Cost (``tests/benchmarks/bench_transient.py --periods 20 --repeat 5``, 2-core machine shared with
other sessions, load average 1.7–2.0, which moves absolute times by ~1.5× between runs (solve_ivp
itself: 220–330 µs per BDF step on the rigid case); medians of CPU time; scipy ``solve_ivp`` on the
same equations, analytic Jacobian, rtol 1e-6, over the same simulated time):

=====================  ===============================  =====================================
model                  before (c392e44, 192 steps/T)    now (96 steps/T, prestep, condensed)
=====================  ===============================  =====================================
rigid case (43 DOFs)   160 µs/step; solve_ivp BDF 1.6×, 46–75 µs/step; BDF 5.2–6.3×,
                       Radau 3.4× slower than Exudyn    Radau 12–13× slower
coarse reduced case    5730 µs/step; BDF 1.1×,          127–207 µs/step; BDF 43–55×,
(425 DOFs)             Radau 2.6×                       Radau 79–98×
=====================  ===============================  =====================================

Where it went: the case as an Exudyn ``ObjectGenericODE2`` (dense C from the isolator dashpots,
arrow M) cost 95 % of the step (Exudyn multiplies its matrices as triplets and its LU fills the
dense block); it is now condensed exactly inside the step (:class:`.exudyn_model.CaseCondensation`,
≈ 40 µs/step of numpy; Exudyn keeps the 14 bore DOFs).  The time-varying part is evaluated for 64
steps at a time on Exudyn's step grid (:meth:`.inertial.InertialModel.operator_values`, ≈ 8 µs per
step) and set once per step as a linear element (``coupling="prestep"``: ≈ 10 µs for the two
matrix containers, filled from sparse triplets prepared per 64-step block), and the condensed case
is a linear element too (constant stiffness −H, its force vector set in the same prestep call from
Exudyn's replicated u-predictor: ``case_force="linear"``; before, its force user function ran on
every Newton call, ≈ 3 per step), so the Newton iterations (≈ 1.8 per step at rel. tolerance 3e-3,
Jacobian built once per solve of 600 steps) run without Python; with tooth separation the force
is evaluated per Newton call (≈ 5 µs crossing + 3 µs list-to-array + the product, 2.9 calls per
step).  The issue's 40 µs/step is not reached: Exudyn's C++ step for 43 coordinates is ≈ 15–20 µs
and the per-step Python (prestep call, operator block, two containers, the condensed case's
≈ 40 µs of memory-bound numpy) adds 30–130 µs.  Same session, interleaved, 1920 steps, load ≈ 1.9:
reduced case 189 → 167 µs/step CPU median (7 pairs), rigid case 79 → 77; the ≥ 10× over
``solve_ivp`` is reached for the reduced case, and for the rigid case against Radau (BDF: 5–6×).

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

from ..lines import Lines
from ..response import Response
from ..system import LinearSystem
from .inertial import InertialModel, build_inertial_model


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
                                         # Newton iterations then run in C++; ~25 % faster on the rigid case);
                                         # "force": forceUserFunction per Newton iteration (+ Jacobian), always used
                                         # with tooth separation (nonlinear)
    case_coupling: str = "condensed"     # "condensed": the case DOFs no element touches integrated exactly inside
                                         # each generalized-α step (exudyn_model.CaseCondensation); "full": all in Exudyn
    case_force: str = "linear"           # condensed case without the force-mode user function: "linear" a linear element
                                         # (stiffness −H once, force vector in the one prestep call, no Python in the
                                         # Newton iterations); "user" its own forceUserFunction per Newton iteration
    newton_rel_tol: float = 3e-3         # of the step's initial residual; vs the exact periodic solution (rigid case,
                                         # 40 mesh periods) the differences stay at the discretisation floor: bearing RMS
                                         # 1.2e-4, LSC 5e-6, mesh force 6e-5 of its peak (5.4e-5 at 1e-4), 20 % fewer calls
    newton_abs_tol: float = 1.0          # N: 1 N against mesh stiffness 1e9 N/m is 1e-9 m; measured effect 2e-6 relative
    chunk_steps: int = 600               # steps per Exudyn solve (progress report; the Jacobian is rebuilt per solve:
                                         # 600 instead of 3000 steps saves 0.3 Newton calls per step; each restart resets
                                         # the algorithmic accelerations: 6e-6 of the dynamic range over a run-up)


def runup_profile(T: float, r0: float = 0.0):
    """Speed ratio r(t) = r0 + (1 − r0)·smoothstep(t/T); returns t -> (s, ṡ) with s = ∫ r dt."""
    def f(t):
        if t >= T:
            x = 1.0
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


def transient_results(resp: Response, config: dict | None = None):
    """:class:`mbs.results.Results` of a transient run: the one results path (the response carries the
    kinematic time and the carrier angle of a run-up, so nothing is patched afterwards)."""
    from ..results import Results
    return Results.from_response(resp, config)


def _initial_state(system: LinearSystem, model: InertialModel, opts: TransientOptions):
    from .fourier import excitation_lines, frequency_response, static_solution
    q0 = static_solution(system)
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
            from .exact import solve_periodic
            X = solve_periodic(system).X
        q = X.evaluate(np.array([0.0]))[:, 0]
        qd = X.derivative().evaluate(np.array([0.0]))[:, 0]
    else:
        raise ValueError(f"transient.initial: {opts.initial!r}; choose static, fourier or exact")
    if opts.runup_time > 0:
        q, qd = q0.copy(), np.zeros_like(q0)   # start of a run-up: the static deflection
    qe, ve = model.from_linear(0.0, q, qd)
    return q0, qe, ve


def _lowest_line(system: LinearSystem, q0: np.ndarray) -> float:
    from .fourier import excitation_lines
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
    from ..results import coupling_forces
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
    from .exudyn_model import build_exudyn, read_sensors, simulation_settings, solve_chunk
    opts = opts or TransientOptions()
    ratio = runup_profile(opts.runup_time, opts.runup_start) if opts.runup_time > 0 else None
    model = build_inertial_model(system, contact_loss=opts.contact_loss, speed_ratio=ratio,
                                 carrier_bearings=opts.carrier_bearings, all_in_user=opts.all_in_user)
    q0, qe, ve = _initial_state(system, model, opts)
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
    wall0 = time.perf_counter()
    state = {"t": 0.0, "steps": 0, "case_coupling": ("condensed" if em.condensed is not None else
                                                      "full" if system.train.case is not None else "none"),
             "condensed_case_dofs": em.info.get("condensed_case_dofs", 0)}

    def run(duration: float, phase: str, t_end_est: float):
        n_total = int(round(duration / h))
        t, Q, V = [], [], []
        done = 0
        while done < n_total:
            n = min(opts.chunk_steps, n_total - done)
            # whole samples per chunk keep the sample grid exact across chunks
            n = max(opts.steps_per_sample, (n // opts.steps_per_sample) * opts.steps_per_sample) \
                if n_total - done >= opts.steps_per_sample else n
            t0 = state["t"]
            st = simulation_settings(h, n, t0, dt, opts.integrator, opts.rho_inf)
            st.timeIntegration.newton.relativeTolerance = opts.newton_rel_tol
            st.timeIntegration.newton.absoluteTolerance = opts.newton_abs_tol
            solve_chunk(em, st, opts.integrator)
            tt, qq, vv = read_sensors(em)
            keep = (tt > t0 + 0.5 * dt) & (tt <= t0 + n * h + 0.5 * dt)
            t.append(tt[keep])
            Q.append(qq[:, keep])
            V.append(vv[:, keep])
            done += n
            state["t"] = t0 + n * h
            state["steps"] += n
            if progress is not None:
                progress(state["t"], t_end_est, phase)
        return np.concatenate(t), np.hstack(Q), np.hstack(V)

    # -- settling ----------------------------------------------------------------------------
    history = []
    if opts.runup_time > 0 and opts.record_runup:
        t, Q, V = run(opts.runup_time + T_win, "run-up", opts.runup_time + T_win)
        return _response(system, model, opts, q0, t, Q, V, state, wall0, True, history, coupling)
    if opts.runup_time > 0:
        run(opts.runup_time, "run-up", opts.runup_time + T_win)
    if isinstance(opts.settle, (int, float)) and not isinstance(opts.settle, bool):
        if opts.settle > 0:
            run(float(opts.settle), "settling", state["t"] + float(opts.settle) + T_win)
        settled = True
    else:
        # chunks cover the period of the lowest significant line (the statistics of a quasi-periodic
        # response then repeat); from the static state the transient must also have decayed for
        # settle_taus time constants of the slowest LTI mode before a chunk counts
        f_low = _lowest_line(system, q0)
        chunk = opts.settle_chunk or min(max(1.0 / f_low, 10.0 / f_ref), 1.0)
        chunk = max(dt * 2, round(chunk / dt) * dt)
        t_min = 0.0
        if opts.initial == "static":
            from .modal import run_modal
            decay = -run_modal(system).eigenvalues.real
            decay = decay[decay > 1e-9]
            t_min = min(opts.settle_taus / decay.min(), opts.max_settle) if decay.size else 0.0
        history.append({"chunk_s": chunk, "min_settle_s": t_min})
        prev = None
        settled = False
        while state["t"] < opts.max_settle:
            est = state["t"] + 2 * chunk + T_win
            t, Q, V = run(chunk, "settling", est)
            met, scale = _chunk_metric(model, system, t, Q, V, q0)
            if prev is not None:
                change = float(np.max(np.abs(met - prev) / scale))
                history.append({"t_s": state["t"], "max_rel_change": change})
                if change < opts.settle_tol and state["t"] >= t_min:
                    settled = True
                    break
            prev = met
    t, Q, V = run(T_win, "recording", state["t"] + T_win)
    return _response(system, model, opts, q0, t, Q, V, state, wall0, settled, history, coupling)


def _response(system, model, opts, q0, t, Q, V, state, wall0, settled, history, coupling) -> Response:
    wall = time.perf_counter() - wall0
    q, qd = model.to_linear(t, Q, V)
    s, sd = model.kin_array(t)
    meta = {"integrator": opts.integrator, "coupling": coupling, "rho_inf": opts.rho_inf,
            "step_s": float(t[1] - t[0]) / opts.steps_per_sample if len(t) > 1 else 0.0,
            "sample_s": float(t[1] - t[0]) if len(t) > 1 else 0.0,
            "steps": state["steps"], "wall_s": wall, "us_per_step": 1e6 * wall / max(state["steps"], 1),
            "user_calls_per_step": model.n_calls / max(state["steps"], 1),
            "t_record_start_s": float(t[0]), "settled": settled, "settle_history": history,
            "initial": opts.initial, "contact_loss": opts.contact_loss,
            "runup_time_s": opts.runup_time, "threads": 1,
            "bearing_law": opts.carrier_bearings or system.train.frame_coupling,
            "case_coupling": state["case_coupling"], "condensed_case_dofs": state["condensed_case_dofs"],
            "constant_elements": model.split.get("constant", []),
            "carrier_frame_elements": model.split.get("rotating", []),
            "frame": "inertial (Exudyn), converted to the linear model's frames"}
    resp = Response(system, t, q, qd, q0, "transient", meta=meta, contact_loss=opts.contact_loss,
                    s=s if model.speed_ratio is not None else None, sdot=sd if model.speed_ratio is not None else None)
    resp.inertial_model = model
    return resp


def options_from_config(cfg, **kw) -> TransientOptions:
    """Defaults from the config's [solver] section (window and sampling), overridden by ``kw``."""
    base = dict(n_periods=cfg.solver.n_mesh_periods, samples_per_period=cfg.solver.samples_per_period)
    base.update({k: v for k, v in kw.items() if v is not None})
    return TransientOptions(**base)
