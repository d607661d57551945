"""The results store of a sweep: one atomic JSON file per finished case, keyed by its hash.

Layout of ``DIR``::

    DIR/sweep.toml          the sweep file as given (for --status and provenance)
    DIR/manifest.json       the expansion: dimensions, every case's key, values and position
    DIR/cases/<key>.json    one finished case: resolved config, values, status, summary or error
    DIR/cases/<key>.nc      its results.nc (only with [sweep] save_results = true)
    DIR/sweep.nc            combined view: xarray Dataset, swept fields as coordinates
    DIR/summary.json        the curves (RMS resultant bearing forces, B per stage) and the counts
    DIR/figures/*.png       Figs 9–14 style plots

A case file appears only complete (temporary file + ``os.replace``), and only once its case
has finished, so a sweep killed at any moment loses at most the cases that were running;
restarted, it computes exactly the cases without a file.
"""
from __future__ import annotations

import json
import math
import os
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ... import __version__
from gearbox_base.atomic import atomic_output, atomic_write_text, owner_alive, owner_tag, remove_stale
from ...post.metrics import DIRECTIONS, FORCE_METRICS, STAGE_METRICS, STAGES
from ...post.spectra import GROUPS
from gearbox_base.units import SI_UNITS


def jsonable(x):
    """NaN/inf -> None so that summary.json is strict JSON."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return jsonable(x.item())
    return x


_DONE = b'\n "status": "done"'


def _read_claim(p: Path) -> dict | None:
    try:
        return json.loads(p.read_text())
    except (FileNotFoundError, json.JSONDecodeError, UnicodeDecodeError):
        return None


def _claim_alive(info: dict | None) -> bool:
    return bool(info) and owner_alive(info.get("owner", ""), time.time() - info.get("since", 0.0))


class ResultStore:
    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        self.cases_dir = self.root / "cases"

    def remove_stale(self) -> list[Path]:
        """Delete the temporaries and case claims a killed run left in the store (their owner is gone)."""
        removed = remove_stale(self.root, self.cases_dir, legacy=True)
        if self.cases_dir.is_dir():
            with self._locked():
                for c in self.cases_dir.glob("*.claim"):
                    if not _claim_alive(_read_claim(c)):
                        c.unlink(missing_ok=True)
                        removed.append(c)
        return removed

    # -- claims: several processes on one store compute each case once ----------------------
    @contextmanager
    def _locked(self):
        """An exclusive lock on the store folder (flock; held only while claiming)."""
        import fcntl
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.cases_dir, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            yield
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)

    def claim_path(self, key: str) -> Path:
        return self.cases_dir / f"{key}.claim"

    def claim(self, key: str, retry_failed: bool = False, since: float = 0.0) -> str | None:
        """Claim case ``key`` for this process: ``None`` when claimed, else why not (``"done"``: a record
        exists — with ``retry_failed`` only a successful one or one written after ``since`` counts —, or the
        ``pid@host`` of the live process computing it).  A claim of a dead process is taken over."""
        with self._locked():
            rec = self.read(key)
            if rec is not None and (not retry_failed or rec.get("status") == "done"
                                    or self.case_path(key).stat().st_mtime > since):
                return "done"
            info = _read_claim(self.claim_path(key))
            if info and _claim_alive(info) and info.get("owner") != owner_tag():
                return info["owner"]
            atomic_write_text(self.claim_path(key), json.dumps({"owner": owner_tag(), "since": time.time()}))
            return None

    def release(self, key: str) -> None:
        """Drop this process's claim of ``key`` (after its record is written, or when giving it up)."""
        p = self.claim_path(key)
        if (_read_claim(p) or {}).get("owner") == owner_tag():
            p.unlink(missing_ok=True)

    def claimed_by_others(self) -> dict[str, str]:
        """``{key: owner}`` of the live claims of other processes."""
        out = {}
        for c in self.cases_dir.glob("*.claim") if self.cases_dir.is_dir() else ():
            info = _read_claim(c)
            if info and _claim_alive(info) and info.get("owner") != owner_tag():
                out[c.stem] = info["owner"]
        return out

    # -- cases ----------------------------------------------------------------------------
    def case_path(self, key: str) -> Path:
        return self.cases_dir / f"{key}.json"

    def read(self, key: str) -> dict | None:
        p = self.case_path(key)
        try:
            return json.loads(p.read_text())
        except FileNotFoundError:
            return None
        except (json.JSONDecodeError, UnicodeDecodeError):   # cannot happen with atomic writes; recompute
            return None

    def has(self, key: str) -> bool:
        return self.read(key) is not None

    def write(self, record: dict, dataset=None) -> Path:
        """Write one finished case (its results.nc first, then the JSON that marks it done)."""
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        if dataset is not None:
            with atomic_output(self.cases_dir / f"{record['key']}.nc", ".nc.tmp") as tmp:
                dataset.to_netcdf(tmp, engine="h5netcdf")
        p = self.case_path(record["key"])
        atomic_write_text(p, json.dumps(record, indent=1))
        return p

    def keys(self) -> set[str]:
        if not self.cases_dir.is_dir():
            return set()
        return {p.stem for p in self.cases_dir.glob("*.json")}

    # -- manifest -------------------------------------------------------------------------
    def write_manifest(self, spec, cases, dims) -> dict:
        manifest = {
            "title": spec.title, "solver": spec.solver, "mode": spec.mode, "fields": spec.fields,
            "scales": {p.path: p.scale for p in spec.parameters}, "kinds": {p.path: p.kind for p in spec.parameters},
            "dims": [{"name": d["name"], "fields": d["fields"],
                      "size": (max(c.position[i] for c in cases) + 1) if cases else 0} for i, d in enumerate(dims)],
            "cases": [{"index": c.index, "key": c.key, "values": c.values, "position": list(c.position)} for c in cases],
            "package_version": __version__,
        }
        self.root.mkdir(parents=True, exist_ok=True)
        if spec.source_text:
            atomic_write_text(self.root / "sweep.toml", spec.source_text)
        atomic_write_text(self.root / "manifest.json", json.dumps(manifest, indent=1))
        return manifest

    def read_manifest(self) -> dict | None:
        p = self.root / "manifest.json"
        return json.loads(p.read_text()) if p.is_file() else None

    # -- status ---------------------------------------------------------------------------
    def status(self, manifest: dict | None = None) -> dict:
        """``{"done": [...], "failed": [...], "pending": [...]}`` lists of manifest cases (with error)."""
        manifest = manifest or self.read_manifest()
        out = {"done": [], "failed": [], "pending": []}
        if manifest is None:
            return out
        for c in manifest["cases"]:
            if self._done(c["key"]):
                out["done"].append(c)
                continue
            rec = self.read(c["key"])
            if rec is None:
                out["pending"].append(c)
            elif rec["status"] == "done":
                out["done"].append(c)
            else:
                out["failed"].append({**c, "error": rec.get("error", {})})
        return out

    def _done(self, key: str) -> bool:
        """Whether the record of ``key`` says done, without parsing it (a record is written with one space of
        indent, so its own status is the one line ``\n "status": "done"``; anything else is parsed)."""
        try:
            return _DONE in self.case_path(key).read_bytes()
        except OSError:
            return False

    # -- combined view --------------------------------------------------------------------
    def combined(self, manifest: dict | None = None):
        """One xarray Dataset over the sweep's dimensions; missing and failed cases are NaN.

        One variable per metric of :mod:`mbs.post.metrics` (force metrics per bearing, stage metrics per
        stage), the RMS by line origin, the force ranges, and each case's status, key, error and time."""
        import xarray as xr
        manifest = manifest or self.read_manifest()
        dims = [d["name"] for d in manifest["dims"]]
        shape = tuple(d["size"] for d in manifest["dims"])
        recs = {c["key"]: self.read(c["key"]) for c in manifest["cases"]}
        bearings = []
        for r in recs.values():
            if r and r["status"] == "done":
                bearings += [b for b in r["summary"]["bearing_force_N"] if b not in bearings]
        cols = _Columns(shape, len(bearings))
        for c in manifest["cases"]:
            cols.fill(tuple(c["position"]), c["key"], recs[c["key"]], bearings)
        coords = {"bearing": bearings, "direction": list(DIRECTIONS), "stage": list(STAGES), "line_group": list(GROUPS),
                  **_field_coords(manifest)}
        vd = lambda a, extra=(): (tuple(dims) + extra, a)  # noqa: E731
        ds = xr.Dataset(
            {**{m.name: (*vd(cols.force[m.name], ("bearing",)), {"units": m.unit, "long_name": m.label})
                for m in FORCE_METRICS},
             **{m.name: (*vd(cols.stage[m.name], ("stage",)), {"units": m.unit, "long_name": m.label})
                for m in STAGE_METRICS},
             "rms_by_line": (*vd(cols.by_line, ("bearing", "line_group")),
                             {"units": "N", "long_name": "RMS resultant (Eq. 31) by line origin: static, rotation "
                                                         "orders, mesh orders (quadrature parts, mbs.post.spectra)"}),
             **{f"bearing_force_{k}": (*vd(v, ("bearing", "direction")), {"units": "N", "long_name": f"{k} bearing force"})
                for k, v in cols.stat.items()},
             "status": vd(cols.status.astype(str)), "case_key": vd(cols.key.astype(str)),
             "error": vd(cols.error.astype(str)), "elapsed_s": (*vd(cols.elapsed), {"units": "s"})},
            coords=coords)
        ds.attrs.update({"solver": manifest["solver"], "mode": manifest["mode"], "title": manifest.get("title", ""),
                         "fields": json.dumps(manifest["fields"]), "package_version": manifest.get("package_version", ""),
                         "sweep_toml": (self.root / "sweep.toml").read_text() if (self.root / "sweep.toml").is_file() else ""})
        return ds

    def write_combined(self, manifest: dict | None = None):
        """Write sweep.nc and summary.json; returns the Dataset."""
        manifest = manifest or self.read_manifest()
        ds = self.combined(manifest)
        with atomic_output(self.root / "sweep.nc", ".nc.tmp") as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
        atomic_write_text(self.root / "summary.json", json.dumps(jsonable(summary_curves(ds, self.status(manifest))), indent=1))
        return ds


