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
# # Paper Figs 12–14: isolator stiffness (10 … 800 N/µm)
#
# Bearing-force RMS (Eq. 31, total and dynamic) at the shafts and the encased planets, and B_p, B_m,
# for 18 isolators of 10 … 800 N/µm (damping 6.6e5 N·s/m), reduced twin-layer case, Fourier and exact.
# The paper's knees at 30 and 200 N/µm are grid points.  The paper explains them by a natural frequency
# approaching the excitation; the isolator roots table checks whether such a mode exists.
#
# Read from the reproduction (`gearbox reproduce`, `mbs.studies.reproduce`); computed first if missing.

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
x = data.x("stiffness")
print("stiffness [N/µm]:", x.tolist(), " solvers:", solvers)

# %% [markdown]
# ## Figs 12–14 — the curves and the line decomposition

# %%
from pathlib import Path  # noqa: E402

for name in ("reproduction_stiffness", "reproduction_lines_stiffness"):
    img = plt.imread(Path(REPRODUCTION) / "figures" / f"{name}.png")
    fig, ax = plt.subplots(figsize=(14, 7.5 if "lines" not in name else 5))
    ax.imshow(img)
    ax.axis("off")
    savefig(fig, f"fig12_14_{name}")
    plt.show() if "ipykernel" in sys.modules else plt.close(fig)

# %% [markdown]
# ## The claims of the section "Stiffness of the Vibration Isolator", Fig. 14 and the Conclusions

# %%
rows = [r for r in rep["claims"] if r["id"].startswith(("stiffness.", "conclusions."))]
table = []
for r in rows:
    row = {"claim": r["claim"], "paper": r["paper"]}
    for s in list(r["verdict"]):
        row[s] = r["verdict"][s] + (f" / dyn. {r['verdict_dynamic'][s]}" if "verdict_dynamic" in r else "")
    first = next(iter(r["why"]))
    row["why"] = (r["why"][first] or "—")[:300]
    table.append(row)
show_table(table)

# %% [markdown]
# ## The isolators' own roots (case alone) per damping, for 30–200 N/µm

# %%
roots = []
for c, a in rep["answer"]["isolator_roots"].items():
    roots.append({"isolator damping": c, "underdamped isolator roots": a.get("underdamped_roots", 0),
                  "smallest ζ": a.get("smallest_zeta_underdamped"),
                  "nearest excitation": (f"{a['line']} {a['line_Hz']:.4g} Hz: root {a['root_Hz']:.4g} Hz, ζ "
                                         f"{a['zeta']:.2g}, at {a['k_N_per_um']:.0f} N/µm" if a.get("line") else "—")})
show_table(roots)

# %% [markdown]
# ## Sensitivity: which assumptions give the knees?

# %%
sens = [s for s in rep["sensitivity"] if s["claim"].startswith(("stiffness.", "conclusions."))]
show_table([{"variant": s["variant"], "claim": s["claim"], "verdict": s["verdict"],
             "dynamic": s["verdict_dynamic"] or "—"} for s in sens] or [{"variant": "—", "claim": "—"}])
print(rep["answer"]["statement"])

# %% [markdown]
# **Reading the tables.**  The paper's knees need an underdamped isolator-dependent root crossing an
# excitation line between 30 and 200 N/µm.  At the paper's damping (6.6e5 N·s/m per isolator) the
# isolator roots are overdamped or far from the lines, and the damper force at the mesh frequencies is
# tens to hundreds of times the spring force, so the case's impedance at the mesh lines barely depends
# on the stiffness; the rows with less damping show what it would take.

# %%
write_result("paper_fig12_14_isolator_stiffness", {
    "case": "reduced", "case_note": "reduced_case twin-layer case (via gearbox reproduce)", "coarse": COARSE,
    "stiffness_N_per_um": x.tolist(), "solvers": solvers, "table": table, "claims": rows, "sensitivity": sens,
    "isolator_roots": roots,
    "curves": {f"{b} ({s}, {m})": data.force("stiffness", b, m, "baseline", s).tolist()
               for s in solvers for m in ("total", "dynamic") for b in ("input", "output", "planet_enc_1")}})
