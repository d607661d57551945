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
# # Paper Figs 9–11: number of vibration isolators (3 … 18)
#
# Bearing-force RMS of the resultant (Eq. 31, on the total force and on the dynamic force) at the input
# and output shafts and the five encased planet bearings, and the LSCs B_p, B_m, as the number of
# isolators between inner and outer shell goes from 3 to 18 (7.3e6 N/m, 6.6e5 N·s/m each), on the
# reduced twin-layer case, with the paper's Fourier method and the exact periodic solver.
#
# Everything shown is read from the reproduction (`gearbox reproduce`, `mbs.studies.reproduce`): the studies,
# the verdict of each of the paper's claims by the rules written in its report, and the sensitivity of
# each claim to what the paper does not give.  If no reproduction is found it is computed first (with
# `VALIDATION_COARSE=1` on its quick settings).

# %% tags=["parameters"]
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(globals().get("__file__", "validation/x.py"))))
from _common import COARSE, FIGURES, REPRODUCTION, savefig, show_table, write_result  # noqa: E402

print(f"coarse={COARSE}  reproduction -> {REPRODUCTION}  figures -> {FIGURES}")

# %%
import matplotlib.pyplot as plt  # noqa: E402

from mbs.studies.reproduce import load_or_run  # noqa: E402

rep, data = load_or_run(REPRODUCTION, quick=COARSE, progress=False)
solvers = rep["meta"]["solvers"]
x = data.x("count")
print("counts:", x.astype(int).tolist(), " solvers:", solvers)

# %% [markdown]
# ## Figs 9–11 — the curves (solid: Fourier, dashed: exact; grey arrows: the paper's claims)

# %%
from pathlib import Path  # noqa: E402

fig_path = Path(REPRODUCTION) / "figures" / "reproduction_count.png"
img = plt.imread(fig_path)
fig, ax = plt.subplots(figsize=(14, 7.5))
ax.imshow(img)
ax.axis("off")
savefig(fig, "fig09_11_isolator_count")
plt.show() if "ipykernel" in sys.modules else plt.close(fig)

# %% [markdown]
# ## The claims of the section "Number of the Vibration Isolator", with their verdicts

# %%
rows = [r for r in rep["claims"] if r["id"].startswith("count.")]
table = []
for r in rows:
    row = {"claim": r["claim"], "paper": r["paper"]}
    for s in solvers:
        row[f"{s}"] = r["verdict"][s] + (f" / dyn. {r['verdict_dynamic'][s]}" if "verdict_dynamic" in r else "")
    row["why"] = (r["why"][solvers[0]] or "—")[:300]
    table.append(row)
show_table(table)

# %% [markdown]
# ## Sensitivity: the same claims under what the paper does not give

# %%
sens = [s for s in rep["sensitivity"] if s["claim"].startswith("count.")]
show_table([{"variant": s["variant"], "claim": s["claim"], "verdict": s["verdict"],
             "dynamic": s["verdict_dynamic"] or "—"} for s in sens] or [{"variant": "—", "claim": "—"}])
print(rep["answer"]["statement"])
print("count trends:", rep["answer"]["count trends (Figs 9-11)"])

# %% [markdown]
# **Reading the tables.**  With the train attached to the case physically, the static loads no longer
# change with the isolators, so the count acts only through the dynamics: the carrier journals' forces
# fall slightly with the count (the paper's direction), the encased planets' total RMS is their static
# mesh reaction and barely moves.  The verdict rule judges a trend per range against the scatter of the
# curve (see the report's rules); the `why` column gives the measured change and, for force claims, the
# line group that carries it.

# %%
write_result("paper_fig09_11_isolator_count", {
    "case": "reduced", "case_note": "reduced_case twin-layer case (via gearbox reproduce)", "coarse": COARSE,
    "counts": x.tolist(), "solvers": solvers, "table": table, "claims": rows, "sensitivity": sens,
    "curves": {f"{b} ({s}, {m})": data.force("count", b, m, "baseline", s).tolist()
               for s in solvers for m in ("total", "dynamic") for b in ("input", "output", "planet_enc_1")}})
