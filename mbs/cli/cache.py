"""What ``gearbox cache list|clear`` shows and prunes: the reduced-case cache.

``$MARINE_GEARBOX_CACHE`` (default ``~/.cache/marine-gearbox``) holds the level-1 shells of every
mesh reduced so far (``shells-<key16>.npz``, ~11 MB for the default coarse mesh, ~0.1-0.5 GB at paper
scale), the resume points of an interrupted reduction (``*.partial.<shell>.npz``) and a regenerated
default mesh if the installed one is missing.  Anything in it can be deleted: it is recomputed when
needed.  The shells installed with the package (``reduced_case/data``) are listed, never removed.
"""
from __future__ import annotations

import time
from pathlib import Path


def location() -> Path:
    from reduced_case.case_file import cache_dir
    return cache_dir()


def _what(p: Path) -> str:
    if ".partial." in p.name:
        return f"resume point of an interrupted reduction ({p.name.rsplit('.', 2)[-2]} shell)"
    if p.name.startswith("shells-"):
        return "reduced shells (level 1)"
    if p.name.startswith("twin_layer_coarse"):
        return "default mesh (regenerated)"
    if ".tmp" in p.name:
        return "temporary file"
    return "other"


def _row(p: Path, kind: str) -> dict:
    st = p.stat()
    return {"name": p.name, "path": str(p), "size_MB": st.st_size / 1e6, "kind": kind, "mtime": st.st_mtime,
            "modified": time.strftime("%Y-%m-%d %H:%M", time.localtime(st.st_mtime)),
            "what": _what(p) if kind == "cache" else "installed with the package (kept)"}


def entries() -> list[dict]:
    """Every file of the cache (kind ``cache``) and the installed default shells (kind ``package``)."""
    from reduced_case.case_file import PACKAGE_DATA
    rows = [_row(p, "cache") for p in sorted(location().iterdir()) if p.is_file()]
    rows += [_row(p, "package") for p in sorted(PACKAGE_DATA.glob("shells-*.npz"))]
    return rows


def clear(older_than_days: float | None = None, dry_run: bool = False) -> list[dict]:
    """Remove cache files (those not modified for ``older_than_days``, if given); the removed rows."""
    now = time.time()
    out = []
    for e in entries():
        if e["kind"] != "cache":
            continue
        if older_than_days is not None and now - e["mtime"] < older_than_days * 86400:
            continue
        if not dry_run:
            Path(e["path"]).unlink(missing_ok=True)
        out.append(e)
    return out
