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
# # Check: planetary natural frequencies vs Lin & Parker (1999) and Cooley & Parker (2012)
#
# **Sources.**  J. Lin, R. G. Parker, *Analytical characterization of the unique properties of
# planetary gear free vibration*, J. Vib. Acoust. 121 (1999) 316–321, Table 1 (parameters) and
# Table 2 (natural frequencies, N = 3, 4, 5; also Lin 2000 thesis Table 3.1).  C. G. Cooley,
# R. G. Parker, *Vibration properties of high-speed planetary gears with gyroscopic effects*,
# J. Vib. Acoust. 134 (2012) 061014, Tables 1–2 at Ω_c = 0 (dimensionless ω/√(k_p/m_p)).
# Numbers as quoted by the open reproductions github.com/gfsReboucas/Drivetrain(-python); the same
# tables are asserted in `tests/test_literature_planetary.py`.
#
# **Tolerance: 0.1 %** per frequency (table rounding to 0.1 Hz / 4 significant digits).
#
# **Model.**  `mbs.model.lumped` (the `[lumped_stage]` form of the package): 3 DOF per member, mesh springs on
# the lines of action.  The radii are chosen to close the line-of-action geometry
# (r_s + r_p = R cos α), see the module docstring of the test; the radii do not enter the
# literature model.

# %% tags=["parameters"]
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(globals().get("__file__", "validation/x.py"))))
from _common import COARSE, FIGURES, savefig, show_table, write_result  # noqa: E402

TOLERANCE = 1e-3
print(f"coarse={COARSE} (this check is the same at any resolution)  figures -> {FIGURES}")

# %%
import dataclasses  # noqa: E402
import math  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mbs.model.config import LumpedStage  # noqa: E402
from mbs.model.lumped import build_lumped_stage  # noqa: E402
from mbs.solvers.modal import run_modal  # noqa: E402
from mbs.model.system import assemble  # noqa: E402

LP99 = dict(alpha=24.6, radii=(77.4e-3 / 2, 100.3e-3 / 2), params=dict(
    mass_sun=0.4, mass_ring=2.35, mass_carrier=5.43, mass_planet=0.66,
    I_r2_sun=0.39, I_r2_ring=3.0, I_r2_carrier=6.29, I_r2_planet=0.61,
    k_mesh_sun=5e8, k_mesh_ring=5e8, k_bearing_sun=1e8, k_bearing_ring=1e8, k_bearing_carrier=1e8,
    k_bearing_planet=1e8, k_torsion_sun=0.0, k_torsion_ring=1e9, k_torsion_carrier=0.0), scale=1.0, table={
    3: ([0.0, 1475.7, 1930.3, 2658.3, 7462.8, 11775.3], [743.2, 1102.4, 1896.0, 2276.4, 6986.3, 9647.9], []),
    4: ([0.0, 1536.6, 1970.6, 2625.7, 7773.6, 13071.1], [727.0, 1091.0, 1892.8, 2342.5, 7189.9, 10437.6],
        [1808.2, 5963.8, 6981.7]),
    5: ([0.0, 1567.4, 2006.1, 2614.8, 8065.4, 14253.1], [710.0, 1072.0, 1888.1, 2425.3, 7382.4, 11172.3],
        [1808.2, 5963.8, 6981.7])})
CP12 = dict(alpha=20.0, radii=(55.75e-3 / 2, 27.0e-3 / 2), params=dict(
    mass_sun=3.0, mass_ring=7.64, mass_carrier=12.0, mass_planet=1.86,
    I_r2_sun=1.75, I_r2_ring=8.09, I_r2_carrier=6.80, I_r2_planet=1.25,
    k_mesh_sun=100e6, k_mesh_ring=100e6, k_bearing_sun=20e6, k_bearing_ring=100e6, k_bearing_carrier=50e6,
    k_bearing_planet=10e6, k_torsion_sun=20e6, k_torsion_ring=100e6, k_torsion_carrier=100e6),
    scale=math.sqrt(10e6 / 1.86) / (2 * math.pi), table={
    3: ([0.9296, 1.090, 1.358, 1.931, 5.566, 7.741], [0.7432, 1.018, 1.265, 1.487, 4.976, 6.282], []),
    4: ([0.9077, 1.046, 1.317, 2.013, 5.809, 8.383], [0.7199, 1.001, 1.317, 1.481, 5.153, 6.488],
        [0.9617, 4.320, 5.672]),
    5: ([0.8802, 1.019, 1.281, 2.090, 6.030, 8.986], [0.6992, 0.9863, 1.344, 1.496, 5.317, 6.693],
        [0.9617, 4.320, 5.672])})


def model_frequencies(src, n):
    a = math.radians(src["alpha"])
    rs, rp = src["radii"]
    R = (rs + rp) / math.cos(a)
    p = dataclasses.replace(LumpedStage(), n_planets=n, pressure_angle_sun=a, pressure_angle_ring=a,
                            base_radius_sun=rs, base_radius_planet=rp, carrier_radius=R,
                            base_radius_ring=rs + 2 * rp, **src["params"])
    return np.sort(run_modal(assemble(build_lumped_stage(p)), damped=False).natural_frequencies_Hz)


def table_frequencies(src, n):
    rot, tra, pla = src["table"][n]
    f = list(rot) + [x for x in tra for _ in range(2)] + [x for x in pla for _ in range(n - 3)]
    return np.sort(np.array(f) * src["scale"])


rows, worst = [], {}
for name, src in (("Lin & Parker 1999", LP99), ("Cooley & Parker 2012", CP12)):
    for n in (3, 4, 5):
        ours, ref = model_frequencies(src, n), table_frequencies(src, n)
        assert len(ours) == len(ref), (name, n, len(ours), len(ref))
        nz = ref > 0
        dev = np.abs(ours[nz] - ref[nz]) / ref[nz]
        worst[f"{name} N={n}"] = float(dev.max())
        k = int(np.argmax(dev))
        rows.append({"source": name, "N": n, "modes": len(ref), "max deviation": f"{dev.max():.3%}",
                     "at": f"{ours[nz][k]:.2f} vs {ref[nz][k]:.2f} Hz", "tolerance": f"{TOLERANCE:.1%}",
                     "pass": bool(dev.max() <= TOLERANCE)})
show_table(rows)

# %%
fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
ref, ours = table_frequencies(LP99, 5), model_frequencies(LP99, 5)
ax.plot(ref, ours, "o")
ax.plot([0, ref.max()], [0, ref.max()], "k--", lw=0.7)
ax.set_xlabel("Lin & Parker 1999 Table 2, N = 5 [Hz]")
ax.set_ylabel("mbs.model.lumped [Hz]")
savefig(fig, "check_planetary_modes_lp99")
plt.show() if "ipykernel" in sys.modules else plt.close(fig)

# %% [markdown]
# For N = 4 three LP99 entries differ by more than rounding (≤ 0.037 %); the MATLAB reproduction
# gets the same values as we do, so that is the table.  The mode-type classification
# (rotational / translational / planet) and multiplicities are asserted in
# `tests/test_literature_planetary.py`.

# %%
write_result("check_planetary_modes", {"tolerance": TOLERANCE, "max_relative_deviation": worst, "table": rows})
