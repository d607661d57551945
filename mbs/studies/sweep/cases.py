"""Case generation, separate from running: factors → points → resolved, validated configs with a hash.

A case's key is a hash of its *resolved* config (every value SI, every default filled in)
and the solver, so the same physical case has the same key whichever sweep file, unit
spelling or order produced it — the store is content-addressed and a restarted sweep
finds what is already done.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass

import numpy as np

from gearbox_base.units import ConfigError
from .spec import SweepSpec, get_path, set_path
from ...model.config import from_dict

#: sections a lumped single-stage config may carry (see mbs.model.config.from_dict)
_LUMPED_KEEP = ("lumped_stage", "solver", "operating", "overrides", "bearing_coefficients")


@dataclass(frozen=True)
class Case:
    index: int              # position in the sweep's expansion
    values: dict            # swept path -> value as in the resolved config (SI)
    position: tuple         # index along each dimension of the combined view
    config: dict            # resolved config: what a worker builds its model from
    solver: str
    key: str                # hash of (config, solver)

    def job(self, save_results: bool = False) -> dict:
        """The plain, picklable description a worker receives."""
        return {"key": self.key, "config": self.config, "solver": self.solver, "values": self.values,
                "save_results": save_results}


def resolved_config(cfg) -> dict:
    """JSON-native resolved config that :func:`mbs.model.config.from_dict` rebuilds to ``cfg`` exactly."""
    d = cfg.as_dict()
    if cfg.lumped_stage is not None:
        d = {k: v for k, v in d.items() if k in _LUMPED_KEEP}
    return json.loads(json.dumps(d))


def case_key(config: dict, solver: str) -> str:
    text = json.dumps({"config": config, "solver": solver}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def dimensions(spec: SweepSpec) -> list[dict]:
    """Dimensions of the combined view: ``[{"name", "fields"}]``.

    ``product`` without sampling: one dimension per parameter (named by its path) and one
    named ``table`` for a ``[[cases]]`` table; otherwise a single dimension ``case``.
    """
    if spec.mode == "product" and spec.sample is None:
        dims = [{"name": p.path, "fields": [p.path]} for p in spec.parameters]
        if spec.cases:
            dims.append({"name": "table", "fields": [f for f in spec.fields if f not in {p.path for p in spec.parameters}]})
        return dims
    return [{"name": "case", "fields": spec.fields}]


def _points(spec: SweepSpec) -> list[tuple[dict, tuple]]:
    factors = [[{p.path: v} for v in p.values] for p in spec.parameters]
    if spec.cases:
        factors.append([dict(c) for c in spec.cases])
    if spec.mode == "product":
        idx = itertools.product(*[range(len(f)) for f in factors])
    else:
        idx = ((i,) * len(factors) for i in range(len(factors[0])))
    pts = []
    for pos in idx:
        point = {}
        for f, i in zip(factors, pos):
            point.update(f[i])
        pts.append((point, pos))
    if spec.sample is not None:
        if spec.sample > len(pts):
            raise ConfigError(f"sweep.sample: {spec.sample} cases asked for, the expansion has only {len(pts)}")
        rng = np.random.default_rng(spec.seed)
        chosen = sorted(rng.choice(len(pts), size=spec.sample, replace=False).tolist())
        pts = [pts[i] for i in chosen]
    if not (spec.mode == "product" and spec.sample is None):
        pts = [(p, (i,)) for i, (p, _) in enumerate(pts)]
    return pts


def generate_cases(spec: SweepSpec) -> list[Case]:
    """Every case of the sweep, resolved and validated (one-line ConfigError on the first bad one)."""
    out, seen = [], {}
    for i, (point, pos) in enumerate(_points(spec)):
        table = copy.deepcopy(spec.base)
        for path, v in point.items():
            set_path(table, path, v)
        try:
            cfg = from_dict(table)
        except ConfigError as e:
            where = ", ".join(f"{k}={v!r}" for k, v in point.items())
            raise ConfigError(f"case {i} ({where}): {str(e).splitlines()[0]}") from None
        conf = resolved_config(cfg)
        if from_dict(conf) != cfg:      # the worker must rebuild exactly this case
            raise ConfigError(f"case {i}: the resolved config does not rebuild the same gearbox (internal error)")
        key = case_key(conf, spec.solver)
        if key in seen:
            raise ConfigError(f"case {i}: same resolved config as case {seen[key]} "
                              f"({', '.join(f'{k}={v!r}' for k, v in point.items())}); remove the duplicate")
        seen[key] = i
        values = {path: get_path(conf, path) for path in point}
        out.append(Case(i, values, tuple(pos), conf, spec.solver, key))
    return out
