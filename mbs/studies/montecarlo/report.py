"""What ``gearbox montecarlo`` writes: samples.nc, summary.json, histograms and the convergence plot.

``samples.nc`` (NetCDF, h5netcdf): ``inputs (sample, input)`` -- every sampled error in SI (m, rad;
the unit of each input in the ``input_units`` coordinate) -- and every output per sample:
``lsc_<stage>_<kind> (sample, planet_<stage>)`` (per-planet LSC, Eq. 28-30), ``B_<stage> (sample)``,
``peak``, ``rms_total``, ``rms_dynamic (sample, quantity)`` [N] for every reported bearing and the
foundation.  ``summary.json``: per output its mean, std, range and 50/95/99 % quantiles with 95 %
distribution-free confidence intervals (:mod:`.stats`), the 95 % quantile's convergence, timings.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import stats
from .evaluate import ACCURACY
from .runner import MonteCarloResult
from ... import __version__


def series(res: MonteCarloResult) -> dict[str, tuple[np.ndarray, str]]:
    """Every scalar output per sample: name -> (values (n,), unit)."""
    out = {}
    ptag = {"differential": "p", "encased": "m"}
    for key, planets in res.planets.items():
        _, stage, kind = key.split(".")
        for j, p in enumerate(planets):
            out[f"lsc.{stage}.{kind}.{ptag.get(stage, 'planet')}{p}"] = (res.outputs[key][:, j], "1")
    for k in res.outputs:
        if k.startswith("B."):
            out[k] = (res.outputs[k], "1")
    for what in ("peak", "rms_total", "rms_dynamic"):
        for q, name in enumerate(res.quantities):
            out[f"{what}.{name}"] = (res.outputs[what][:, q], "N")
    return out


def summary(res: MonteCarloResult) -> dict:
    s = series(res)
    headline = [k for k in s if k.startswith("B.")] + [k for k in ("rms_dynamic.foundation", "peak.foundation") if k in s]
    return {"title": res.study.title, "samples": res.n, "seed": res.seed, "solver": res.study.solver,
            "precision": res.study.precision, "accuracy": ACCURACY[res.study.precision], "window_s": res.meta["window_s"], "unit_responses": res.meta["n_units"],
            "executor": res.meta["executor"], "timings_s": res.timings,
            "samples_per_second": res.n / max(res.timings.get("samples_s", 0.0), 1e-9),
            "confidence": stats.CONFIDENCE,
            "outputs": {k: {"unit": u, **stats.describe(v)} for k, (v, u) in s.items()},
            "convergence_95": {k: stats.convergence(s[k][0]) for k in headline},
            "inputs": res.input_names, "package_version": __version__,
            **({"verification": res.meta["verification"]} if "verification" in res.meta else {})}


def to_dataset(res: MonteCarloResult):
    import xarray as xr
    units = ["rad" if n.endswith(".phase") else "m" for n in res.input_names]
    ds = xr.Dataset(coords={"sample": np.arange(res.n), "input": res.input_names, "quantity": res.quantities,
                            "input_units": ("input", units)})
    ds["inputs"] = (("sample", "input"), res.inputs, {"long_name": "sampled manufacturing errors (SI, see input_units)"})
    for key, planets in res.planets.items():
        _, stage, kind = key.split(".")
        ds = ds.assign_coords({f"planet_{stage}": planets})
        ds[f"lsc_{stage}_{kind}"] = (("sample", f"planet_{stage}"), res.outputs[key],
                                     {"units": "1", "long_name": f"per-planet LSC, {stage} {kind} meshes (Eq. 28-30)"})
    for k, v in res.outputs.items():
        if k.startswith("B."):
            ds[f"B_{k[2:]}"] = (("sample",), v, {"units": "1", "long_name": f"LSC B of the {k[2:]} stage"})
    for what, long in (("peak", "largest resultant force over the window"), ("rms_total", "RMS resultant (Eq. 31)"),
                       ("rms_dynamic", "RMS resultant of the force minus its mean (Eq. 31)")):
        ds[what] = (("sample", "quantity"), res.outputs[what], {"units": "N", "long_name": long})
    ds.attrs.update({"seed": res.seed, "solver": res.study.solver, "precision": res.study.precision,
                     "window_s": res.meta["window_s"], "study_toml": res.study.source_text,
                     "unit_responses": json.dumps(res.unit_names), "package_version": __version__})
    return ds


def write(res: MonteCarloResult, out: Path, figures: bool = True) -> dict:
    """Write samples.nc, summary.json and the figures into ``out`` (a staging directory); the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    to_dataset(res).to_netcdf(out / "samples.nc", engine="h5netcdf")
    s = summary(res)
    (out / "summary.json").write_text(json.dumps(s, indent=1))
    if figures:
        from .figures import write_figures   # matplotlib only when figures are asked for
        s["figures"] = [p.name for p in write_figures(res, s, series(res), out)]
    return s


def text(s: dict) -> str:
    """The headline table for the terminal."""
    lines = [f"{s['samples']} samples, {s['unit_responses']} unit responses, window {s['window_s']:.3f} s, "
             f"{s['timings_s']['total_s']:.1f} s ({s['samples_per_second']:.0f} samples/s in the nonlinear step)",
             f"{'output':34s} {'mean':>10s} {'50 %':>10s} {'95 %':>10s} {'95 % CI':>23s} {'99 %':>10s}"]
    for k, v in s["outputs"].items():
        if k.startswith(("B.", "rms_dynamic.", "peak.")) and not k.startswith("peak.planet_diff"):
            q = v["quantiles"]
            ci = f"[{_g(q['95']['ci_low'])}, {_g(q['95']['ci_high'])}]"
            lines.append(f"{k:34s} {_g(v['mean']):>10s} {_g(q['50']['value']):>10s} {_g(q['95']['value']):>10s} "
                         f"{ci:>23s} {_g(q['99']['value']):>10s}")
    v = s.get("verification")
    if v:
        m = v["max_abs_rel_diff"]
        lines.append(f"linearisation, measured on {v['samples']} full runs (largest |Monte Carlo − full| / full): "
                     + ", ".join(f"{k} {100 * m[k]:.2f} %" for k in sorted(m)))
    return "\n".join(lines)


def _g(x) -> str:
    return "-" if x is None else f"{x:.6g}"
