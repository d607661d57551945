"""The Pareto set of the evaluated designs and ``pareto.json``."""
from __future__ import annotations

import math

import numpy as np


def nondominated(F: np.ndarray) -> np.ndarray:
    """Indices of the rows of ``F`` (to be minimised) that no other row dominates."""
    keep = []
    for i in range(len(F)):
        dom = np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1)
        if not dom.any():
            keep.append(i)
    return np.array(keep, int)


def pareto_set(study, scores: list[dict]) -> list[dict]:
    """The feasible designs no feasible design dominates (one per distinct objective vector)."""
    feas = [s for s in scores if s["feasible"]]
    if not feas:
        return []
    F = np.array([[s["objectives"][k] for k in study.objectives] for s in feas])
    _, first = np.unique(F, axis=0, return_index=True)
    idx = sorted(first[nondominated(F[first])])
    return sorted((feas[i] for i in idx), key=lambda s: s["objectives"][study.objectives[0]])


def chosen(study, front: list[dict], count: int) -> list[tuple[str, dict]]:
    """Designs that get a full report: the best of each objective on the front, then the front's
    design nearest to the ideal point (objectives scaled to [0, 1] over the front), up to ``count``."""
    out = []
    for k in study.objectives:
        if front:
            out.append((f"best_{k}", min(front, key=lambda s: s["objectives"][k])))
    if len(front) > 1:
        F = np.array([[s["objectives"][k] for k in study.objectives] for s in front])
        span = np.where(F.max(0) > F.min(0), F.max(0) - F.min(0), 1.0)
        d = np.linalg.norm((F - F.min(0)) / span, axis=1)
        out.append(("balanced", front[int(np.argmin(d))]))
    names, seen = [], set()
    for name, s in out:
        if s["key"] not in seen:
            seen.add(s["key"])
            names.append((name, s))
    return names[:count]


def design_entry(s: dict, front_keys: set, reference: str | None = None) -> dict:
    """One design of pareto.json (JSON-native; infinities as null)."""
    clean = lambda x: None if isinstance(x, float) and not math.isfinite(x) else x  # noqa: E731
    return {"key": s["key"], "values": s["values"], "objectives": {k: clean(v) for k, v in s["objectives"].items()},
            "constraints": {k: {kk: clean(vv) for kk, vv in c.items()} for k, c in s["constraints"].items()},
            "feasible": s["feasible"], "status": s["status"], "pareto": s["key"] in front_keys,
            **({"reference": reference} if reference else {})}
