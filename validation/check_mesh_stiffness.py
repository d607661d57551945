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
# # Check: mesh-stiffness Fourier series (paper Eq. 8–9) vs the exact contact-line length
#
# **Reference.**  For a helical mesh of constant stiffness per unit contact-line length, k(t) is
# proportional to the total length of the contact lines in the plane of action (rectangle εα × b,
# lines inclined by the base helix angle, one base pitch apart).  `mbs.model.gears.exact_contact_length`
# integrates that length directly (4000 face strips); its Fourier coefficients are compared with
# Eq. 9 (A_k, B_k, including the phase) for the four meshes of the gearbox, with εβ the overlap
# ratio of ONE helix (width b/2) of the herringbone — the reading of Eq. 9 under which it is exact.
# Also checked: the closed form of the harmonic magnitudes 2|sin(kπεα) sin(kπεβ)|/(k²π²εαεβ) and the
# percentages for s1–p derived independently from it (2.670, 0.231, 0.356, 0.030, 0.060 % of the mean).
#
# **Tolerance** 2e-5 of the mean stiffness per harmonic (face discretisation + 4096-point sampling);
# the derived percentages to their printed 1e-3 %.

# %% tags=["parameters"]
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(globals().get("__file__", "validation/x.py"))))
from _common import COARSE, FIGURES, savefig, show_table, write_result  # noqa: E402

N_TIME = 1024 if COARSE else 4096
TOL = 2e-5 if not COARSE else 5e-5      # coarser time sampling at CI size
print(f"coarse={COARSE}  time samples={N_TIME}  tolerance={TOL:g}  figures -> {FIGURES}")

# %%
import math  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mbs.model import gears as G  # noqa: E402

AN, BETA, MN = math.radians(20), math.radians(25), 2.5e-3
MESHES = {"s1–p (diff. ext.)": (41, 94, False, 0.120), "p–r1 (diff. int.)": (94, 229, True, 0.120),
          "s2–m (enc. ext.)": (91, 59, False, 0.160), "m–r2 (enc. int.)": (59, 209, True, 0.160)}
tau = np.arange(N_TIME) / N_TIME
rows, worst = [], 0.0
for name, (z1, z2, internal, b) in MESHES.items():
    ea = G.transverse_contact_ratio(z1, z2, MN, AN, BETA, internal)
    eb = G.overlap_ratio(b / 2, MN, BETA)
    L = G.exact_contact_length(tau, ea, eb)
    c = np.fft.rfft(L) / len(L)
    A, B = G.fourier_coefficients(ea, eb, 5)
    err = np.abs(2 * c[1:6] - (A - 1j * B))
    h = np.arange(1, 6)
    closed = 2 * np.abs(np.sin(h * np.pi * ea) * np.sin(h * np.pi * eb)) / (h ** 2 * np.pi ** 2 * ea * eb)
    worst = max(worst, float(err.max()))
    rows.append({"mesh": name, "εα": round(ea, 4), "εβ (b/2)": round(eb, 4), "mean (exact)": f"{c[0].real:.5f}",
                 "|harmonics| Eq. 9 [% of mean]": ", ".join(f"{100 * x:.3f}" for x in np.hypot(A, B)),
                 "max |Eq. 9 − exact|": f"{err.max():.1e}",
                 "closed form dev.": f"{np.abs(np.hypot(A, B) - closed).max():.0e}", "pass": bool(err.max() < TOL)})
show_table(rows)
A, B = G.fourier_coefficients(1.5366, 3.2286, 5)
notes = [2.670, 0.231, 0.356, 0.030, 0.060]
notes_dev = float(np.abs(100 * np.hypot(A, B) - notes).max())
print(f"derived s1–p harmonics {notes} %: max deviation {notes_dev:.1e} % (tolerance 1e-3 %)")

# %%
ea = G.transverse_contact_ratio(41, 94, MN, AN, BETA, False)
eb = G.overlap_ratio(0.060, MN, BETA)
t2 = np.linspace(0, 2, 801)
ms = G.MeshStiffness(1.0, *G.fourier_coefficients(ea, eb, 5))
fig, ax = plt.subplots(figsize=(7, 3.5), constrained_layout=True)
ax.plot(t2, G.exact_contact_length(t2, ea, eb), label="exact contact-line length")
ax.plot(t2, ms(t2), "--", label="Eq. 8, 5 harmonics")
ax.set_xlabel("mesh time t / T_m")
ax.set_ylabel("k(t) / k̄")
ax.set_title("s1–p mesh, one helix")
ax.legend()
savefig(fig, "check_mesh_stiffness_s1p")
plt.show() if "ipykernel" in sys.modules else plt.close(fig)

# %% [markdown]
# With εβ = 3.23 per helix the ripple is only ≈ 2.7 % of the mean: the herringbone meshes are
# nearly constant-stiffness, which is why ΔK·ΔX (dropped by the paper's Eq. 27) is a second-order
# term except where it beats against large static deflections (see `check_solvers.py`).

# %%
write_result("check_mesh_stiffness", {"tolerance": TOL, "worst_abs_error": worst, "notes_max_dev_pct": notes_dev,
                                      "table": rows})
