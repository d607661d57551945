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
# # Paper Figs 5–6: output-shaft and encased planet-1 bearing forces
#
# Baseline of the paper: 18 isolators, 3183 N·m, 3000 r/min, Fourier steady state (Eq. 27).
# Time response in Z and Y, amplitude spectra with the characteristic frequencies f1, f2, fH, fp,
# fr1, fs2, fm, fr2 marked.  The notebook ends with the paper-vs-ours table and a sensitivity
# check of the assumptions that move these numbers most.

# %% tags=["parameters"]
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(globals().get("__file__", "validation/x.py"))))
from _common import (CASE, CASE_NOTE, COARSE, FIGURES, claim_verdicts, savefig, solver_rows,  # noqa: E402
                     show_table, variant_rows, write_result)

# window in differential mesh periods (f1 = 1944 Hz): 1600 = 0.82 s ≈ 2.1 carrier revolutions
N_PERIODS, SAMPLES = (400, 16) if COARSE else (1600, 32)
N_PERIODS_EXACT = 60 if COARSE else 400        # the exact periodic solver, for the sensitivity row
print(f"coarse={COARSE}  figures -> {FIGURES}")

# %%
import numpy as np  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from mbs import api  # noqa: E402
from mbs.model.config import loads  # noqa: E402
from mbs.post.plots import bearing_figure  # noqa: E402

print("case model:", CASE, "—", CASE_NOTE)
solver_toml = f"[solver]\nn_mesh_periods = {N_PERIODS}\nsamples_per_period = {SAMPLES}\n"
base_toml = solver_toml
cfg = loads(base_toml)
system = api.build_system(cfg)
res = api.run(cfg, system=system)
freqs = system.frequencies_Hz
print({k: round(v, 3) for k, v in freqs.items()})

# %% [markdown]
# ## Fig 5 — output-shaft bearing

# %%
fig = bearing_figure(res, "output", fmax_Hz=5 * freqs["f1"])
savefig(fig, "fig05_output_bearing")
plt.show() if "ipykernel" in sys.modules else plt.close(fig)

# %% [markdown]
# ## Fig 6 — first planet bearing of the encased stage

# %%
fig = bearing_figure(res, "planet_enc_1", fmax_Hz=3 * freqs["f2"])
savefig(fig, "fig06_planet_enc_1_bearing")
plt.show() if "ipykernel" in sys.modules else plt.close(fig)


# %%
def line_amplitude(r, name, d, f0):
    """Largest spectral amplitude within ±1.5 bins of f0 [N]."""
    f, a = r.spectrum(name, d)
    df = f[1] - f[0]
    sel = np.abs(f - f0) <= 1.5 * df
    return float(a[sel].max()) if sel.any() else float("nan")


BASE = ("f1", "f2", "fH", "fp", "fr1", "fs1", "fs2", "fm")
LINES = dict({k: freqs[k] for k in BASE},
             **{f"{h}{k}": h * freqs[k] for k in ("f1", "f2") for h in range(2, 6)},
             **{f"{a}{sgn}{b}": freqs[a] + (1 if sgn == "+" else -1) * freqs[b]
                for a in ("f1", "f2") for b in BASE if b not in ("f1", "f2") for sgn in "+−"})


def dominant(r, name, d):
    """Leading spectral line and its name (a characteristic frequency, a mesh harmonic or a sideband)."""
    line = r.leading_lines(name, d, 1)[0]["frequency_Hz"]
    best = min(LINES, key=lambda k: abs(LINES[k] - line))
    window = r.t[-1] - r.t[0]
    return line, best if abs(LINES[best] - line) < 2.0 / window else "—"


def metrics(r):
    out = {}
    for name in ("input", "output", "planet_enc_1"):
        F = r.bearing[name]
        out[name] = {"Z_min": float(F[0].min()), "Z_max": float(F[0].max()),
                     "Y_min": float(F[1].min()), "Y_max": float(F[1].max()),
                     "Z_ptp": float(np.ptp(F[0])), "Y_ptp": float(np.ptp(F[1])),
                     "rms": r.rms_resultant(name), "Z_mean": float(F[0].mean()), "Y_mean": float(F[1].mean()),
                     "dominant_Z": dominant(r, name, "Z"), "dominant_Y": dominant(r, name, "Y")}
    for d in ("Z", "Y"):
        out[f"enc1_lines_{d}_N"] = {k: line_amplitude(r, "planet_enc_1", d, freqs[k])
                                    for k in ("fm", "fp", "fs2", "fr2", "f2")}
        out[f"output_lines_{d}_N"] = {k: line_amplitude(r, "output", d, freqs[k]) for k in ("fH", "fp", "fr1", "f1")}
    return out


