"""Results re-opened from an output directory (``gearbox run`` or ``gearbox transient``): the arrays of
``results.nc`` and the stored ``summary.json``, with the accessors and plots of :class:`ResultsView`."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gearbox_base.units import ConfigError
from .view import ResultsView


@dataclass
class SavedResults(ResultsView):
    """One run's results as written: force histories [N] on the time grid ``t`` [s], the per-period load
    sharing, the config and summary it was written with."""

    t: np.ndarray
    solver: str
    frequencies_Hz: dict
    bearing: dict
    mesh: dict
    lsc_periods: dict
    foundation: np.ndarray | None
    config: dict
    stored_summary: dict
    path: Path

    def summary(self) -> dict:
        """The summary the run wrote (``summary.json``)."""
        return self.stored_summary


def load_results(path) -> SavedResults:
    """Re-open ``path`` (an output directory, or its ``results.nc``); a missing or foreign file is a
    one-line :class:`ConfigError` naming it."""
    import xarray as xr
    p = Path(path)
    nc = p / "results.nc" if p.is_dir() else p
    if not nc.is_file():
        raise ConfigError(f"results: {str(nc)!r} does not exist; give the --out directory of gearbox run or transient")
    try:
        with xr.open_dataset(nc, engine="h5netcdf") as ds:
            ds.load()
            summary = json.loads(ds.attrs["summary_json"])
            names = [str(b) for b in ds["bearing"].values]
            bearing = {b: ds["bearing_force"].values[i] for i, b in enumerate(names)}
            mesh = {str(m): ds["mesh_force"].values[i] for i, m in enumerate(ds["mesh"].values)}
            lsc = {tuple(v[4:].split("_", 1)): ds[v].values for v in ds.data_vars if v.startswith("lsc_")}
            fnd = ds["foundation_force"].values if "foundation_force" in ds else None
            return SavedResults(ds["time"].values, str(ds.attrs["solver"]), dict(summary.get("frequencies_Hz", {})),
                                bearing, mesh, lsc, fnd, json.loads(ds.attrs.get("config_json", "{}")), summary, nc)
    except (OSError, KeyError, ValueError) as e:
        raise ConfigError(f"results: {str(nc)!r} is not a results.nc of gearbox run or transient "
                          f"({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from None
