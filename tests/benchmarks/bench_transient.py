"""Benchmark (run on demand, not a test): µs per step of the Exudyn transient of the full model vs
scipy ``solve_ivp`` (BDF and Radau, analytic Jacobian) on the SAME equations
(:class:`mbs.solvers.inertial.InertialModel`: Me q̈ = Fe − Ke q − Ce q̇ + f(t, q, q̇)) over the same
simulated time, medians of ``--repeat`` runs (wall and CPU time of this process) and the ratio.
The Exudyn run is split into solves of ``TransientOptions.chunk_steps`` like :func:`run_transient`.

    python tests/benchmarks/bench_transient.py [--case reduced|rigid|synthetic] [--periods 5]
        [--case-coupling condensed|full] [--case-force linear|user] [--rel-tol 1e-3] [--repeat 3] [--no-ivp]
        [--floor]

Targets (issue 4): ≤ 40 µs/step and ≥ 10× faster than solve_ivp.  ``reduced`` (the default) is
``reduced_case.default_case`` (cached in ~/.cache/marine-gearbox after its first build);
``synthetic`` is a 45-DOF stand-in of the coarse case (7 bores × 6 + 3 modes, SPD matrices).
``--case-coupling full`` puts every case DOF into Exudyn (the state before the in-step
condensation, :class:`mbs.solvers.exudyn_model.CaseCondensation`); ``--case-force user`` keeps the
condensed case as a force user function called every Newton iteration instead of the linear element
set in the prestep call (``build_exudyn(case_force=...)``).  On a loaded machine quote the
CPU medians: wall time then includes waiting for a core.

Measured history of the default run (``--periods 20 --repeat 5``, 2-core machine shared with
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
dense block); it is now condensed exactly inside the step (:class:`mbs.solvers.exudyn_model.CaseCondensation`,
≈ 40 µs/step of numpy; Exudyn keeps the 14 bore DOFs).  The time-varying part is evaluated for 64
steps at a time on Exudyn's step grid (:meth:`mbs.solvers.inertial.InertialModel.operator_values`, ≈ 8 µs per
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

Settings measured with this benchmark and against the exact periodic solution (rigid case, 40 mesh
periods): ``coupling="prestep"`` is ~25 % faster than ``"force"`` on the rigid case;
``newton_rel_tol = 3e-3`` keeps the differences at the discretisation floor (bearing RMS 1.2e-4, LSC
5e-6, mesh force 6e-5 of its peak; 5.4e-5 at 1e-4) with 20 % fewer calls; ``newton_abs_tol = 1 N``
moves results by 2e-6 relative; ``chunk_steps = 600`` instead of 3000 saves 0.3 Newton calls per
step, and each restart (algorithmic accelerations reset) costs 6e-6 of the dynamic range over a run-up.

``--floor`` also times two lower bounds of THIS model in Exudyn (see :func:`floor_run`).  Measured
2026-12-12 (``--periods 20 --repeat 5``, CPU medians, quiet machine): reduced case 107.9 µs/step, frozen
operators with a no-op prestep 17.9, the same plus only the per-step API calls with ready data 30.4;
rigid case 51.9, 12.4 and 24.1 (on a loaded VM earlier the same day: 198 / 30.5 / 55.1 and 56 / 13.2 /
38.8).  The real run adds 2.5 modified-Newton iterations per step (the stiffness changes under a
Jacobian built once: 1 iteration when frozen), the mesh operators and the condensed case's update
(≈ 60 µs: eleven small products over ~570 kB of constant matrices, each near numpy's per-call floor;
removing its state temporaries measured no gain).  So ≤ 40 µs/step is below what Exudyn's Python
interface allows for a stiffness that changes every step: the API calls that change it already cost
12–30 µs on top of a 12–18 µs C++ step.  solve_ivp in the same quiet run: reduced 65× (BDF), 125×
(Radau); rigid 4.6× (BDF), 10.3× (Radau).

Issue 29, 2026-12-22 (``--floor --periods 20 --repeat 3 --no-ivp``, load 2.6–6.5, steal ≤ 0.3 %): 77
Exudyn coordinates (45 train + the 32 case DOFs the journals and pins reach, with the tilting carrier
and the bore rotations), 351 case DOFs condensed; 230–240 µs/step CPU median (424 at load 3 in one run),
floors 57–68 (C++ step + crossing) and 79–101 (+ the per-step API calls): real / floor 3.0–4.2×.
EigenSparse instead of EXUdense: the same (230–236 vs 230–243 µs/step, floor 57 vs 61).  py-spy over
the solves: Exudyn's C++ 46 % (≈ 2.5 modified-Newton iterations over 77 coordinates and the dense 32 × 32
case blocks), the condensed case's step update 30 % (its 351-DOF products in ``_finalize`` 20 %, the
predictor 6 %), the operator table 17 %.  Merging the case's kept block into the train's constant
element saved 5 µs/step only (not kept).  What the issue's 100 µs/step needs: the case in Exudyn on the
18 combinations the train reads (``mbs.solvers.line_solver`` finds them) instead of its 32 coupled DOFs
(a rotated case basis in the inertial model; the condensation then carries the other 14 directions),
and the condensed update as a diagonal recurrence.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from mbs import api  # noqa: E402
from mbs.model.config import loads  # noqa: E402
from mbs.solvers.exudyn_model import build_exudyn, simulation_settings, solve_chunk  # noqa: E402
from mbs.solvers.inertial import build_inertial_model  # noqa: E402
from mbs.solvers.transient import TransientOptions, _initial_state  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _machine import Machine  # noqa: E402


def system_for(case: str):
    if case == "rigid":
        return api.build_system(loads('[case]\nmodel = "rigid"\n'))
    if case == "reduced":
        try:
            from reduced_case import default_case  # noqa: F401
        except ImportError:
            print("reduced_case.default_case is not available: using the synthetic case", file=sys.stderr)
            case = "synthetic"
        else:
            return api.build_system(loads('[case]\nmodel = "reduced"\n'))
    from test_transient_full import synthetic_case
    return api.build_system(loads('[case]\nmodel = "rigid"\n'), case=synthetic_case())


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def _chunked(n_steps: int, h: float, opts: TransientOptions, solve_one):
    """Solves of ``opts.chunk_steps`` as run_transient does (the Jacobian is rebuilt per solve)."""
    done = 0
    while done < n_steps:
        n = min(opts.chunk_steps, n_steps - done)
        st = simulation_settings(h, n, done * h, opts.steps_per_sample * h)
        st.timeIntegration.newton.relativeTolerance = opts.newton_rel_tol
        st.timeIntegration.newton.absoluteTolerance = opts.newton_abs_tol
        solve_one(st)
        done += n


def _start(system, **opts):
    """(options, inertial model, initial coordinates, velocities) from the Fourier steady state."""
    opts = TransientOptions(initial="fourier", **opts)
    model = build_inertial_model(system)
    _, qe, ve = _initial_state(system, model, opts)
    return opts, model, qe, ve


def exudyn_run(system, n_steps: int, h: float, coupling: str, case_coupling: str, rel_tol: float,
               case_force: str = "linear"):
    opts, model, qe, ve = _start(system, newton_rel_tol=rel_tol)
    em = build_exudyn(model, qe, ve, mode=coupling, step=h,
                      condense_case=None if case_coupling == "condensed" else False, case_force=case_force)
    model.n_calls = 0

    wall, cpu, _ = _timed(lambda: _chunked(n_steps, h, opts, lambda st: solve_chunk(em, st)))
    return wall, cpu, model.n_calls / n_steps, em.info


def floor_run(system, n_steps: int, h: float, variant: str):
    """Lower bounds of the µs/step of this model in Exudyn, with the time-varying operators FROZEN at
    their values at t = h (so generalized-α meets a constant linear system: one Newton iteration per
    step, nothing computed in Python).  ``variant="cpp"``: a no-op prestep function (Exudyn's C++
    step plus one Python crossing); ``"interface"``: the prestep makes exactly the Exudyn API calls a
    time-varying run makes per step -- two fresh sparse ``MatrixContainer``s, three
    ``SetObjectParameter`` on the time-varying element, one state read and one force-vector update
    of the condensed case -- with ready, constant data.  The condensed case's constant stiffness −H
    is zeroed (without its per-step force vector it would be a negative spring)."""
    import exudyn as exu
    opts, model, qe, ve = _start(system)
    em = build_exudyn(model, qe, ve, mode="prestep", step=h)
    mbs, nu = em.mbs, model._nu
    cs = em.case_slice
    if em.case_object is not None:
        z = exu.MatrixContainer()
        z.SetWithDenseMatrix(np.zeros((cs.stop - cs.start,) * 2), useDenseMatrix=False)
        mbs.SetObjectParameter(em.case_object, "stiffnessMatrix", z)
    tv = mbs.GetObjectNumber("time_varying_couplings")
    em.table.set_grid(0.0, n_steps * h, n_steps)
    tK, tD = [a.copy() for a in em.table.triplets(h)]
    fv = em.table.f.copy()
    cvec = np.zeros(cs.stop - cs.start) if cs is not None else None
    sd = mbs.systemData

    def interface(m, t):
        a = exu.MatrixContainer()
        a.SetWithSparseMatrix(tK, numberOfRows=nu, numberOfColumns=nu, useDenseMatrix=False)
        b = exu.MatrixContainer()
        b.SetWithSparseMatrix(tD, numberOfRows=nu, numberOfColumns=nu, useDenseMatrix=False)
        m.SetObjectParameter(tv, "stiffnessMatrix", a)
        m.SetObjectParameter(tv, "dampingMatrix", b)
        m.SetObjectParameter(tv, "forceVector", fv)
        if cs is not None:
            np.asarray(sd.GetODE2Coordinates())[cs]
            m.SetObjectParameter(em.case_object, "forceVector", cvec)
        return True

    mbs.SetPreStepUserFunction(interface if variant == "interface" else (lambda m, t: True))

    def solve_one(st):
        mbs.SolveDynamic(st, solverType=exu.DynamicSolverType.GeneralizedAlpha, updateInitialValues=True,
                         storeSolver=False, showHints=False)

    wall, cpu, _ = _timed(lambda: _chunked(n_steps, h, opts, solve_one))
    return wall, cpu


def ivp_run(system, t_end: float, method: str):
    _, model, qe, ve = _start(system)
    ne = model.lay.ne
    Minv = np.linalg.inv(model.Me)

    def rhs(t, y):
        q, v = y[:ne], y[ne:]
        return np.concatenate([v, Minv @ model.total_force(t, q, v)])

    def jac(t, y):
        Jq, Jv = model.jacobian(t, y[:ne], y[ne:])
        J = np.zeros((2 * ne, 2 * ne))
        J[:ne, ne:] = np.eye(ne)
        J[ne:, :ne] = -Minv @ (model.Ke + Jq)
        J[ne:, ne:] = -Minv @ (model.Ce + Jv)
        return J

    wall, cpu, sol = _timed(lambda: solve_ivp(rhs, (0.0, t_end), np.concatenate([qe, ve]), method=method, jac=jac,
                                              rtol=1e-6, atol=1e-11))
    if not sol.success:
        raise RuntimeError(sol.message)
    return wall, cpu, sol.t.size - 1, sol.nfev


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="reduced", choices=("rigid", "reduced", "synthetic"))
    ap.add_argument("--periods", type=float, default=5.0, help="simulated time in differential mesh periods")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--coupling", default=TransientOptions().coupling, choices=("force", "prestep"))
    ap.add_argument("--case-coupling", default="condensed", choices=("condensed", "full"))
    ap.add_argument("--case-force", default=TransientOptions().case_force, choices=("linear", "user"))
    ap.add_argument("--rel-tol", type=float, default=TransientOptions().newton_rel_tol)
    ap.add_argument("--steps-per-period", type=int, default=None, help="default: the TransientOptions step")
    ap.add_argument("--no-ivp", action="store_true", help="skip solve_ivp")
    ap.add_argument("--floor", action="store_true",
                    help="also time the frozen-operator lower bounds (C++ step alone; + the per-step API calls)")
    a = ap.parse_args()
    system = system_for(a.case)
    f1 = max(m.f_mesh for m in system.meshes)
    opts = TransientOptions()
    spp = a.steps_per_period or opts.samples_per_period * opts.steps_per_sample
    h = 1.0 / (f1 * spp)
    n_steps = int(round(a.periods / f1 / h))
    t_end = n_steps * h
    print(f"case {a.case}: {system.n} linear DOFs, h = {h * 1e6:.3f} µs ({spp} steps per mesh period), {n_steps} steps, "
          f"t = {t_end * 1e3:.2f} ms; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    machine = Machine()
    ex = [exudyn_run(system, n_steps, h, a.coupling, a.case_coupling, a.rel_tol, a.case_force) for _ in range(a.repeat)]
    ex_wall = statistics.median(r[0] for r in ex)
    ex_cpu = statistics.median(r[1] for r in ex)
    info = ex[0][3]
    print(f"exudyn generalized-α ({a.coupling}, case {a.case_coupling}, {info['exudyn_coordinates']} Exudyn coordinates, "
          f"{info['condensed_case_dofs']} case DOFs condensed ({info.get('case_force')}), rel. tol {a.rel_tol:g}): median {1e6 * ex_wall / n_steps:.1f} µs/step "
          f"wall, {1e6 * ex_cpu / n_steps:.1f} µs/step CPU (min CPU {1e6 * min(r[1] for r in ex) / n_steps:.1f}), "
          f"{ex[0][2]:.2f} Python calls/step")
    print(f"  target <= 40 µs/step: {'met' if ex_cpu / n_steps <= 40e-6 else 'NOT met'} (CPU median)")
    if a.floor:
        for variant, label in (("cpp", "frozen operators, no-op prestep (C++ step + one crossing)"),
                               ("interface", "frozen operators + the per-step Exudyn API calls, ready data")):
            runs = [floor_run(system, n_steps, h, variant) for _ in range(a.repeat)]
            c = statistics.median(r[1] for r in runs)
            print(f"  floor, {label}: median {1e6 * c / n_steps:.1f} µs/step CPU "
                  f"({100 * c / ex_cpu:.0f} % of the real run; real / floor {ex_cpu / c:.1f}x)")
        print(f"  issue 29 targets: <= 100 µs/step CPU: {'met' if ex_cpu / n_steps <= 100e-6 else 'NOT met'}; "
              f"<= 2x the interface floor: {'met' if ex_cpu <= 2 * c else 'NOT met'}")
    print(machine.report())
    if a.no_ivp:
        return
    for method in ("BDF", "Radau"):
        runs = [ivp_run(system, t_end, method) for _ in range(max(1, a.repeat // 2))]
        w = statistics.median(r[0] for r in runs)
        c = statistics.median(r[1] for r in runs)
        print(f"solve_ivp {method:5s}: median {w:.3f} s wall, {c:.3f} s CPU, {runs[0][2]} steps "
              f"({1e6 * c / runs[0][2]:.1f} µs/step CPU), {runs[0][3]} rhs calls; exudyn is {c / ex_cpu:.1f}× faster (CPU), "
              f"{w / ex_wall:.1f}× (wall) over the same simulated time; target >= 10×: {'met' if c / ex_cpu >= 10 else 'NOT met'}")


if __name__ == "__main__":
    main()
