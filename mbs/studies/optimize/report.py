"""What ``gearbox optimize`` writes: pareto.json, pareto.png, history.png, report.md and, for the chosen
designs, the full ``gearbox run`` report (results.nc, summary.json, figures) with the design's config.

``pareto.json``: ``{"study", "objectives", "constraints", "designs": [...], "references": [...],
"pareto": [keys], "chosen": {name: key}, "comparison", "evaluations"}``; each design has its
variable values (SI), objectives, constraints ``{"value", "limit", "g"}`` (``g <= 0``: met, relative
to the limit), feasibility and whether it is on the Pareto set.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from ..sweep.store import jsonable
from .pareto import chosen, design_entry
from ... import api
from ...model.config import from_dict
from gearbox_base.ticker import Ticker
from .figures import history_plot, pareto_plot
from .summary import markdown


def comparison(result) -> dict:
    """The best feasible foundation force against every reference design, and what binds if it is not lower."""
    st = result.study
    if "foundation" not in st.objectives or not result.references:
        return {}
    ref = [(lab, s["objectives"]["foundation"]) for lab, s in result.references if math.isfinite(s["objectives"]["foundation"])]
    feas = [s for s in result.designs if s["feasible"]]
    best = min(feas, key=lambda s: s["objectives"]["foundation"]) if feas else None
    lab, low = min(ref, key=lambda r: r[1]) if ref else (None, math.inf)
    out = {"best_reference": {"label": lab, "foundation_rms_dynamic_N": low},
           "best_feasible": None if best is None else {"key": best["key"], "values": best["values"],
                                                       "foundation_rms_dynamic_N": best["objectives"]["foundation"]}}
    out["lower_than_every_reference"] = best is not None and best["objectives"]["foundation"] < low
    if best is not None:
        act = sorted(((k, c["g"]) for k, c in best["constraints"].items() if k != "stable"), key=lambda x: -x[1])
        out["closest_constraints_of_best"] = [{"constraint": k, "g": g} for k, g in act[:3]]
    lower = [s for s in result.designs if s["status"] == "done" and s["objectives"].get("foundation", math.inf) < low]
    viol: dict = {}
    for s in lower:
        for k, c in s["constraints"].items():
            if c["g"] > 0:
                viol[k] = viol.get(k, 0) + 1
    out["designs_below_best_reference"] = {"count": len(lower), "feasible": sum(s["feasible"] for s in lower),
                                           "violations": dict(sorted(viol.items(), key=lambda x: -x[1]))}
    if not out["lower_than_every_reference"]:
        out["binding"] = next(iter(out["designs_below_best_reference"]["violations"]), None)
    return out


def to_toml(d: dict) -> str:
    """A resolved config table as TOML: its tables as [sections], nested values as inline tables."""
    def key(k):
        return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)

    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float) and not math.isfinite(v):
            return json.dumps(str(v))
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return "{ " + ", ".join(f"{key(k)} = {val(x)}" for k, x in v.items()) + " }"
    lines = [f"{key(k)} = {val(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines += ["", f"[{key(k)}]"] + [f"{key(kk)} = {val(vv)}" for kk, vv in v.items()]
    return "\n".join(lines)


def _run_design(record: dict, out: Path) -> dict:
    """``gearbox run`` of a design (film loads iterated, stability checked) into ``out``; its summary."""
    cfg = from_dict(record["config"])
    res = api.run(cfg)
    out.mkdir(parents=True, exist_ok=True)
    (out / "design.toml").write_text("# the design's full gearbox config: gearbox run design.toml --out DIR\n"
                                     + to_toml(record["config"]) + "\n")
    res.save(out)
    return res.summary()


def write(result, out: Path, progress: bool = False) -> dict:
    """Write every output into ``out`` (a staging directory); the pareto.json content."""
    out = Path(out)
    st = result.study
    picks = chosen(st, result.front, st.report)
    front = {s["key"] for s in result.front}
    checks = {}
    with Ticker(len(picks), "design reports (gearbox run)", enabled=progress) as tick:
        for name, s in picks:
            full = _run_design(result.records[s["key"]], out / "designs" / name)
            checks[name] = {"optimizer": s["objectives"],
                            "gearbox_run": {"foundation": full["foundation_force_N"].get("rms_dynamic"),
                                            "lsc": {k: v["B"] for k, v in full["lsc"].items()}}}
            tick.advance()
    doc = {"study": st.title, "objectives": list(st.objectives),
           "variables": [{"path": v.path, "kind": v.kind, "low": v.low, "high": v.high, "choices": list(v.choices)}
                         for v in st.variables],
           "constraints": {**{f"lsc.{k}": v for k, v in st.lsc_limits.items()},
                           **{f"bearing_peak.{k}": v for k, v in st.peak_limits.items()},
                           **({"resonance_margin": st.resonance.margin} if st.resonance else {})},
           "mass_rule": vars(st.mass), "bearings": list(st.bearings),
           "designs": [design_entry(s, front) for s in result.designs],
           "references": [design_entry(s, front, lab) for lab, s in result.references],
           "pareto": [s["key"] for s in result.front], "chosen": {n: s["key"] for n, s in picks},
           "design_reports": checks, "comparison": comparison(result),
           "evaluations": {"computed": result.computed, "reused_from_store": result.reused,
                           "designs": len(result.designs), "references": len(result.references)},
           "history": [{k: v for k, v in h.items() if k != "scores"} for h in result.history],
           "timings_s": result.timings, "static_loads_N": result.loads}
    (out / "pareto.json").write_text(json.dumps(jsonable(doc), indent=1))
    pareto_plot(result, picks, out / "pareto.png")
    history_plot(result, out / "history.png")
    (out / "report.md").write_text(markdown(result, doc))
    return doc
