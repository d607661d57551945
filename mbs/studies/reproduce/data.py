"""Read access to the computed studies: curves over the swept parameter and the baseline case's summary."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .plan import Study


class StudyData:
    """Curves of the studies of one reproduction (``datasets``: study name -> combined sweep Dataset)."""

    def __init__(self, datasets: dict, root: Path, quick: bool = False):
        self.ds, self.root, self.quick = datasets, Path(root), quick

    def has(self, kind: str, variant: str, solver: str) -> bool:
        return Study(kind, variant, solver, self.quick).name in self.ds

    def _ds(self, kind, variant, solver):
        name = Study(kind, variant, solver, self.quick).name
        if name not in self.ds:
            raise KeyError(f"study {name} was not computed")
        return self.ds[name], Study(kind, variant, solver, self.quick).parameter

    def x(self, kind: str, variant: str = "baseline", solver: str = "fourier") -> np.ndarray:
        """Isolator counts, or stiffness in N/µm."""
        ds, dim = self._ds(kind, variant, solver)
        x = np.asarray(ds[dim].values, float)
        return x / 1e6 if kind == "stiffness" else x

    def force(self, kind, bearing, measure="total", variant="baseline", solver="fourier") -> np.ndarray:
        """RMS resultant (Eq. 31) [N], ``measure`` "total" or "dynamic"."""
        ds, dim = self._ds(kind, variant, solver)
        var = "rms_resultant" if measure == "total" else "rms_dynamic"
        return self._squeeze(ds[var].sel(bearing=bearing), dim)

    def lsc(self, kind, stage, variant="baseline", solver="fourier") -> np.ndarray:
        ds, dim = self._ds(kind, variant, solver)
        return self._squeeze(ds["B"].sel(stage=stage), dim)

    def by_line(self, kind, bearing, variant="baseline", solver="fourier") -> dict[str, np.ndarray]:
        """{line group: RMS [N] along the study} of one bearing (mbs.post.spectra groups)."""
        ds, dim = self._ds(kind, variant, solver)
        if "rms_by_line" not in ds:
            return {}
        da = ds["rms_by_line"].sel(bearing=bearing)
        return {str(g): self._squeeze(da.sel(line_group=g), dim) for g in da["line_group"].values}

    @staticmethod
    def _squeeze(da, dim) -> np.ndarray:
        other = [d for d in da.dims if d != dim]
        return np.asarray(da.isel({d: 0 for d in other}).values, float)

    def baseline_summary(self, solver: str) -> dict:
        """summary.json of the paper's baseline (18 isolators, 7.3e6 N/m): the count study's 18-isolator case."""
        import json
        ds, dim = self._ds("count", "baseline", solver)
        key = str(ds["case_key"].sel({dim: 18}).values.ravel()[0])
        rec = json.loads((self.root / "studies" / Study("count", "baseline", solver, self.quick).name / "cases"
                          / f"{key}.json").read_text())
        if rec.get("status") != "done":
            raise RuntimeError(f"the baseline case of solver {solver} failed: {rec.get('error')}")
        return rec["summary"]
