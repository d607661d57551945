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
# # Check: the case FE (`reduced_case.fe`) vs analytic solutions, and Craig-Bampton vs full FE
#
# 1. **FE vs analytic** (`reduced_case.fe`, Tet10 and Tet4): first bending frequency of a steel
#    cantilever (L = 1 m, 50 × 50 mm) vs Euler-Bernoulli, f₁ = 1.8751²/(2πL²)·√(EI/ρA); first axial
#    mode of a free-free bar vs c/2L.  **Tolerance**: Tet10 within 1 % of Euler-Bernoulli at
#    L/h = 20 (shear/rotary inertia and mesh error); axial within 0.2 %.
# 2. **Craig-Bampton vs full FE** (`reduced_case.reduction.craig_bampton`): the same cantilever
#    with one RBE2 master at the tip; the reduced model's lowest frequencies vs the full FE model's
#    with the same tip master, as the modal cutoff rises.  **Tolerance**: 0.5 % on every full-FE
#    mode below half the cutoff (the usual rule: keep fixed-interface modes to twice the highest frequency of interest; CB converges from above).
#
# The paper's FE (828 873 nodes, Tet10 twin-layer case) and its condensation are not reproduced here.

# %% tags=["parameters"]
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(globals().get("__file__", "validation/x.py"))))
from _common import COARSE, FIGURES, show_table, write_result  # noqa: E402

MESH10 = [(10, 1, 1), (20, 2, 2)] if COARSE else [(10, 1, 1), (20, 2, 2), (40, 3, 3)]
TOL_BEND, TOL_AXIAL, TOL_CB = 0.01, 2e-3, 5e-3
print(f"coarse={COARSE}  figures -> {FIGURES}")

# %%
import math  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

from reduced_case import fe  # noqa: E402

E, RHO, H, L = fe.STEEL.E, fe.STEEL.rho, 0.05, 1.0


def cantilever(order, n):
    nodes, el = fe.box_tet4((L, H, H), n)
    if order == 2:
        nodes, el = fe.tet4_to_tet10(nodes, el)
    K, M = fe.assemble(nodes, el)
    return nodes, el, K, M


def clamped_f(nodes, K, M, k=2):
    fixed = np.where(nodes[:, 0] < 1e-9)[0]
    mask = np.ones(K.shape[0], bool)
    mask[(3 * fixed[:, None] + np.arange(3)).ravel()] = False
    w2 = spla.eigsh(K[mask][:, mask].tocsc(), k, M[mask][:, mask].tocsc(), sigma=0, which="LM",
                    return_eigenvectors=False)
    return np.sort(np.sqrt(np.abs(w2)) / (2 * np.pi))


f_eb = 1.875104068711961 ** 2 / (2 * math.pi * L ** 2) * math.sqrt(E * H ** 4 / 12 / (RHO * H * H))
rows = []
for order, meshes in ((2, MESH10), (1, [(20, 2, 2), (40, 4, 4)])):
    for n in meshes:
        nodes, el, K, M = cantilever(order, n)
        f = clamped_f(nodes, K, M)[0]
        rows.append({"check": f"cantilever bending, Tet{10 if order == 2 else 4} {n}", "FE [Hz]": f,
                     "analytic [Hz]": f_eb, "deviation": f"{f / f_eb - 1:+.2%}",
                     "tolerance": f"{TOL_BEND:.0%}" if order == 2 and n == MESH10[-1] else "(convergence)",
                     "pass": bool(abs(f / f_eb - 1) < TOL_BEND) if order == 2 and n == MESH10[-1] else ""})
nodes, el = fe.tet4_to_tet10(*fe.box_tet4((L, 0.04, 0.04), (16, 1, 1)))
K, M = fe.assemble(nodes, el)
f_ax = math.sqrt(E / RHO) / (2 * L)
w2 = spla.eigsh(K.tocsc(), 6, M.tocsc(), sigma=(2 * np.pi * f_ax) ** 2, which="LM", return_eigenvectors=False)
fa = np.sqrt(np.abs(w2)) / (2 * np.pi)
fa = fa[np.argmin(np.abs(fa / f_ax - 1))]
rows.append({"check": "free-free bar, 1st axial, Tet10 (16,1,1)", "FE [Hz]": fa, "analytic [Hz]": f_ax,
             "deviation": f"{fa / f_ax - 1:+.3%}", "tolerance": f"{TOL_AXIAL:.1%}",
             "pass": bool(abs(fa / f_ax - 1) < TOL_AXIAL)})
show_table(rows)
fe_pass = all(r["pass"] for r in rows if r["pass"] != "")

# %% [markdown]
# ## Craig-Bampton vs full FE

# %%
import scipy.linalg as sla

from reduced_case.reduction import Master, craig_bampton

nodes, el, K, M = cantilever(2, (20, 2, 2))
tip = np.where(nodes[:, 0] > L - 1e-9)[0]
root = np.where(nodes[:, 0] < 1e-9)[0]
master = Master("tip", np.array([L, H / 2, H / 2]), tip)
cb_rows = []
f_full = None
for f_cut in ([2000.0, 6000.0] if COARSE else [1000.0, 2000.0, 4000.0, 8000.0]):
    rb, (Kf, Mf) = craig_bampton(K, M, nodes, [master], root, f_cut, full_matrices=True)
    f_red = np.sqrt(np.abs(sla.eigvalsh(rb.K, rb.M))) / (2 * np.pi)
    if f_full is None:
        w2 = spla.eigsh(Kf.tocsc(), 8, Mf.tocsc(), sigma=0, which="LM", return_eigenvectors=False)
        f_full = np.sort(np.sqrt(np.abs(w2)) / (2 * np.pi))
    sel = f_full < f_cut / 2
    dev = f_red[: len(f_full)][sel] / f_full[sel] - 1 if sel.any() else np.array([0.0])
    cb_rows.append({"cutoff [Hz]": f_cut, "modes kept": rb.n_modes, "full-FE modes < cutoff/2": int(sel.sum()),
                    "max deviation": f"{np.abs(dev).max():.3%}", "min deviation": f"{dev.min():+.3%}",
                    "tolerance": f"{TOL_CB:.1%}", "pass": bool(np.abs(dev).max() < TOL_CB)})
show_table(cb_rows)
cb = {"rows": cb_rows, "pass": all(r["pass"] for r in cb_rows)}

# %%
write_result("check_fe_case", {"fe_rows": rows, "fe_pass": fe_pass, "craig_bampton": cb})
