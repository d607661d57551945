"""``gearbox reproduce``: the paper's every claim against ours, with a verdict and the measured cause.

>>> from mbs.studies.reproduce import run_reproduction
>>> rep = run_reproduction("out/repro", solvers=("fourier", "exact"))     # resumable
>>> rep["answer"]["statement"]

Everything is computed through resumable sweeps (``DIR/studies/<study>/``, the ``gearbox sweep`` store):
a killed run resumes where it stopped.  Outputs: ``DIR/reproduction.json``, ``DIR/reproduction.md``,
``DIR/figures/*.png``.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from . import judge
from .data import StudyData
from .figures import study_figures
from .plan import QUICK_STIFFNESS, STIFFNESS_N_PER_UM, run_studies, studies
from .answer import answer
from .report import claim_rows, physics_row, sensitivity
from gearbox_base.atomic import atomic_output
from .physics import isolator_roots

PHYSICS_DAMPING = (0.0, 6.6e3, 6.6e4, 6.6e5)


def run_reproduction(out, solvers=("fourier", "exact"), quick: bool = False, sensitivity_studies: bool = True,
                     executor=None, progress: bool = False, log=print) -> dict:
    """Run (or resume) every study, judge every claim, write the report; returns the report dict."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    plan = studies(tuple(solvers), quick=quick, sensitivity=sensitivity_studies)
    data = StudyData(run_studies(plan, out, executor, progress, log), out, quick)
    t_studies = time.perf_counter() - t0
    freqs = dict(data.baseline_summary(solvers[0])["frequencies_Hz"])
    grid = [k * 1e6 for k in (QUICK_STIFFNESS if quick else STIFFNESS_N_PER_UM)]
    t = time.perf_counter()
    phys = {c: isolator_roots(grid, c, freqs_Hz=freqs) for c in (PHYSICS_DAMPING[-2:] if quick else PHYSICS_DAMPING)}
    log(f"isolator roots for {len(phys)} dampings x {len(grid)} stiffnesses: {time.perf_counter() - t:.1f} s")
    rows = claim_rows(data, list(solvers)) + [physics_row(phys, freqs)]
    sens = sensitivity(data, solvers[0]) if sensitivity_studies else []
    ans = answer(rows, sens, phys, freqs, data, solvers[0])
    report = {"meta": {"solvers": list(solvers), "quick": quick, "studies": [s.name for s in plan],
                       "elapsed_s": time.perf_counter() - t0, "studies_s": t_studies,
                       "frequencies_Hz": freqs},
              "rules": judge.__doc__.strip(), "claims": rows, "sensitivity": sens, "answer": ans,
              "isolator_roots": {f"{c:g}": v for c, v in phys.items()}}
    figs = study_figures(data, list(solvers), out / "figures")
    report["meta"]["figures"] = [str(p.relative_to(out)) for p in figs]
    _write(out / "reproduction.json", json.dumps(report, indent=1, default=float))
    _write(out / "reproduction.md", markdown(report))
    return report


def load(out) -> tuple[dict, StudyData]:
    """(report, study data) of a finished reproduction in ``out`` (what the validation notebooks read)."""
    import xarray as xr
    out = Path(out)
    rep = json.loads((out / "reproduction.json").read_text())
    data = {}
    for name in rep["meta"]["studies"]:
        with xr.open_dataset(out / "studies" / name / "sweep.nc", engine="h5netcdf") as ds:
            data[name] = ds.load()
    return rep, StudyData(data, out, rep["meta"]["quick"])


def load_or_run(out, quick: bool = False, **kw) -> tuple[dict, StudyData]:
    """The reproduction in ``out``: read it if it is there (and of the same quickness), else compute it first."""
    f = Path(out) / "reproduction.json"
    if not f.is_file() or json.loads(f.read_text())["meta"]["quick"] != quick:
        run_reproduction(out, quick=quick, **kw)
    return load(out)


def _write(path: Path, text: str):
    with atomic_output(path) as tmp:
        Path(tmp).write_text(text)


def _short(text: str, n: int = 220) -> str:
    text = text.replace("|", "/").replace("\n", " ")
    return text if len(text) <= n else text[: n - 1] + "…"