class _Columns:
    """The arrays of the combined view, filled case by case (NaN / "pending" where no record is)."""

    def __init__(self, shape: tuple, n_bearings: int):
        self.force = {m.name: np.full(shape + (n_bearings,), np.nan) for m in FORCE_METRICS}
        self.stat = {k: np.full(shape + (n_bearings, len(DIRECTIONS)), np.nan) for k in ("mean", "min", "max")}
        self.stage = {m.name: np.full(shape + (len(STAGES),), np.nan) for m in STAGE_METRICS}
        self.by_line = np.full(shape + (n_bearings, len(GROUPS)), np.nan)
        self.status = np.full(shape, "pending", dtype=object)
        self.key = np.full(shape, "", dtype=object)
        self.error = np.full(shape, "", dtype=object)
        self.elapsed = np.full(shape, np.nan)

    def fill(self, pos: tuple, key: str, r: dict | None, bearings: list) -> None:
        self.key[pos] = key
        if r is None:
            return
        self.status[pos] = r["status"]
        self.elapsed[pos] = r.get("elapsed_s") if r.get("elapsed_s") is not None else np.nan
        if r["status"] != "done":
            e = r.get("error", {})
            self.error[pos] = f"{e.get('type', '')}: {e.get('message', '')}"
            return
        s = r["summary"]
        for j, b in enumerate(bearings):
            bf = s["bearing_force_N"].get(b)
            if bf is None:
                continue
            for m in FORCE_METRICS:       # records of older versions may lack a metric: NaN
                self.force[m.name][pos + (j,)] = bf.get(m.name, np.nan)
            for k in self.stat:
                self.stat[k][pos + (j,)] = [bf[d][k] for d in DIRECTIONS]
            lines = s.get("rms_by_line_N", {}).get(b)
            if lines:
                self.by_line[pos + (j,)] = [lines.get(g, np.nan) for g in GROUPS]
        for j, st in enumerate(STAGES):
            if st in s.get("lsc", {}):
                for m in STAGE_METRICS:
                    self.stage[m.name][pos + (j,)] = s["lsc"][st][m.name]


