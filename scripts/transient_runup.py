"""Run-up demo: the Exudyn transient from standstill to the operating speed.

    python scripts/transient_runup.py [CONFIG] --out out/runup --runup 0.2 --periods 40

The load end of the output shaft follows a smoothstep speed ramp from 0 to the operating speed
over ``--runup`` seconds (the ``c-load`` torsion spring of the train is the drive spring); input
and output torques are the operating ones throughout; every synchronous quantity (mesh stiffness
phase, errors, the carrier angle in the frame conversion) follows the kinematic time
s(t) = ∫ speed ratio dt.  The journal-bearing coefficients stay those of the operating point
(the linear model has no speed-dependent film).  Default config: the paper's gearbox with the
rigid-case limit.

Writes ``runup.png`` (speed ratio, carrier-journal and planet-bearing force magnitudes, one
differential mesh force) and ``runup.npz`` (t, speed ratio, the plotted histories), plus the
usual ``results.nc`` / ``summary.json`` of the whole record.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mbs import api  # noqa: E402
from mbs.model.config import load, loads  # noqa: E402
from mbs.post.results import Results  # noqa: E402
from mbs.solvers.transient import TransientOptions, run_transient  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default=None)
    ap.add_argument("--out", default="out/runup")
    ap.add_argument("--runup", type=float, default=0.2, help="ramp time [s]")
    ap.add_argument("--periods", type=int, default=40, help="differential mesh periods recorded at full speed")
    a = ap.parse_args(argv)
    cfg = load(a.config) if a.config else loads('[case]\nmodel = "rigid"\n')
    system = api.build_system(cfg)
    f1 = max(m.f_mesh for m in system.meshes)
    opts = TransientOptions(n_periods=a.periods, runup_time=a.runup, runup_start=0.0, record_runup=True,
                            samples_per_period=cfg.solver.samples_per_period)

    def progress(t, t_end, phase):
        print(f"\r{phase:10s} t = {1e3 * t:8.2f} / {1e3 * t_end:8.2f} ms", end="", file=sys.stderr)

    resp = run_transient(system, opts, progress=progress)
    print(file=sys.stderr)
    res = Results.from_response(resp, cfg.as_dict())
    out = Path(a.out)
    res.save(out, figures=False)
    model = resp.inertial_model
    ratio = np.array([model.kin(t)[1] for t in resp.t])
    mags = {n: np.hypot(*res.bearing[n]) for n in ("input", "planet_diff_1", "planet_enc_1") if n in res.bearing}
    mesh = res.mesh.get("sp1")
    np.savez(out / "runup.npz", t=resp.t, speed_ratio=ratio, **{f"F_{k}": v for k, v in mags.items()},
             P_sp1=mesh if mesh is not None else np.zeros(0))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True, constrained_layout=True)
    axs[0].plot(resp.t, ratio)
    axs[0].set_ylabel("speed / operating speed")
    for k, v in mags.items():
        axs[1].plot(resp.t, v, lw=0.6, label=k)
    axs[1].set_ylabel("|F| bearing [N]")
    axs[1].legend(fontsize=7)
    if mesh is not None:
        axs[2].plot(resp.t, mesh, lw=0.4)
        axs[2].set_ylabel("P sp1 [N]")
    axs[2].set_xlabel("time [s]")
    fig.suptitle("run-up: Exudyn transient, inertial frame")
    fig.savefig(out / "runup.png", dpi=110)
    print(f"wrote {out}/runup.png, runup.npz, results.nc, summary.json "
          f"({resp.meta['steps']} steps, {resp.meta['us_per_step']:.0f} µs/step)")


if __name__ == "__main__":
    main()
