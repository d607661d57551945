# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Check: transient vs Fourier vs exact periodic on the same model
#
# One assembled system (paper baseline, rigid-case limit, gravity and all errors on), three solvers:
#
# * `transient` — Exudyn generalized-α time integration in the inertial frame (keeps ΔK·ΔX, exact
#   fixed-frame carrier journals on the turning carrier), started from the Fourier state and run
#   until steady;
# * `exact` — harmonic balance of the same linear periodically time-varying system (ΔK·ΔX and the
#   exact 2fH journal-frame coupling);
# * `fourier` — the paper's method (Eq. 27: mean stiffness on the left, LTI carrier-journal
#   coupling of Eq. 5).
#
# Fourier and exact are evaluated on the transient's time grid, so the three histories are compared
# sample by sample.
#
# **Tolerances (transient vs exact, the same equations).**  1 % on every bearing RMS, 1e-2 on each
# LSC B, 2 % on the largest sample-by-sample force difference relative to the bearing's dynamic
# range; the residual is the time-step error of generalized-α (≈ (ωh)²/12 per line) and the
# not-quite-decayed start transient.  **Fourier vs exact** is not expected to agree: the difference
# is the paper's LTI approximation, shown, not bounded (except the planet bearings, dominated by
# their static load: 1 %).

# %% tags=["parameters"]
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(globals().get("__file__", "validation/x.py"))))
from _common import COARSE, FIGURES, RIGID_TOML, savefig, show_table, write_result  # noqa: E402

N_PERIODS, SETTLE_S = (40, 0.02) if COARSE else (400, 0.2)
RMS_TOL, LSC_TOL, SAMPLE_TOL, PLANET_FOURIER_TOL = 0.01, 1e-2, 0.02, 0.01   # LSC_TOL: relative to B − 1
print(f"coarse={COARSE}  window={N_PERIODS} mesh periods  figures -> {FIGURES}")

# %%
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mbs import api  # noqa: E402
from mbs.model.config import loads  # noqa: E402
from mbs.post.metrics import lsc_rel_diff  # noqa: E402
from mbs.post.results import Results  # noqa: E402
from mbs.solvers.fourier import run_fourier  # noqa: E402
from mbs.solvers.exact import run_periodic  # noqa: E402
from mbs.solvers.transient import TransientOptions, run_transient  # noqa: E402

cfg = loads(RIGID_TOML)
system = api.build_system(cfg)
api.check_stability(system)
tr = Results.from_response(run_transient(system, TransientOptions(n_periods=N_PERIODS, initial="fourier",
                                                              settle=SETTLE_S)))
t = tr.t
fo = Results.from_response(run_fourier(system, t=t))
ex = Results.from_response(run_periodic(system, t=t))
print(f"window {t[0]:.4f} … {t[-1]:.4f} s, {len(t)} samples; exact residual "
      f"{ex.response.meta['time_domain_residual']:.1e}")

# %%
rows, checks = [], {}
for name in fo.bearing:
    a, b, c = tr.rms_resultant(name), ex.rms_resultant(name), fo.rms_resultant(name)
    Ft, Fe = tr.bearing[name], ex.bearing[name]
    span = max(np.ptp(Fe[0]), np.ptp(Fe[1]), 1e-9)
    dmax = float(np.abs(Ft - Fe).max() / span)
    ok = abs(a / b - 1) <= RMS_TOL and dmax <= SAMPLE_TOL
    if name.startswith("planet"):
        ok_f = abs(c / b - 1) <= PLANET_FOURIER_TOL
    else:
        ok_f = None
    checks[name] = {"transient_vs_exact_rms": a / b - 1, "sample_max_rel": dmax, "fourier_vs_exact_rms": c / b - 1}
    rows.append({"bearing RMS [N]": name, "transient": a, "exact": b, "Fourier (paper)": c,
                 "transient − exact": f"{a / b - 1:+.3%}", "max |ΔF| / range": f"{dmax:.2%}",
                 "Fourier − exact": f"{c / b - 1:+.2%}",
                 "pass": ok and (ok_f is not False)})
for st in ("differential", "encased"):
    a, b, c = tr.lsc(st)["B"], ex.lsc(st)["B"], fo.lsc(st)["B"]
    checks[f"B_{st}"] = {"transient": a, "exact": b, "fourier": c, "transient_vs_exact_of_B_minus_1": lsc_rel_diff(a, b)}
    rows.append({"bearing RMS [N]": f"LSC B {st}", "transient": a, "exact": b, "Fourier (paper)": c,
                 "transient − exact": f"{lsc_rel_diff(a, b):+.2%} of B − 1", "max |ΔF| / range": "",
                 "Fourier − exact": f"{lsc_rel_diff(c, b):+.1%} of B − 1", "pass": abs(lsc_rel_diff(a, b)) <= LSC_TOL})
show_table(rows)

# %%
fig, axs = plt.subplots(2, 1, figsize=(8, 6), constrained_layout=True)
sel = t <= t[0] + 10 / system.frequencies_Hz["f1"]
for ax, name in zip(axs, ("output", "planet_enc_1")):
    for r, lab, ls in ((tr, "transient", "-"), (ex, "exact", "--"), (fo, "Fourier (paper)", ":")):
        ax.plot((t[sel] - t[0]) * 1e3, r.bearing_force(name, "Y")[sel], ls, label=lab)
    ax.set_title(f"{name} bearing, Y")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("force [N]")
axs[0].legend(fontsize=8)
savefig(fig, "check_solvers_histories")
plt.show() if "ipykernel" in sys.modules else plt.close(fig)

# %% [markdown]
# Transient and exact solve the same periodically time-varying equations and agree; the paper's
# Fourier method differs from both at the carrier journals (input/output) and in the
# differential-stage LSC: that is the effect of dropping ΔK·ΔX (Eq. 27) and of the LTI frame coupling
# of Eq. 5, quantified in `tests/test_transient_full.py` and in the sensitivity rows of the paper
# notebooks.  The planet bearings, dominated by their static load, agree within 1 %.

# %%
write_result("check_solvers", {"tolerances": {"rms": RMS_TOL, "lsc": LSC_TOL, "sample": SAMPLE_TOL,
                                              "planet_fourier": PLANET_FOURIER_TOL},
                               "checks": checks, "table": rows})
