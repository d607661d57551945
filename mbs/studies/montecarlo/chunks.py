"""The finished sample chunks of a Monte-Carlo run, kept in ``--out`` so that a killed run resumes.

Layout: ``DIR/chunks/<run>/<index>-<size>.npz`` (the chunk's inputs and outputs, written atomically the
moment it finishes), where ``<run>`` is a hash of everything a chunk's numbers depend on: the evaluation
tables (a fingerprint of their arrays, :func:`fingerprint`), the variables, the seed and the chunk size.
A chunk is a pure function of those and its index (:func:`mbs.studies.montecarlo.runner.chunk_job`), so a
resumed run loads the stored chunks, computes the others and gives the same bytes as an uninterrupted run;
tables that came out different (another machine, another version) give another ``<run>`` and nothing
stored is reused.  The run's folder is removed once its ``samples.nc`` is written.
"""
from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np

from gearbox_base.atomic import atomic_output, remove_stale


def fingerprint(tables) -> str:
    """SHA-256 of every array (and the layout numbers) of the evaluation tables."""
    h = hashlib.sha256()
    arrays = [tables.gram_total, tables.gram_dynamic, *tables.peak_bases, *tables.peak_blocks]
    for g in tables.lsc:
        h.update(repr((g.stage, g.kind, g.planets, g.n_periods, g.period_len, g.per_block)).encode())
        arrays += [g.basis, g.blocks]
    h.update(repr((tables.n_units, tables.quantities, tables.peak_per_block, tables.precision)).encode())
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(repr((a.shape, a.dtype.str)).encode())
        h.update(a.data)
    return h.hexdigest()


class ChunkStore:
    """The stored chunks of one run (``root``: the run's ``--out``)."""

    def __init__(self, root, tables_fingerprint: str, variables, seed: int, chunk: int):
        key = repr((tables_fingerprint, [repr(v) for v in variables], int(seed), int(chunk)))
        self.run = hashlib.sha256(key.encode()).hexdigest()[:16]
        self.dir = Path(root) / "chunks" / self.run

    def _path(self, index: int, n: int) -> Path:
        return self.dir / f"{index}-{n}.npz"

    def load(self, index: int, n: int) -> dict | None:
        """The stored chunk ``index`` of ``n`` samples (``{"chunk", "inputs", "outputs"}``), None if absent."""
        p = self._path(index, n)
        if not p.is_file():
            return None
        try:
            with np.load(p, allow_pickle=False) as d:
                return {"chunk": index, "inputs": d["inputs"],
                        "outputs": {k[4:]: d[k] for k in d.files if k.startswith("out:")}}
        except (OSError, ValueError, KeyError, EOFError):     # cannot happen with atomic writes: recompute
            return None

    def save(self, res: dict, n: int) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        with atomic_output(self._path(res["chunk"], n), ".tmp.npz") as tmp:
            np.savez(tmp, inputs=res["inputs"], **{f"out:{k}": v for k, v in res["outputs"].items()})

    def clean(self) -> None:
        """Remove the temporaries of killed runs."""
        remove_stale(self.dir)

    def drop(self) -> None:
        """Remove this run's chunks (its results are written); the chunks folder too once empty."""
        shutil.rmtree(self.dir, ignore_errors=True)
        try:
            self.dir.parent.rmdir()
        except OSError:
            pass
