"""Case generation, separate from running: factors → points → resolved, validated configs with a hash.

A case's key is a hash of its *resolved* config (every value SI, every default filled in)
and the solver, so the same physical case has the same key whichever sweep file, unit
spelling or order produced it — the store is content-addressed and a restarted sweep
finds what is already done.

The cases are counted in closed form first (:func:`count_cases`; above :data:`MAX_CASES` a sweep is
refused before anything is generated), then resolved section by section (:class:`_Resolver`): the base
config once, and each config section a case changes once per distinct set of its swept values (the checks
of :mod:`mbs.model.config` run per section, across sections for the error names), so a 10⁴-case grid of
two fields resolves in about a second instead of building 10⁴ whole configs (9 ms each).
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, replace

import numpy as np

from gearbox_base.units import ConfigError
from .spec import SweepSpec, get_path, set_path
from ...model.config import _check_error_names, build_section, from_dict, section_table
from ...model.options import convert_field, plain, rebuild, replaced

#: at most this many cases in one sweep (counted before any is generated: about 10 s to resolve and a store of
#: as many files; a larger study is sampled with [sweep] sample = N or split)
MAX_CASES = 100_000
_DICT_SECTIONS = ("overrides", "bearing_coefficients")     # tables of named values, not dataclasses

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


def count_cases(spec: SweepSpec) -> int:
    """The number of cases of ``spec``, in closed form (nothing generated); a larger one than :data:`MAX_CASES`,
    or a sample larger than the expansion, is a one-line ConfigError."""
    lens = [len(p.values) for p in spec.parameters] + ([len(spec.cases)] if spec.cases else [])
    total = math.prod(lens) if spec.mode == "product" else (lens[0] if lens else 0)
    if spec.sample is not None:
        if spec.sample > total:
            raise ConfigError(f"sweep.sample: {spec.sample} cases asked for, the expansion has only {total}")
        total = spec.sample
    if total > MAX_CASES:
        shape = " × ".join(str(n) for n in lens) if spec.mode == "product" and spec.sample is None else str(total)
        raise ConfigError(f"sweep: {total} cases ({shape}) exceed the limit of {MAX_CASES}; draw some of them "
                          "([sweep] sample = N) or split the sweep")
    return total


def _points(spec: SweepSpec) -> list[tuple[dict, tuple]]:
    factors = [[{p.path: v} for v in p.values] for p in spec.parameters]
    if spec.cases:
        factors.append([dict(c) for c in spec.cases])
    lens = [len(f) for f in factors]
    count_cases(spec)
    if spec.sample is not None:       # the same draw as from the listed expansion, without listing it
        total = math.prod(lens) if spec.mode == "product" else lens[0]
        chosen = sorted(np.random.default_rng(spec.seed).choice(total, size=spec.sample, replace=False).tolist())
        idx = (tuple(int(i) for i in np.unravel_index(k, lens)) if spec.mode == "product" else (k,) * len(lens)
               for k in chosen)
    elif spec.mode == "product":
        idx = itertools.product(*[range(n) for n in lens])
    else:
        idx = ((i,) * len(factors) for i in range(lens[0]))
    pts = []
    for pos in idx:
        point = {}
        for f, i in zip(factors, pos):
            point.update(f[i])
        pts.append((point, pos))
    if not (spec.mode == "product" and spec.sample is None):
        pts = [(p, (i,)) for i, (p, _) in enumerate(pts)]
    return pts


def _text(x) -> str:
    return json.dumps(x, sort_keys=True, separators=(",", ":"))


class _Resolver:
    """Resolved configs of the points of one base table, a config section at a time (module docstring)."""

    def __init__(self, base: dict):
        self.table = base
        self.cfg = from_dict(base)
        self.conf = resolved_config(self.cfg)
        self.text = {k: f"{json.dumps(k)}:{_text(v)}" for k, v in self.conf.items()}   # "name":{...} of the key
        self.memo: dict = {}
        self.rebuilt: set = set()     # sections whose first case was checked to rebuild exactly
        self.fields: dict = {}

    def section(self, name: str, paths: dict):
        """(built section, its resolved table, its JSON) with the swept ``paths`` of section ``name`` set."""
        memo_key = (name, repr(sorted(paths.items())))
        hit = self.memo.get(memo_key)
        if hit is None:
            hit = self.memo[memo_key] = self._build(name, paths)
        return hit

    def field(self, name: str, path: str, value):
        """(field, converted value, resolved value) of a swept field ``path`` = ``value`` of section ``name``."""
        key = (path, repr(value))
        hit = self.fields.get(key)
        if hit is None:
            f = path.split(".")[1]
            x = convert_field(type(getattr(self.cfg, name)), f, value, name)
            v = plain(x)
            hit = self.fields[key] = (f, x, v if isinstance(v, (str, int, float)) else json.loads(json.dumps(v)))
        return hit

    def _build(self, name: str, paths: dict):
        base = getattr(self.cfg, name)
        if name not in _DICT_SECTIONS and base is not None and name in self.rebuilt and \
                all(p.count(".") == 1 for p in paths):        # fields of the section itself: each converted once
            conv = [self.field(name, p, v) for p, v in paths.items()]
            obj = replaced(base, {f: x for f, x, _ in conv}, name)
            conf = {**self.conf[name], **{f: v for f, _, v in conv}}
            return obj, conf, f"{json.dumps(name)}:{_text(conf)}"
        sec = dict(self.conf[name])
        fields = {p.split(".")[1] for p in paths} if name not in _DICT_SECTIONS else set()
        for f in fields & set(sec):                     # the changed subtrees only: the rest is shared
            sec[f] = copy.deepcopy(sec[f])
        t = {name: sec}
        for path, v in paths.items():
            set_path(t, path, v)
        if name in _DICT_SECTIONS or base is None:
            obj = build_section(name, sec)
            conf = json.loads(json.dumps(section_table(name, obj)))
        else:                                           # convert the changed fields, keep the base's others
            obj = rebuild(base, {f: sec[f] for f in fields}, name)
            conf = dict(self.conf[name])
            table = section_table(name, obj)
            for f in fields:
                v = table[f]
                conf[f] = v if isinstance(v, (str, int, float)) else json.loads(json.dumps(v))
        if name not in self.rebuilt:                    # the worker must rebuild exactly this section
            self.rebuilt.add(name)
            if build_section(name, conf) != obj:
                raise ConfigError(f"{name}: the resolved config does not rebuild the same gearbox (internal error)")
        return obj, conf, f"{json.dumps(name)}:{_text(conf)}"

    def resolve(self, point: dict, solver: str) -> tuple[dict, str]:
        """The resolved config of ``point`` (swept path -> raw value) and its key."""
        by_name: dict = {}
        for path, v in point.items():
            by_name.setdefault(path.split(".")[0], {})[path] = v
        if not set(by_name) <= set(self.conf):        # a section the base does not have: the whole build
            table = copy.deepcopy(self.table)
            for path, v in point.items():
                set_path(table, path, v)
            conf = resolved_config(from_dict(table))
            return conf, case_key(conf, solver)
        conf, text, changes = dict(self.conf), dict(self.text), {}
        for name, paths in by_name.items():
            changes[name], conf[name], text[name] = self.section(name, paths)
        if self.cfg.lumped_stage is None and {"errors", "differential", "encased"} & set(changes):
            _check_error_names(replace(self.cfg, **changes))
        body = ",".join([text[k] for k in sorted(conf)])
        key_text = '{"config":{' + body + '},"solver":' + json.dumps(solver) + "}"
        return conf, hashlib.sha256(key_text.encode()).hexdigest()[:20]


def generate_cases(spec: SweepSpec) -> list[Case]:
    """Every case of the sweep, resolved and validated (one-line ConfigError on the first bad one)."""
    count_cases(spec)                   # a runaway is refused before anything is resolved
    out, seen = [], {}
    resolver = _Resolver(spec.base)
    for i, (point, pos) in enumerate(_points(spec)):
        try:
            conf, key = resolver.resolve(point, spec.solver)
        except ConfigError as e:
            where = ", ".join(f"{k}={v!r}" for k, v in point.items())
            raise ConfigError(f"case {i} ({where}): {str(e).splitlines()[0]}") from None
        if key in seen:
            raise ConfigError(f"case {i}: same resolved config as case {seen[key]} "
                              f"({', '.join(f'{k}={v!r}' for k, v in point.items())}); remove the duplicate")
        seen[key] = i
        values = {path: get_path(conf, path) for path in point}
        out.append(Case(i, values, tuple(pos), conf, spec.solver, key))
    return out
