"""Execute every validation notebook (validation/*.py, jupytext percent format) at CI-size settings and
assert the numbers they show.  Notebooks show, this file asserts.

Each notebook runs as a script in a subprocess with ``VALIDATION_COARSE=1`` and a temporary
``VALIDATION_FIGURES`` directory, and writes ``<name>.json`` there with the numbers of its tables;
the assertions below read that file.  Nothing is skipped or xfailed: every component the
notebooks use is in the tree.

Also: no committed ``.ipynb`` may carry outputs, and every notebook opens with a parameters cell.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from mbs.post.metrics import lsc_rel_diff

pytestmark = pytest.mark.slow       # the quick tier (-m "not slow") leaves this module out

ROOT = Path(__file__).resolve().parent.parent
VALIDATION = ROOT / "validation"
NOTEBOOKS = sorted(p for p in VALIDATION.glob("*.py") if not p.name.startswith("_"))
PAPER = [p.stem for p in NOTEBOOKS if p.stem.startswith("paper_")]
EXPECTED = {"paper_fig05_06_bearing_forces", "paper_fig07_08_lsc", "paper_fig09_11_isolator_count",
            "paper_fig12_14_isolator_stiffness", "check_planetary_modes", "check_journal_bearings",
            "check_mesh_stiffness", "check_solvers", "check_fe_case"}
TIMEOUT_S = 300


@pytest.fixture(scope="session")
def figures_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("validation_figures")


_RUNS: dict[str, dict] = {}


def run_notebook(stem: str, figures_dir: Path, reproduction: Path | None = None) -> dict:
    """Run one notebook once per session; return its JSON results."""
    if stem not in _RUNS:
        env = dict(os.environ, VALIDATION_COARSE="1", VALIDATION_FIGURES=str(figures_dir), MPLBACKEND="Agg")
        if reproduction is not None:
            env["VALIDATION_REPRODUCTION"] = str(reproduction)
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        env.setdefault("OMP_NUM_THREADS", "1")
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        proc = subprocess.run([sys.executable, str(VALIDATION / f"{stem}.py")], cwd=ROOT, env=env,
                              capture_output=True, text=True, timeout=TIMEOUT_S)
        assert proc.returncode == 0, f"{stem} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-5000:]}"
        out = figures_dir / f"{stem}.json"
        assert out.is_file(), f"{stem} wrote no {out.name}"
        _RUNS[stem] = json.loads(out.read_text())
    return _RUNS[stem]


def test_all_expected_notebooks_present():
    assert {p.stem for p in NOTEBOOKS} == EXPECTED
    assert (VALIDATION / "README.md").is_file()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_percent_format_with_parameters_cell(path):
    import jupytext
    nb = jupytext.read(path)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, path.name
    assert "parameters" in code[0].metadata.get("tags", []), f"{path.name}: first code cell is not tagged parameters"
    assert "COARSE" in code[0].source and "FIGURES" in code[0].source
    assert nb.cells[0].cell_type == "markdown"


def test_committed_notebooks_carry_no_outputs():
    try:
        listed = subprocess.run(["git", "ls-files", "*.ipynb"], cwd=ROOT, capture_output=True, text=True, check=True)
        files = [ROOT / f for f in listed.stdout.split()]
    except (OSError, subprocess.CalledProcessError):
        files = [p for p in ROOT.rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts]
    dirty = []
    for f in files:
        nb = json.loads(f.read_text())
        for c in nb.get("cells", []):
            if c.get("cell_type") == "code" and (c.get("outputs") or c.get("execution_count") is not None):
                dirty.append(str(f.relative_to(ROOT)))
                break
    assert not dirty, f"notebooks committed with outputs (strip them: jupyter nbconvert --clear-output): {dirty}"


# ----------------------------------------------------------------------------------------------
# independent checks
def test_check_planetary_modes(figures_dir):
    r = run_notebook("check_planetary_modes", figures_dir)
    assert len(r["max_relative_deviation"]) == 6
    for case, dev in r["max_relative_deviation"].items():
        assert dev <= r["tolerance"] == 1e-3, case


def test_check_journal_bearings(figures_dir):
    r = run_notebook("check_journal_bearings", figures_dir)
    assert len(r["table"]) == 10 and r["all_pass"]
    assert r["worst_relative"] <= r["rtol"] == 0.06


def test_check_mesh_stiffness(figures_dir):
    r = run_notebook("check_mesh_stiffness", figures_dir)
    assert len(r["table"]) == 4
    assert r["worst_abs_error"] < r["tolerance"]
    assert r["notes_max_dev_pct"] < 1e-3


def test_check_solvers(figures_dir):
    r = run_notebook("check_solvers", figures_dir)
    tol, chk = r["tolerances"], r["checks"]
    bearings = [k for k in chk if not k.startswith("B_")]
    assert {"input", "output", "planet_enc_1", "planet_diff_1"} <= set(bearings)
    for name in bearings:
        assert abs(chk[name]["transient_vs_exact_rms"]) <= tol["rms"], name
        assert chk[name]["sample_max_rel"] <= tol["sample"], name
        if name.startswith("planet"):
            assert abs(chk[name]["fourier_vs_exact_rms"]) <= tol["planet_fourier"], name
    for st in ("differential", "encased"):
        b = chk[f"B_{st}"]
        assert abs(lsc_rel_diff(b["transient"], b["exact"])) <= tol["lsc"], st       # as B − 1
    # the paper's LTI approximation is visible where the notebook says it is
    assert abs(chk["input"]["fourier_vs_exact_rms"]) > 0.1
    assert chk["B_differential"]["fourier"] - chk["B_differential"]["exact"] > 0.05


def test_check_fe_case_fe_vs_analytic(figures_dir):
    r = run_notebook("check_fe_case", figures_dir)
    assert r["fe_pass"]


def test_check_fe_case_craig_bampton_vs_full_fe(figures_dir):
    cb = run_notebook("check_fe_case", figures_dir)["craig_bampton"]
    assert cb["rows"] and cb["pass"], cb["rows"]


# ----------------------------------------------------------------------------------------------
# paper reproduction: the tables exist, are complete, and the explanations they give hold
def _fig05_table_shows_the_baseline(table, base):
    """The paper-vs-ours rows print the baseline's own numbers (a table that drifted from its data fails)."""
    rows = {row["quantity"]: row for row in table}
    o = base["output"]
    for d in ("Z", "Y"):
        assert rows[f"output {d} range [N]"]["ours"] == f"{o[f'{d}_min']:.0f} … {o[f'{d}_max']:.0f}"
    assert rows["output: Z amplitude > Y"]["ours"] == ("yes" if o["Z_ptp"] > o["Y_ptp"] else "no")