def markdown(rep: dict) -> str:
    solvers = rep["meta"]["solvers"]
    L = ["# Reproduction of the paper's claims", "",
         f"Solvers: {', '.join(solvers)}" + (" (quick settings)" if rep["meta"]["quick"] else "") +
         f"; {len(rep['claims'])} claims; computed in {rep['meta']['elapsed_s']:.0f} s.", "",
         "| id | claim | paper | " + " | ".join(f"{s} (Eq. 31 / dynamic)" for s in solvers) + " | why (first solver) |",
         "|---|---|---|" + "---|" * len(solvers) + "---|"]
    for r in rep["claims"]:
        cells = []
        for s in (solvers if "modal" not in r["verdict"] else ["modal"]):
            v = r["verdict"].get(s, "—")
            vd = r.get("verdict_dynamic", {}).get(s)
            cells.append(v + (f" / {vd}" if vd else ""))
        while len(cells) < len(solvers):
            cells.append("")
        why = next((w for w in r["why"].values() if w), "") or next(iter(r.get("why_dynamic", {}).values()), "")
        L.append(f"| {r['id']} | {_short(r['claim'], 90)} | {r['paper']} | " + " | ".join(cells) + f" | {_short(why)} |")
    L += ["", "## Which assumptions give the paper's knees and count trends", "", rep["answer"]["statement"], ""]
    for k, v in rep["answer"].items():
        if isinstance(v, dict) and "variants_reproducing_all" in v:
            L.append(f"* {k}: all (at least partly) reproduced under {v['variants_reproducing_all'] or 'none'}; "
                     f"some under {v['variants_reproducing_some'] or 'none'}")
    L += _numbers_table(rep["answer"].get("numbers", {}), rep["answer"])
    L += ["", "Isolator-dependent roots (case alone) nearest an excitation line for 30–200 N/µm, per damping:", ""]
    for c, a in rep["answer"]["isolator_roots"].items():
        if a.get("line"):
            L.append(f"* {c}: {a['root_Hz']:.3g} Hz, ζ = {a['zeta']:.2g}, {100 * a['relative_distance']:.0f} % from "
                     f"{a['line']} at {a['k_N_per_um']:.0f} N/µm")
        else:
            L.append(f"* {c}: no underdamped isolator-dependent root")
    if rep["sensitivity"]:
        L += ["", "## Sensitivity (" + rep["sensitivity"][0]["solver"] + ")", "",
              "| variant | claim | verdict (Eq. 31 / dynamic) | why |", "|---|---|---|---|"]
        for r in rep["sensitivity"]:
            L.append(f"| {r['variant']} | {r['claim']} | {r['verdict']}" +
                     (f" / {r['verdict_dynamic']}" if r["verdict_dynamic"] else "") + f" | {_short(r['why'], 160)} |")
    L += ["", "## Rules", "", rep["rules"], ""]
    return "\n".join(L)


def _numbers_table(nums: dict, ans: dict) -> list[str]:
    """Per variant: the input's RMS change over each of the paper's ranges, the planet-1 peak, the groups' verdicts."""
    if not nums:
        return []
    knees = ans.get("knees (Figs 12-13)", {}).get("claims_at_least_partly", {})
    counts = ans.get("count trends (Figs 9-11)", {}).get("claims_at_least_partly", {})
    L = ["", "| variant | input dyn. RMS 10–30 / 30–200 / 200–800 N/µm [%] | planet-1 dyn. peak over k | input dyn. RMS 3 → 18 "
         "isolators [%] | knee claims at least partly | count claims at least partly |", "|---|---|---|---|---|---|"]
    for v, n in nums.items():
        st, ct = n.get("stiffness", {}), n.get("count", {})
        a = "/".join(f"{c:+.2f}" for c in st["input"]["dynamic"]["changes_pct"]) if st else "—"
        pk = st["planet_enc_1"]["dynamic"]["peak"] if st else None
        p = f"{pk['pct']:+.1f} % at {pk['at']:.0f} N/µm" if pk else "—"
        c = f"{ct['input']['dynamic']['changes_pct'][0]:+.2f}" if ct else "—"
        L.append(f"| {v} | {a} | {p} | {c} | {knees.get(v, 'baseline' if v == 'baseline' else '—')} | "
                 f"{counts.get(v, 'baseline' if v == 'baseline' else '—')} |")
    return L
