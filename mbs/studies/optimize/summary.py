"""report.md of a design study: what was asked, what was found, how it compares, what binds."""
from __future__ import annotations

import math

UNITS = {"foundation": "N", "bearing": "N", "mass": "kg"}
SHOW = {"case.n_isolators": ("n", 1.0, "{:.0f}"), "case.isolator_stiffness": ("k [N/um]", 1e-6, "{:.4g}"),
        "case.isolator_damping": ("c [N*s/m]", 1.0, "{:.3g}"), "case.seat_layout": ("seats", None, "{}")}


def _values(v: dict) -> str:
    out = []
    for p, x in v.items():
        name, f, fmt = SHOW.get(p, (p, None, "{}"))
        out.append(f"{name} {fmt.format(x * f if f else x)}")
    return ", ".join(out)


def _g(x) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.5g}"


def markdown(result, doc: dict) -> str:
    st = result.study
    L = [f"# {st.title or 'Isolator design'}", "",
         f"{doc['evaluations']['designs']} designs proposed by pymoo's mixed-variable GA (NSGA-II survival; "
         f"population {st.population}, {st.generations} generations, seed {st.seed}) and "
         f"{doc['evaluations']['references']} reference designs; {result.computed} evaluations computed, "
         f"{result.reused} taken from the store; {result.timings['total_s']:.0f} s.", "",
         "Objectives (minimised): " + ", ".join(f"{k} [{UNITS[k]}]" for k in st.objectives)
         + f"; bearing objective over {', '.join(st.bearings)}.",
         "Constraints: " + (", ".join(f"{k} >= {v:g}" if k == "resonance_margin" else f"{k} <= {v:g}"
                                      for k, v in doc["constraints"].items()) or "none") + "; stable.", ""]
    L += ["## Pareto set", "", "| design | " + " | ".join(st.objectives) + " | closest constraint (g) |",
          "|---|" + "---|" * (len(st.objectives) + 1)]
    for s in result.front:
        cl = max(((k, c["g"]) for k, c in s["constraints"].items() if k != "stable"), key=lambda x: x[1], default=None)
        L.append(f"| {_values(s['values'])} | " + " | ".join(_g(s["objectives"][k]) for k in st.objectives)
                 + f" | {cl[0] + f' ({cl[1]:.3g})' if cl else '-'} |")
    c = doc["comparison"]
    if c:
        L += ["", "## Against the reference sweeps", ""]
        br = c["best_reference"]
        L.append(f"Lowest foundation-force dynamic RMS of the {len(result.references)} reference designs: "
                 f"{_g(br['foundation_rms_dynamic_N'])} N ({br['label']}).")
        bf = c["best_feasible"]
        if bf is None:
            L.append("No design proposed by the optimiser is feasible.")
        else:
            verdict = "lower than every reference design" if c["lower_than_every_reference"] else \
                "NOT lower than every reference design"
            L.append(f"Best feasible design: {_values(bf['values'])}: {_g(bf['foundation_rms_dynamic_N'])} N -- {verdict}.")
            L.append("Its constraints nearest to binding: " + ", ".join(
                f"{x['constraint']} (g = {x['g']:.3g})" for x in c.get("closest_constraints_of_best", [])) + ".")
        d = c["designs_below_best_reference"]
        L.append(f"Designs evaluated below the best reference: {d['count']} ({d['feasible']} feasible); constraints "
                 "they violate: " + (", ".join(f"{k} x{n}" for k, n in d["violations"].items()) or "none") + ".")
        if not c["lower_than_every_reference"]:
            L.append(f"Binding constraint: {c.get('binding') or 'none found (no design evaluated below the reference)'}.")
    if doc["design_reports"]:
        L += ["", "## Chosen designs (full `gearbox run` in designs/<name>/)", "",
              "| name | design | foundation: optimiser -> gearbox run [N] | LSC B (run) |", "|---|---|---|---|"]
        for name, chk in doc["design_reports"].items():
            s = next(x for x in result.front if x["key"] == doc["chosen"][name])
            L.append(f"| {name} | {_values(s['values'])} | {_g(chk['optimizer'].get('foundation'))} -> "
                     f"{_g(chk['gearbox_run']['foundation'])} | "
                     + ", ".join(f"{k} {v:.4f}" for k, v in chk["gearbox_run"]["lsc"].items()) + " |")
    L += ["", "## How designs are evaluated", "",
          "* Steady state by the study's solver on the config's window; objectives and LSC from the results "
          "summary of `gearbox run`; peaks are the largest resultant bearing force over the window.",
          "* Film coefficients at the static loads of the study's gearbox with its own isolators (the isolators move "
          "the static bearing loads by < 0.1 %); the chosen designs' reports iterate them (`gearbox run`) -- the "
          "table above shows the difference.",
          "* Resonance: damped modes at the operating speed; modes with at least the given share of kinetic energy in "
          "the case, below the frequency limit and with amplification factor 1/(2 zeta) of at least the limit "
          "(API 684: better damped modes need no margin) must keep the margin from every excitation order over "
          "the speed range.",
          f"* Isolator mass: n * ({st.mass.base:g} kg + {st.mass.spring:g} kg * (k / {st.mass.k_ref * 1e-6:g} N/um)^"
          f"{st.mass.spring_exponent:g} + {st.mass.damper:g} kg * (c / {st.mass.c_ref:g} N*s/m)^{st.mass.damper_exponent:g}).",
          "* Stiffness and damping are taken to 3 significant digits."]
    return "\n".join(L) + "\n"