def _fig07_table_shows_the_ranges(table, ours, paper):
    """Each mesh row prints our range and its difference to the paper's, from the notebook's numbers."""
    rows = {row["stage / mesh"]: row for row in table}
    for key, (lo, hi) in paper.items():
        if key not in ours or not isinstance(ours[key], (list, tuple)):
            continue
        a, b = ours[key]
        assert rows[key]["ours"] == f"{a:.3f} – {b:.3f}", key
        assert rows[key]["difference (min, max)"] == f"{a - lo:+.3f}, {b - hi:+.3f}", key


def _verdicts(rows):
    """Every verdict row a notebook shows carries one of the three words per solver and a cause."""
    assert rows
    for row in rows:
        for k, v in row.items():
            if k in ("fourier", "exact", "modal"):
                assert v.split(" / ")[0] in ("reproduced", "partly", "not reproduced"), row
        assert row["why"].strip(), row


def test_paper_fig05_06(figures_dir, reproduction_dir):
    r = run_notebook("paper_fig05_06_bearing_forces", figures_dir, reproduction_dir)
    _verdicts(r["verdicts"])
    _fig05_table_shows_the_baseline(r["table"], r["baseline"])
    inp, out = r["baseline"]["input"], r["baseline"]["output"]
    # the tilting carrier shares its weight by the lever rule (the table's row): input : output = 2.35 on the
    # default stations, and neither journal is pinched (|mean Z| < 10 % of |mean Y|)
    share = next(row for row in r["table"] if row["quantity"].startswith("journal weight shares"))
    lever = float(share["difference"].split("=")[-1])
    assert inp["Y_mean"] / out["Y_mean"] == pytest.approx(lever, rel=0.05)
    for j in (inp, out):
        assert abs(j["Z_mean"]) < 0.1 * abs(j["Y_mean"])
    sens = {row["variant"]: row for row in r["sensitivity"]}
    # ... while the paper's forms of the seam pinch the journals: kN horizontal means
    paper = next(v for k, v in sens.items() if k.startswith("paper forms"))
    assert max(abs(paper["input Z mean [N]"]), abs(paper["output Z mean [N]"])) > 10 * abs(inp["Z_mean"])
    ex, fo = sens["exact (short window)"], sens["Fourier (short window)"]
    # the notebook's explanation: dropping ΔK·ΔX (Eq. 27) inflates the carrier-journal forces' dynamic part
    # (their total RMS is the static weight share now that the output journal carries the output shaft)
    assert ex["output Z ptp [N]"] < 0.9 * fo["output Z ptp [N]"]
    # the planet-bearing RMS is dominated by the static load: solver-independent within 1 %
    assert ex["enc-1 RMS [N]"] == pytest.approx(fo["enc-1 RMS [N]"], rel=0.01)