m0 = metrics(res)
o, p1, i0 = m0["output"], m0["planet_enc_1"], m0["input"]
st = {k: v for k, v, *_ in system.train.derivations if k.startswith("station.")}
# what the journals carry: the carrier body (its output shaft and the floating members it carries included)
# and, through the pins, the differential planets and the sun they hold; the lever rule about its centre
tr = system.train
held = [tr.body("c"), tr.body("s1")] + [tr.body(p) for p in tr.stages["differential"]["planets"]]
x_w = sum(b.weight_mass * b.station for b in held) / sum(b.weight_mass for b in held)
lever = (st["station.output_journal"] - x_w) / (x_w - st["station.input_journal"])
rows = [
    {"quantity": "output Z range [N]", "paper": "−2300 … 2440", "ours": f"{o['Z_min']:.0f} … {o['Z_max']:.0f}",
     "difference": f"ptp {o['Z_ptp']:.0f} vs 4740 ({o['Z_ptp'] / 4740 - 1:+.0%}); input journal ptp {i0['Z_ptp']:.0f}",
     "assumption": "the carrier tilts on its two journals: its loads (mass centre and planets at the differential "
                   "plane, next to the input journal) split by the lever rule, the output journal takes the small "
                   "share; Eq. 5's single (H, V) gives both journals the same force (row 'paper forms' below); "
                   "journal D, L/D, clearance (Vogelpohl), VG68 at 60 °C; case " + CASE},
    {"quantity": "output Y range [N]", "paper": "−2109 … 1770", "ours": f"{o['Y_min']:.0f} … {o['Y_max']:.0f}",
     "difference": f"ptp {o['Y_ptp']:.0f} vs 3879 ({o['Y_ptp'] / 3879 - 1:+.0%})",
     "assumption": "as above; the static weight share (carrier + planets + s1) sets the Y mean"},
    {"quantity": "journal weight shares input : output", "paper": "— (equal with Eq. 5)",
     "ours": f"{i0['Y_mean']:.0f} N : {o['Y_mean']:.0f} N = {i0['Y_mean'] / o['Y_mean']:.2f}",
     "difference": f"lever rule about the carried weight's centre (x_out − x_w)/(x_w − x_in) = {lever:.2f}",
     "assumption": "axial stations from the case geometry (gearbox info: station.*)"},
    {"quantity": "output: Z amplitude > Y", "paper": "yes", "ours": "yes" if o["Z_ptp"] > o["Y_ptp"] else "no",
     "difference": f"Z/Y ptp = {o['Z_ptp'] / o['Y_ptp']:.2f} (paper 1.22)",
     "assumption": "anisotropy of the carrier journals (load direction)"},
    {"quantity": "output spectrum dominant line", "paper": "f1 (both Z, Y)",
     "ours": f"Z {o['dominant_Z'][0]:.1f} Hz ({o['dominant_Z'][1]}), Y {o['dominant_Y'][0]:.1f} Hz ({o['dominant_Y'][1]})",
     "difference": "—" if o["dominant_Z"][1] == "f1" else "different line dominates",
     "assumption": "f1 is set by the mesh ripple (Eq. 8) and mesh damping ζ = 0.07; with the exact journal law the "
                   "carrier-frame weight reaches the journals as the constant it is (no fH line)"},
    {"quantity": "output lines fH, fp, fr1, f1 (Z) [N]", "paper": "f1 largest; fH, fp, fr1 visible",
     "ours": ", ".join(f"{k} {v:.3g}" for k, v in m0["output_lines_Z_N"].items()),
     "difference": f"f1/fH = {m0['output_lines_Z_N']['f1'] / m0['output_lines_Z_N']['fH']:.2g}",
     "assumption": "with Eq. 5 (row 'paper forms' below) the carrier-frame weight turns at fH in the journals"},
    {"quantity": "planet-enc-1: Z amplitude > Y", "paper": "yes", "ours": "yes" if p1["Z_ptp"] > p1["Y_ptp"] else "no",
     "difference": f"Z/Y ptp = {p1['Z_ptp'] / p1['Y_ptp']:.2f}",
     "assumption": "planet at ψ=0: tangential mesh load along Y in our frame; pin error 6.4 µm tangential"},
    {"quantity": "planet-enc-1 dominant line", "paper": "superposition of fm, fp, fs2, fr2 and f2",
     "ours": f"Z {p1['dominant_Z'][0]:.1f} Hz ({p1['dominant_Z'][1]}), Y {p1['dominant_Y'][0]:.1f} Hz ({p1['dominant_Y'][1]})",
     "difference": "f1/f2 sidebands with fr1 dominate: the differential mesh reaches the encased planets via r1–f1–s2",
     "assumption": "error set (ISO 1328 grade 5 run-out, one pin error), coupling stiffnesses of g1/f1, case " + CASE},
    {"quantity": "planet-enc-1 lines fm, fp, fs2, fr2, f2 [N]", "paper": "all present",
     "ours": ", ".join(f"{k} {v:.3g}" for k, v in m0["enc1_lines_Z_N"].items()),
     "difference": "present (> 1 % of f2 line)" if all(v > 0.01 * m0["enc1_lines_Z_N"]["f2"] for v in m0["enc1_lines_Z_N"].values())
     else "weak: " + ", ".join(k for k, v in m0["enc1_lines_Z_N"].items() if v <= 0.01 * m0["enc1_lines_Z_N"]["f2"]) + " < 1 % of f2",
     "assumption": "eccentricity of every member at its rotation frequency (fr2 = fH)"},
]
print(f"Case used: {CASE} ({CASE_NOTE}).  Window {res.summary()['window_s']:.3f} s.")
show_table(rows, ["quantity", "paper", "ours", "difference", "assumption"])