def _field_coords(manifest: dict) -> dict:
    """The swept fields as coordinates along their dimensions (int, float or text; SI units)."""
    coords = {}
    for i, d in enumerate(manifest["dims"]):
        for f in d["fields"]:
            vals = [None] * d["size"]
            for c in manifest["cases"]:
                if f in c["values"]:
                    vals[c["position"][i]] = c["values"][f]
            if all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
                arr = np.array(vals, dtype=np.int64)
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
                arr = np.array(vals, dtype=float)
            else:
                arr = np.array([str(v) for v in vals], dtype=object)
            attrs = {"scale": manifest["scales"].get(f, "list")}
            kind = manifest["kinds"].get(f)
            if kind:
                attrs["units"] = SI_UNITS.get(kind, "")
            coords[f] = (d["name"], arr, attrs)
    return coords


def summary_curves(ds, status: dict) -> dict:
    """The curves of the combined view as nested lists over its dimensions (JSON)."""
    dims = [d for d in ds["status"].dims]
    return {
        "solver": ds.attrs["solver"], "mode": ds.attrs["mode"], "title": ds.attrs.get("title", ""),
        "fields": json.loads(ds.attrs["fields"]), "dims": dims,
        "coords": {f: ds[f].values.tolist() for f in json.loads(ds.attrs["fields"])},
        "counts": {k: len(v) for k, v in status.items()},
        **{m.curve: {b: ds[m.name].sel(bearing=b).values.tolist() for b in ds["bearing"].values.tolist()}
           for m in FORCE_METRICS},
        **{m.curve: {st: ds[m.name].sel(stage=st).values.tolist() for st in STAGES} for m in STAGE_METRICS},
        "failed": [{"key": c["key"], "values": c["values"], "error": c["error"].get("message", "")} for c in status["failed"]],
    }
