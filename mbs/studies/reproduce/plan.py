"""What the reproduction computes: the paper's two isolator studies (and its baseline, their common
point: 18 isolators of 7.3e6 N/m), on each solver, and the sensitivity variants of what the paper does
not give — every one a resumable sweep in the same store format as ``gearbox sweep``.

Grids.  Count 3…18 (every count, at 7.3e6 N/m, as ``sweeps/paper_isolator_count.toml``); stiffness at
18 isolators on the points 10, 15, 20, 30, 50, 75, 100, 150, 200, 300, 400, 600, 800 N/µm (log-like,
with the paper's knees 30 and 200 N/µm as grid points, so that its ranges 10–30, 30–200 and 200–800
N/µm each have their own points); the sensitivity variants run every third count (3, 6, … 18) and the
stiffness points 10, 20, 30, 75, 200, 400, 800 N/µm — three points in each of the paper's ranges, enough
for the trend rule, at half the cost.  ``quick``: counts 3, 9, 18, stiffness 10, 30, 200, 800 N/µm, a 50-period
window and the short-bearing theory (what the test suite runs).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ...model.sections import Case
from ..sweep import loads_spec, run_sweep
from ..sweep.executors import make_executor

COUNTS = tuple(range(3, 19))
COUNTS_SENSITIVITY = (3, 6, 9, 12, 15, 18)
STIFFNESS_N_PER_UM = (10, 15, 20, 30, 50, 75, 100, 150, 200, 300, 400, 600, 800)
STIFFNESS_SENSITIVITY = (10, 20, 30, 75, 200, 400, 800)
QUICK_COUNTS = (3, 9, 18)
QUICK_STIFFNESS = (10, 30, 200, 800)

#: What the paper does not give, as config overrides (dotted paths); the baseline is every default.
VARIANTS = {
    "baseline": {},
    "isolator damping 0 N·s/m": {"case.isolator_damping": 0.0},
    "isolator damping 6.6e3 N·s/m": {"case.isolator_damping": 6.6e3},
    "isolator damping 6.6e4 N·s/m": {"case.isolator_damping": 6.6e4},
    "inner shell mass −30 %": {"case.inner_shell_mass_scale": 0.7},
    "inner shell mass +30 %": {"case.inner_shell_mass_scale": 1.3},
    "supports to ground (Eqs. 19/21)": {"coupling.support_reference": "ground"},
    "errors off (no run-out, no pin error)": {"errors.eccentricity": False, "errors.pin_position_error": 0.0},
    "isolators in two rows (L/4, 3L/4)": {"case.isolator_rows": [0.155, 0.465]},
}
QUICK_VARIANTS = ("baseline", "isolator damping 6.6e4 N·s/m", "supports to ground (Eqs. 19/21)")


@dataclass(frozen=True)
class Study:
    """One sweep: ``kind`` "count" or "stiffness", a variant, a solver."""

    kind: str
    variant: str
    solver: str
    quick: bool = False
    points: tuple = field(default=())

    @property
    def name(self) -> str:
        text = self.variant.lower()
        for sign, word in (("−", " minus "), ("+", " plus "), ("%", " pct ")):
            text = text.replace(sign, word)          # signs carry meaning: "mass −30 %" is not "mass +30 %"
        slug = "".join(c if c.isalnum() else "-" for c in text).strip("-")
        while "--" in slug:
            slug = slug.replace("--", "-")
        return f"{self.kind}__{slug}__{self.solver}"

    @property
    def parameter(self) -> str:
        return "case.n_isolators" if self.kind == "count" else "case.isolator_stiffness"

    def grid(self) -> tuple:
        if self.points:
            return self.points
        if self.kind == "count":
            return QUICK_COUNTS if self.quick else (COUNTS if self.variant == "baseline" else COUNTS_SENSITIVITY)
        if self.quick:
            return QUICK_STIFFNESS
        return STIFFNESS_N_PER_UM if self.variant == "baseline" else STIFFNESS_SENSITIVITY

    def spec_text(self) -> str:
        """The sweep TOML of this study."""
        paper = Case()                  # the paper's isolators are the config's defaults
        cfg = {"case.model": "reduced", "case.isolator_damping": paper.isolator_damping}
        if self.kind == "count":
            cfg["case.isolator_stiffness"] = paper.isolator_stiffness
        else:
            cfg["case.n_isolators"] = paper.n_isolators
        if self.quick:
            cfg.update({"solver.n_mesh_periods": 50, "solver.samples_per_period": 16, "bearings.theory": "short"})
        cfg.update(VARIANTS[self.variant])
        lines = ["[sweep]", f"title = {json.dumps(f'{self.kind} study, {self.variant}, {self.solver}')}",
                 f'solver = "{self.solver}"', 'mode = "product"', "", "[config]"]
        lines += [f"{k} = {json.dumps(v)}" for k, v in cfg.items()]
        lines += ["", "[parameters]"]
        if self.kind == "count":
            lines.append(f'"{self.parameter}" = {json.dumps(list(self.grid()))}')
        else:
            lines.append(f'"{self.parameter}" = {json.dumps([f"{k} N/um" for k in self.grid()])}')
        return "\n".join(lines) + "\n"


def studies(solvers: tuple[str, ...], quick: bool = False, sensitivity: bool = True) -> list[Study]:
    """The paper's two studies on every solver, then the sensitivity variants on the first solver."""
    out = [Study(k, "baseline", s, quick) for s in solvers for k in ("count", "stiffness")]
    if sensitivity:
        names = QUICK_VARIANTS if quick else tuple(VARIANTS)
        out += [Study(k, v, solvers[0], quick) for v in names if v != "baseline" for k in ("count", "stiffness")]
    return out


def run_studies(plan: list[Study], out: Path, executor=None, progress: bool = False, log=print) -> dict:
    """Run (or resume) every study of ``plan`` under ``out/studies``; {study name: combined Dataset}."""
    own = executor is None
    ex = make_executor() if own else executor
    data = {}
    try:
        for i, st in enumerate(plan, 1):
            rep = run_sweep(loads_spec(st.spec_text()), out / "studies" / st.name, executor=ex, progress=progress,
                            figures=False)
            log(f"[{i}/{len(plan)}] {st.name}: {rep.line()}")
            import xarray as xr
            with xr.open_dataset(out / "studies" / st.name / "sweep.nc", engine="h5netcdf") as ds:
                data[st.name] = ds.load()
    finally:
        if own:
            ex.close()
    return data
