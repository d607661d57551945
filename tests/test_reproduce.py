"""``gearbox reproduce``: the verdict rules on constructed curves, and the whole pipeline on quick settings."""
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from mbs.cli import app
from mbs.studies.reproduce import judge


def test_trend_rules_on_constructed_curves():
    x = np.array([3, 6, 9, 12, 15, 18], float)
    falls = 100 - 2 * x
    assert judge.trend(x, falls, 3, 18, "falls").verdict == "reproduced"
    assert judge.trend(x, falls, 3, 18, "rises").verdict == "not reproduced"
    wiggle = falls + np.array([0, 8, 0, 8, 0, 8])          # a regular wiggle is the curve's own scatter: still monotone
    assert judge.trend(x, wiggle, 3, 18, "falls").verdict == "reproduced"
    bump = np.array([100, 90, 80, 95, 60, 50], float)      # one step against it beyond twice the scatter
    assert judge.trend(x, bump, 3, 18, "falls").verdict == "partly"
    flat = 100 + 1e-5 * np.sin(x)                          # changes far below the 1e-3 floor
    j = judge.trend(x, flat, 3, 18, "falls", floor=1e-3)
    assert j.verdict == "not reproduced" and "flat" in j.why
    k = np.array([10, 30, 50, 100, 200, 400, 800], float)
    knee = np.array([10, 8, 9, 10, 12, 12.1, 12.15])
    assert judge.trend(k, knee, 10, 30, "falls").verdict == "reproduced"
    assert judge.trend(k, knee, 30, 200, "rises").verdict == "reproduced"
    assert judge.levels_off(k, knee, 200, 800, (30, 200)).verdict == "reproduced"
    assert judge.levels_off(k, 2 * k, 200, 800, (30, 200)).verdict == "not reproduced"


def test_range_and_comparison_rules():
    assert judge.force_range(-2200, 2400, -2300, 2440).verdict == "reproduced"
    assert judge.force_range(-1200, 1300, -2300, 2440).verdict == "partly"
    assert judge.force_range(-370, 360, -2300, 2440).verdict == "not reproduced"
    assert judge.value_range(0.975, 1.03, 0.974, 1.032, tol=0.01).verdict == "reproduced"
    assert judge.value_range(0.95, 1.05, 0.974, 1.032, tol=0.01).verdict == "partly"
    assert judge.greater(2.0, 1.0, "a vs b").verdict == "reproduced"
    assert judge.greater(1.0, 2.0, "a vs b").verdict == "not reproduced"
    with pytest.raises(ValueError):
        judge.Judgement("maybe")


@pytest.mark.slow
def test_reproduce_quick_writes_every_claim_with_a_verdict_and_a_cause(reproduction_dir):
    """Quick settings (50-period window, 3 counts, 4 stiffnesses), both solvers, two sensitivity variants."""
    out = reproduction_dir
    rep = json.loads((out / "reproduction.json").read_text())
    rows = [c for c in rep["claims"] if "fourier" in c["verdict"]]
    assert len(rows) >= 18 and {"fourier", "exact"} <= set(rows[0]["verdict"])
    for c in rep["claims"]:
        for solver, v in c["verdict"].items():
            assert v in judge.WORDS
            assert v == "reproduced" or c["why"][solver].strip(), (c["id"], solver)
    ids = {c["id"] for c in rep["claims"]}
    assert {"fig5.output_Z_range", "fig7.diff_internal_range", "stiffness.Bp_values", "stiffness.Bm_values",
            "count.input_falls", "stiffness.shafts_level_above_200"} <= ids
    assert rep["sensitivity"] and {s["verdict"] for s in rep["sensitivity"]} <= set(judge.WORDS)
    assert rep["answer"]["statement"] and rep["answer"]["isolator_roots"]
    assert (out / "reproduction.md").read_text().count("\n| ") >= len(rep["claims"])
    assert all((out / f).is_file() for f in rep["meta"]["figures"])
    # resumable: the CLI on the same directory reuses every case
    r2 = CliRunner().invoke(app, ["reproduce", "--out", str(out), "--quick", "--serial"])
    assert r2.exit_code == 0, r2.output
    assert "computed" not in r2.output.replace("0 computed", "") and "claims:" in r2.output


def test_reproduce_refuses_bad_options(tmp_path):
    r = CliRunner().invoke(app, ["reproduce", "--out", str(tmp_path / "x"), "--solver", "transient"])
    assert r.exit_code == 2 and "--solver" in r.output and not (tmp_path / "x").exists()


def test_every_study_has_its_own_store_and_grid():
    """Study names are store directories: two variants must never share one (a sign is part of the name)."""
    from mbs.studies.reproduce.plan import STIFFNESS_N_PER_UM, VARIANTS, Study, studies
    plan = studies(("fourier", "exact"))
    assert len({s.name for s in plan}) == len(plan) == 4 + 2 * (len(VARIANTS) - 1)
    assert Study("count", "inner shell mass −30 %", "fourier").name != Study("count", "inner shell mass +30 %",
                                                                             "fourier").name
    # the sensitivity grid keeps at least three points in each of the paper's stiffness ranges
    grid = Study("stiffness", "isolator damping 0 N·s/m", "fourier").grid()
    for lo, hi in ((10, 30), (30, 200), (200, 800)):
        assert sum(lo <= k <= hi for k in grid) >= 3
    assert Study("stiffness", "baseline", "fourier").grid() == STIFFNESS_N_PER_UM