# %% [markdown]
# ## Sensitivity to the assumptions that matter most
#
# One change at a time from the baseline above (same window): no planet pin error, short-bearing
# (Ocvirk) instead of finite-length Reynolds journals, mesh damping ζ = 0.03 / 0.10 instead of 0.07,
# the paper's forms of the train-case seam (one (H, V) for both carrier journals; and all four paper
# forms together: that model is what this program computed before the seam was written physically),
# and — on a shorter window — the exact periodic solver (ΔK·ΔX) against the paper's Fourier solver.

# %%
variants = {
    "baseline": "",
    "pin error 0": '[errors]\npin_position_error = "0 m"\n',
    "short-bearing theory": '[bearings]\ntheory = "short"\n',
    "mesh ζ = 0.03": "[mesh]\ndamping_ratio = 0.03\n",
    "mesh ζ = 0.10": "[mesh]\ndamping_ratio = 0.10\n",
    "carrier_tilt = false (Eq. 5 single (H, V))": "[coupling]\ncarrier_tilt = false\n",
    "paper forms (no tilt, Eq. 5, supports to ground, pins at bore masters)":
        '[coupling]\ncarrier_tilt = false\ncarrier_bearing_coupling = "paper"\nsupport_reference = "ground"\n'
        'encased_pins = "bore_master"\n',
}


def sens_row(r):
    m = metrics(r)
    return {"output RMS [N]": m["output"]["rms"], "output Z ptp [N]": m["output"]["Z_ptp"],
            "output Y ptp [N]": m["output"]["Y_ptp"], "output Z mean [N]": m["output"]["Z_mean"],
            "input Z mean [N]": m["input"]["Z_mean"], "enc-1 RMS [N]": m["planet_enc_1"]["rms"],
            "enc-1 Z ptp [N]": m["planet_enc_1"]["Z_ptp"]}


sens = variant_rows(variants, lambda extra: api.run(loads(base_toml + extra)), sens_row, res)
# The two solvers on one system of the case above, on a shorter window (the exact one takes seconds).
sens += solver_rows(N_PERIODS_EXACT, SAMPLES, lambda r: {k: v for k, v in sens_row(r).items() if "mean" not in k})
show_table(sens)

# %% [markdown]
# **Reading the tables.**  The paper publishes no journal-bearing geometry, clearance, oil, masses or
# errors, so the output-shaft force range is an order-of-magnitude comparison.  In this model the
# carrier tilts on its two journals, so they share its loads by the lever rule about its mass centre
# (on the differential planets, next to the input journal) and the output shaft's halfway along: the output
# journal carries ~30 % of the weight and a small dynamic force, the input journal the rest (its range is the
# paper's order).  The
# paper's Eq. 5 gives one (H, V) to both journals, which then share every load by their film
# stiffnesses (row "carrier_tilt = false"); with all four paper forms of the seam (row "paper forms",
# what this program computed before) the shell's static motion against the grounded supports and the
# untilting carrier pinch the journals: horizontal means of kN.  The exact solver row
# shows how much of the journal forces comes from dropping ΔK·ΔX (Eq. 27).  The planet-bearing RMS is
# dominated by the static load and hardly moves.

# %% [markdown]
# ## The paper's claims of these figures, with the reproduction's verdicts
#
# Read from the reproduction (`gearbox reproduce`; computed first if missing), which judges every claim by
# the rules written in its report, on the Fourier and the exact solver.

# %%
verdicts = claim_verdicts(("fig5.", "fig6."))
show_table(verdicts)

# %%
write_result("paper_fig05_06_bearing_forces", {
    "case": CASE, "case_note": CASE_NOTE, "coarse": COARSE, "window_s": res.summary()["window_s"],
    "baseline": m0, "table": rows, "sensitivity": sens, "verdicts": verdicts})