def test_paper_fig07_08(figures_dir, reproduction_dir):
    r = run_notebook("paper_fig07_08_lsc", figures_dir, reproduction_dir)
    _verdicts(r["verdicts"])
    ours, paper = r["ours"], r["paper"]
    _fig07_table_shows_the_ranges(r["table"], ours, paper)
    # with the paper's method the differential-stage LSC lands near the paper's (B 1.133)
    assert ours["differential B"] == pytest.approx(paper["differential internal"][1], abs=0.05)
    for kind in ("external", "internal"):
        lo, hi = ours[f"differential {kind}"]
        assert abs(lo - paper[f"differential {kind}"][0]) < 0.1 and abs(hi - paper[f"differential {kind}"][1]) < 0.1
    # the encased stage: with the supports against the case B_m is within 0.05 of the paper's (1.043); the
    # paper's grounded supports (Eqs. 19/21) are what moves it most, up by > 0.05, all four paper forms by > 0.15
    sens = {row["variant"]: row for row in r["sensitivity"]}
    assert abs(ours["encased B"] - 1.043) < 0.05
    paper = next(k for k in sens if k.startswith("paper forms"))
    same_case = [v for v in sens if "short window" not in v]
    assert max(same_case, key=lambda v: sens[v]["encased B"]) == paper
    assert sens["supports to ground (Eqs. 19/21)"]["encased B"] - sens["baseline"]["encased B"] > 0.05
    assert sens[paper]["encased B"] - sens["baseline"]["encased B"] > 0.15
    # ... and the differential one partly by the LTI approximation
    ex, fo = sens["exact (short window)"], sens["Fourier (short window)"]
    assert ex["differential B"] < fo["differential B"] - 0.05


@pytest.mark.parametrize("stem, n, prefix", [("paper_fig09_11_isolator_count", "counts", ("count.",)),
                                             ("paper_fig12_14_isolator_stiffness", "stiffness_N_per_um",
                                              ("stiffness.", "conclusions."))])
def test_paper_sweeps(figures_dir, reproduction_dir, stem, n, prefix):
    """The sweep notebooks show the reproduction's studies and verdicts (no computation of their own): every
    curve has a point per grid value, every claim of their sections is in the table with a verdict."""
    r = run_notebook(stem, figures_dir, reproduction_dir)
    assert r["case"] == "reduced"
    for label, pts in r["curves"].items():
        assert len(pts) == len(r[n]) >= 3 and all(v > 0 for v in pts), label
    rep = json.loads((reproduction_dir / "reproduction.json").read_text())
    want = {c["claim"] for c in rep["claims"] if c["id"].startswith(prefix)}
    assert want == {row["claim"] for row in r["table"]}
    _verdicts(r["table"])
