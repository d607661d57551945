"""Shared plumbing of the validation notebooks (parameters, figures, tables, the JSON the tests read).

Environment variables (read once, in each notebook's parameters cell):

* ``VALIDATION_COARSE=1`` — CI-size settings (short windows, few sweep points); ``0`` (default) is
  full resolution.
* ``VALIDATION_FIGURES=<dir>`` — where figures (PNG) and each notebook's ``<name>.json`` go
  (default ``validation/_figures``, git-ignored).  Figures are never committed.
* ``VALIDATION_REPRODUCTION=<dir>`` — the ``gearbox reproduce`` output the paper notebooks read (default
  ``<figures>/reproduction``; computed there on first use, on quick settings with ``VALIDATION_COARSE=1``).
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg") if "ipykernel" not in sys.modules else matplotlib.get_backend())

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

COARSE = os.environ.get("VALIDATION_COARSE", "0").strip().lower() not in ("", "0", "false", "no")
FIGURES = Path(os.environ.get("VALIDATION_FIGURES") or (Path(__file__).resolve().parent / "_figures"))
FIGURES.mkdir(parents=True, exist_ok=True)

RIGID_TOML = '[case]\nmodel = "rigid"\n'
# the reproduction (gearbox reproduce) the paper notebooks read; computed there on first use
REPRODUCTION = Path(os.environ.get("VALIDATION_REPRODUCTION") or (FIGURES / "reproduction"))
CASE, CASE_NOTE = "reduced", "reduced_case twin-layer case (FE + Craig-Bampton, the committed coarse mesh)"

from mbs import api  # noqa: E402  (after the path above: this tree's mbs)
from mbs.model.config import loads  # noqa: E402
from mbs.studies.reproduce import load_or_run  # noqa: E402
from mbs.analyses.grid import evaluate_grid  # noqa: E402


def savefig(fig, name: str) -> Path:
    p = FIGURES / f"{name}.png"
    fig.savefig(p, dpi=110)
    return p


def markdown_table(rows: list[dict], columns: list[str] | None = None) -> str:
    columns = columns or list(rows[0])
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(fmt(r.get(c, "")) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def show_table(rows: list[dict], columns: list[str] | None = None) -> None:
    """Print (and, in Jupyter, render) a markdown table."""
    text = markdown_table(rows, columns)
    try:
        from IPython import get_ipython
        if get_ipython() is not None:
            from IPython.display import Markdown, display
            display(Markdown(text))
            return
    except ImportError:
        pass
    print(text)


def write_result(name: str, data: dict) -> None:
    """The numbers a notebook shows, as JSON next to its figures, for tests/test_validation_notebooks.py."""
    p = FIGURES / f"{name}.json"
    p.write_text(json.dumps(data, indent=1, default=float))
    print(f"numbers -> {p}")


def variant_rows(variants: dict, run_variant, row, baseline) -> list[dict]:
    """``{"variant": label, **row(results)}`` for each variant (label -> TOML added to the notebook's
    case), in order, through the one grid loop of :mod:`mbs.analyses.grid`; ``run_variant(toml)`` computes
    a variant, ``baseline`` (results) stands for the label "baseline"."""
    def one(item):
        label, extra = item
        return {"variant": label, **row(baseline if label == "baseline" else run_variant(extra))}
    return evaluate_grid(list(variants.items()), one, "variants")


def solver_rows(n_periods: int, samples: int, row) -> list[dict]:
    """The Fourier and the exact solver on one system of the default case on a shorter window (the
    exact one takes seconds): ``{"variant": ..., **row(results)}`` each."""
    short = loads(f"[solver]\nn_mesh_periods = {n_periods}\nsamples_per_period = {samples}\n")
    system = api.build_system(short)
    exact_kw = dict(tol=1e-6, prune=1e-9) if COARSE else {}
    runs = (("Fourier (short window)", "fourier", {}), ("exact (short window)", "exact", exact_kw))
    return evaluate_grid(runs, lambda x: {"variant": x[0], **row(api.run(short, solver=x[1], system=system, **x[2]))},
                         "solvers")


def claim_verdicts(prefixes: tuple) -> list[dict]:
    """The reproduction's verdicts (``gearbox reproduce``; computed first if missing) on the paper's claims
    whose id starts with one of ``prefixes``: claim, paper, one verdict per solver, why."""
    rep, _ = load_or_run(REPRODUCTION, quick=COARSE, progress=False)
    verdicts = []
    for r in rep["claims"]:
        if r["id"].startswith(prefixes):
            v = {"claim": r["claim"], "paper": r["paper"]}
            for s_, w in r["verdict"].items():
                v[s_] = w + (f" / dyn. {r['verdict_dynamic'][s_]}" if "verdict_dynamic" in r else "")
            v["why"] = (next(iter(r["why"].values())) or "—")[:300]
            verdicts.append(v)
    return verdicts
