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
# # Paper Figs 7–8: load sharing coefficients per mesh, both stages
#
# LSC variant (README, Eq. 28–30): per complete mesh period k and planet i,
# b_i(k) = N·max_k P_i / Σ_j max_k P_j; the figures show b_i(k), the table the range over all planets
# and periods (what the paper quotes) and B = max_i max_k |b_i(k) − 1| + 1.

# %% tags=["parameters"]
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(globals().get("__file__", "validation/x.py"))))
from _common import (CASE, CASE_NOTE, COARSE, FIGURES, claim_verdicts, savefig, solver_rows,  # noqa: E402
                     show_table, variant_rows, write_result)

N_PERIODS, SAMPLES = (200, 16) if COARSE else (1600, 32)
N_PERIODS_EXACT = 100 if COARSE else 400
print(f"coarse={COARSE}  figures -> {FIGURES}")

# %%
import matplotlib.pyplot as plt  # noqa: E402

from mbs import api  # noqa: E402
from mbs.model.config import loads  # noqa: E402
from mbs.post.plots import lsc_figure  # noqa: E402

print("case model:", CASE, "—", CASE_NOTE)
prefix = ""
solver_toml = f"[solver]\nn_mesh_periods = {N_PERIODS}\nsamples_per_period = {SAMPLES}\n"
cfg = loads(prefix + solver_toml)
system = api.build_system(cfg)
res = api.run(cfg, system=system)

for stage, name in (("differential", "fig07_lsc_differential"), ("encased", "fig08_lsc_encased")):
    fig = lsc_figure(res, stage)
    savefig(fig, name)
    plt.show() if "ipykernel" in sys.modules else plt.close(fig)

# %%
PAPER = {("differential", "external"): (0.974, 1.032), ("differential", "internal"): (0.917, 1.133),
         ("encased", "external"): (0.957, 1.029), ("encased", "internal"): (0.966, 1.018)}
WHY = {
    "differential": "pin error 6.4 µm on planet 1 (ISO 1328 f_pt, grade 5), mesh phasing (Parker 2004), "
                    "Fourier solver drops ΔK·ΔX (see exact row below)",
    "encased": f"pin error 6.4 µm on planet 1; s2/r2 supports (1e8 N/m) referenced to the {CASE} case at the "
               "encased plane; the paper's case compliance and errors are not published",
}


def lsc_rows(r):
    out = {}
    for (stage, kind) in PAPER:
        L = r.lsc(stage)
        out[f"{stage} {kind}"] = L[f"{kind}_range"]
        out[f"{stage} B"] = L["B"]
    return out


ours = lsc_rows(res)
rows = []
for (stage, kind), (lo, hi) in PAPER.items():
    a, b = ours[f"{stage} {kind}"]
    rows.append({"stage / mesh": f"{stage} {kind}", "paper range": f"{lo:.3f} – {hi:.3f}",
                 "ours": f"{a:.3f} – {b:.3f}", "difference (min, max)": f"{a - lo:+.3f}, {b - hi:+.3f}",
                 "assumption": WHY[stage]})
rows.append({"stage / mesh": "B_p > B_m (differential shares worse)", "paper range": "yes (1.133 vs 1.029)",
             "ours": f"{'yes' if ours['differential B'] > ours['encased B'] else 'no'} "
                     f"({ours['differential B']:.3f} vs {ours['encased B']:.3f})",
             "difference (min, max)": f"{ours['differential B'] - ours['encased B']:+.3f}",
             "assumption": WHY["encased"]})
print(f"Case used: {CASE} ({CASE_NOTE}).")
show_table(rows)

# %% [markdown]
# ## Sensitivity: pin position error, mesh damping, bearing theory, solver
#
# The pin position error (the only planet-specific error in our error set) is what makes the
# planets share unequally; the table shows the LSC with it removed and doubled, with ζ_mesh moved
# across Kahraman's range, with the short-bearing theory, with the paper's forms of the train-case
# seam (the floating-member supports to ground; all four paper forms: what this program computed
# before the seam was written physically), and with the exact periodic solver (ΔK·ΔX) on a shorter
# window.

# %%
variants = {
    "baseline": "",
    "pin error 0": '[errors]\npin_position_error = "0 m"\n',
    "pin error 12.8 µm": '[errors]\npin_position_error = "12.8 um"\n',
    "mesh ζ = 0.03": "[mesh]\ndamping_ratio = 0.03\n",
    "mesh ζ = 0.10": "[mesh]\ndamping_ratio = 0.10\n",
    "short-bearing theory": '[bearings]\ntheory = "short"\n',
    "supports to ground (Eqs. 19/21)": '[coupling]\nsupport_reference = "ground"\n',
    "paper forms (no tilt, Eq. 5, supports to ground, pins at bore masters)":
        '[coupling]\ncarrier_tilt = false\ncarrier_bearing_coupling = "paper"\nsupport_reference = "ground"\n'
        'encased_pins = "bore_master"\n',
}


def sens_row(r):
    return {k: (f"{v[0]:.3f} – {v[1]:.3f}" if isinstance(v, list) else v)
            for k, v in lsc_rows(r).items() if "B" in k or "internal" in k}


sens = variant_rows(variants, lambda extra: api.run(loads(prefix + solver_toml + extra)), sens_row, res)
# The two solvers on one system of the case above, on a shorter window (the exact one takes seconds).
sens += solver_rows(N_PERIODS_EXACT, SAMPLES, sens_row)
show_table(sens)

# %% [markdown]
# **Reading the tables.**  With the paper's method (Fourier, Eq. 27) our differential-stage ranges
# are close to the paper's (B ≈ 1.14 vs 1.133); the exact solver, which keeps ΔK·ΔX, shares the
# differential load much more evenly (B ≈ 1.005), so much of the paper's differential-stage LSC may
# be an artefact of its LTI approximation.  The encased-stage LSC depends on where the floating
# members' supports push: against the case at the encased plane (default) B_m is near the paper's
# 1.03–1.04; against the ground (the paper's Eqs. 19/21 as written) the inner shell's static roll and
# sway under the ~59 kN·m reaction torque moves the case-held pins against the grounded s2/r2 and B_m
# rises by ~0.1 (row "supports to ground"; with all four paper forms it was 1.30 on the reduced case).
# The assumed pin error (the paper gives none) moves B_m by a few 0.01.  The differential pin error
# has no effect: the differential sun s1 floats freely (Eq. 15 has no support spring), and with three
# planets a floating sun compensates one planet's position error exactly.

# %% [markdown]
# ## The paper's claims of these figures, with the reproduction's verdicts
#
# Read from the reproduction (`gearbox reproduce`; computed first if missing), which judges every claim by
# the rules written in its report, on the Fourier and the exact solver.

# %%
verdicts = claim_verdicts(("fig7.", "fig8."))
show_table(verdicts)

# %%
write_result("paper_fig07_08_lsc", {"case": CASE, "case_note": CASE_NOTE, "coarse": COARSE,
                                    "ours": ours, "paper": {f"{s} {k}": v for (s, k), v in PAPER.items()},
                                    "table": rows, "sensitivity": sens, "verdicts": verdicts})
