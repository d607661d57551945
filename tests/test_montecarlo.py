"""gearbox montecarlo (issue 20): superposed unit responses equal direct solves; statistics; validation.

The gearbox is the default reduced case on a short window (40 differential mesh periods) with a few
random errors, so that a direct solve of a sample takes well under a second.
"""
import json

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from conftest import assert_lsc_close
from mbs.cli import app
from mbs.model.config import from_dict
from mbs.studies.montecarlo import loads_study
from mbs.studies.montecarlo.evaluate import ACCURACY, evaluate
from mbs.studies.montecarlo.responses import build_at_loads, histories, solve
from mbs.studies.montecarlo.runner import prepare, unit_responses
from mbs.studies.montecarlo.stats import quantile_ci
from mbs.studies.montecarlo.tables import build_tables
from mbs.studies.montecarlo.variables import draw, sample_table, variables
from mbs.post.results import Results
from mbs.studies.sweep.executors import SerialExecutor
from gearbox_base.units import ConfigError

STUDY = """
[montecarlo]
samples = 600
seed = 3
chunk = 250
precision = "{precision}"
[config]
solver.n_mesh_periods = 40
bearings.theory = "short"
[errors.eccentricity]
gears = ["s1", "p2", "r1", "m4", "r2"]
amplitude = {{ distribution = "uniform", low = "0 um", high = "1 tol" }}
[errors.pin_position]
planets = ["p1", "m2", "m5"]
tangential = {{ distribution = "normal", mean = "0 um", std = "0.5 tol" }}
radial = {{ distribution = "truncnormal", mean = "1 um", std = "2 um", low = "-3 um", high = "3 um" }}
[errors.transmission_error]
meshes = ["sp3", "rm1"]
amplitude = {{ distribution = "rayleigh", scale = "0.4 tol" }}
"""


@pytest.fixture(scope="module")
def model():
    """The study's error-free model, its unit responses and double/single tables."""
    st = loads_study(STUDY.format(precision="double"))
    prep = prepare(st)
    units = unit_responses(prep, SerialExecutor())
    tables = {p: build_tables(units, units[0]["layout"], p) for p in ("double", "single")}
    return st, prep, units, tables


def direct(prep, inputs):
    """Results of the direct steady state of one sample (film coefficients at the same loads)."""
    cfg = from_dict(sample_table(prep["base"], prep["variables"], inputs))
    system = build_at_loads(cfg, prep["loads"])
    return Results.from_response(solve(system, cfg, "fourier"))


def test_superposed_histories_equal_direct_solves(model):
    st, prep, units, _ = model
    inputs, C = draw(prep["variables"], 11, 0, 3)
    assert C.shape == (3, 1 + len(prep["units"])) and len(prep["units"]) == 2 * 5 + 2 * 3 + 2 * 2
    for i in range(3):
        res = direct(prep, inputs[i])
        h = histories(res.response)
        for key in ("mesh", "bearing", "foundation"):
            sup = np.tensordot(C[i], np.stack([u[key] for u in units]), axes=1)
            rel = np.abs(sup - h[key]).max() / np.abs(h[key]).max()
            assert rel < 1e-9, (key, rel)


@pytest.mark.slow
def test_superposition_holds_for_the_exact_periodic_solver():
    """The harmonic balance (ΔK·ΔX kept) is linear in the errors too; superposition then holds to the
    solver's iteration tolerance, not to round-off: at 1e-13 (GMRES residual and pruned lines) the
    superposed histories equal a direct solve to 1e-9.  Rigid case: a solve in ~1 s."""
    text = STUDY.format(precision="double").replace("chunk = 250", 'chunk = 250\nsolver = "exact"')
    text = text.replace("[config]", '[config]\ncase.model = "rigid"\nsolver.exact_tolerance = 1e-13')
    text = text.split("[errors.pin_position]")[0]
    text = text.replace('gears = ["s1", "p2", "r1", "m4", "r2"]', 'gears = ["m4"]')
    st = loads_study(text)
    prep = prepare(st)
    units = unit_responses(prep, SerialExecutor())
    inputs, C = draw(prep["variables"], 13, 0, 1)
    cfg = from_dict(sample_table(prep["base"], prep["variables"], inputs[0]))
    h = histories(solve(build_at_loads(cfg, prep["loads"]), cfg, "exact"))
    for key in ("mesh", "bearing"):
        sup = np.tensordot(C[0], np.stack([u[key] for u in units]), axes=1)
        assert np.abs(sup - h[key]).max() / np.abs(h[key]).max() < 1e-9, key


def test_vectorised_outputs_equal_the_results_of_direct_solves(model):
    st, prep, units, tables = model
    inputs, C = draw(prep["variables"], 12, 0, 3)
    out, out32 = evaluate(tables["double"], C), evaluate(tables["single"], C)
    names = tables["double"].quantities
    for i in range(3):
        res = direct(prep, inputs[i])
        s = res.summary()
        for stage in ("differential", "encased"):
            assert_lsc_close(out[f"B.{stage}"][i], s["lsc"][stage]["B"], 1e-8, stage)        # as B − 1
            assert abs(out32[f"B.{stage}"][i] - s["lsc"][stage]["B"]) <= ACCURACY["single"]["lsc_abs"]
            for kind in ("external", "internal"):
                assert_lsc_close(out[f"lsc.{stage}.{kind}"][i], s["lsc"][stage][kind], 1e-8, f"{stage} {kind}")
        forces = {**res.bearing, "foundation": res.foundation}
        for q, name in enumerate(names):
            F = forces[name]
            peak = np.sqrt((F ** 2).sum(axis=0)).max()
            assert out["peak"][i, q] == pytest.approx(peak, rel=1e-9)
            assert out32["peak"][i, q] == pytest.approx(peak, rel=2e-6)
            dyn = F - F.mean(axis=1, keepdims=True)
            assert out["rms_total"][i, q] == pytest.approx(np.sqrt((F ** 2).sum(axis=0).mean()), rel=1e-9)
            assert out["rms_dynamic"][i, q] == pytest.approx(np.sqrt((dyn ** 2).sum(axis=0).mean()), rel=1e-9)
        assert out["rms_dynamic"][i, -1] == pytest.approx(s["foundation_force_N"]["rms_dynamic"], rel=1e-9)


def test_samples_follow_their_distributions():
    st = loads_study(STUDY.format(precision="single"))
    vs = variables(st)
    inputs, C = draw(vs, 5, 0, 40000)
    names = [f"{v.family}.{n}" for v in vs for n in v.inputs]
    col = {n: inputs[:, i] for i, n in enumerate(names)}
    tol_s1 = vs[0].tolerance
    a = col["eccentricity.s1.amplitude"]
    assert a.min() >= 0 and a.max() <= tol_s1 and a.mean() == pytest.approx(tol_s1 / 2, rel=0.02)
    ph = col["eccentricity.s1.phase"]
    assert ph.min() >= 0 and ph.max() < 2 * np.pi and ph.mean() == pytest.approx(np.pi, rel=0.02)
    r = col["pin_position.m2.radial"]
    assert r.min() >= -3e-6 and r.max() <= 3e-6
    t = col["pin_position.p1.tangential"]
    assert t.std() == pytest.approx(0.5 * vs[5].tolerance, rel=0.02)
    te = np.hypot(*C[:, -4:-2].T) * 1e-6          # a Rayleigh amplitude times a random phase: a 2-D Gaussian
    assert np.std(C[:, -4]) * 1e-6 == pytest.approx(0.4 * vs[-2].tolerance, rel=0.02)
    assert te.mean() == pytest.approx(0.4 * vs[-2].tolerance * np.sqrt(np.pi / 2), rel=0.02)
    again, _ = draw(vs, 5, 0, 40000)
    assert np.array_equal(again, inputs)                       # (seed, chunk) fixes the samples


def test_quantile_interval_covers_at_its_confidence():
    """Order-statistic intervals of the 95 % quantile of a uniform variable: coverage near 95 %."""
    rng = np.random.default_rng(0)
    hits = [(ci["ci_low"] <= 0.95 <= ci["ci_high"]) for ci in
            (quantile_ci(rng.uniform(size=400), 0.95) for _ in range(600))]
    assert 0.93 <= np.mean(hits) <= 0.985
    q = quantile_ci(np.arange(1, 101), 0.5)
    assert q["value"] == 50.5 and q["ci_low"] < 50.5 < q["ci_high"]
    assert quantile_ci(np.arange(10.0), 0.99)["ci_high"] is None    # ten samples bound no 99 % quantile from above


@pytest.mark.slow
def test_command_writes_samples_and_statistics(model, tmp_path):
    st, prep, units, tables = model
    r = CliRunner().invoke(app, ["montecarlo", str(_write(tmp_path, STUDY.format(precision="single"))), "--out",
                                 str(tmp_path / "mc"), "--samples", "400", "--serial", "--verify", "2"])
    assert r.exit_code == 0, r.output
    ds = xr.open_dataset(tmp_path / "mc" / "samples.nc", engine="h5netcdf")
    names = [f"{v.family}.{n}" for v in prep["variables"] for n in v.inputs]
    assert ds.sizes["sample"] == 400 and ds["input"].values.tolist() == names
    assert set(ds["input_units"].values) == {"m", "rad"}
    # the same stream (seed 3, chunks of 250) as drawn here, evaluated on the same tables
    parts = [draw(prep["variables"], 3, c, n) for c, n in ((0, 250), (1, 150))]
    assert np.array_equal(ds["inputs"].values, np.vstack([p[0] for p in parts]))
    # against the double evaluation, within the stated single-precision accuracy (float32 products are
    # not bit-equal across machines or sample splits, so no bit-equality is asserted)
    expect = evaluate(tables["double"], np.vstack([p[1] for p in parts]))
    acc = ACCURACY["single"]
    assert np.abs(ds["B_encased"].values - expect["B.encased"]).max() <= acc["lsc_abs"]
    assert np.allclose(ds["rms_dynamic"].values, expect["rms_dynamic"], rtol=acc["rms_rel"], atol=0)
    assert np.abs(ds["B_encased"].values - 1).min() > 100 * acc["lsc_abs"]     # B − 1 is resolved by that accuracy
    s = json.loads((tmp_path / "mc" / "summary.json").read_text())
    assert s["accuracy"] == acc
    v = s["verification"]                           # measured on 2 full runs: written, finite, named
    assert v["samples"] == 2 and all(np.isfinite(x) for x in v["max_abs_rel_diff"].values())
    assert v["at"]["lsc_per_planet"].startswith("sample ") and "linearisation, measured on 2 full runs" in r.output
    q = s["outputs"]["B.differential"]["quantiles"]["95"]
    assert q["ci_low"] <= q["value"] <= q["ci_high"] and s["samples"] == 400
    assert q["value"] == pytest.approx(np.quantile(expect["B.differential"], 0.95), abs=acc["lsc_abs"])
    assert s["convergence_95"]["B.encased"]["n"][-1] == 400
    assert {"hist_lsc_B.png", "convergence_q95.png"} <= {p.name for p in (tmp_path / "mc").iterdir()}


def _verification_inputs(model, n=3):
    """A small double-precision run of the test study and the sample configs it verifies."""
    from mbs.studies.montecarlo.runner import run_montecarlo
    st, prep, units, tables = model
    return run_montecarlo(st, SerialExecutor(), samples=n)


def test_verification_machinery_sees_nothing_when_the_films_are_the_same(model):
    """The comparison of --verify, fed with direct solves at the Monte Carlo's own film loads (so only the
    superposition is compared), finds round-off: ≤ 1e-8 on every output.  With the films at each sample's
    own loads (the full run) it finds the linearisation error, which is not round-off."""
    from mbs.studies.montecarlo.verify import differences, verify_job
    st, prep, _, _ = model
    res = _verification_inputs(model)
    same = []
    for i in range(res.n):
        r = direct(prep, res.inputs[i])
        forces = {**r.bearing, "foundation": r.foundation}
        same.append({"lsc": {s: r.lsc(s) for s in ("differential", "encased")},
                     "rms_total": {q: float(np.sqrt(np.mean((F ** 2).sum(axis=0)))) for q, F in forces.items()},
                     "rms_dynamic": {q: float(np.sqrt(np.mean(((F - F.mean(axis=1, keepdims=True)) ** 2).sum(axis=0))))
                                     for q, F in forces.items()},
                     "peak": {q: float(np.hypot(*F).max()) for q, F in forces.items()}})
    d = differences(res, same)
    assert set(d["max_abs_rel_diff"]) == {"B.differential", "B.encased", "lsc_per_planet", "rms_total",
                                          "rms_dynamic", "peak"}
    assert max(d["max_abs_rel_diff"].values()) < 1e-8, d
    from mbs.studies.montecarlo.variables import sample_table
    full = [verify_job({"key": "v", "config": sample_table(res.meta["base"], res.variables, res.inputs[0]),
                        "solver": "fourier"})]
    lin = differences(res, full)["max_abs_rel_diff"]
    assert lin["B.encased"] > 1e-6 and lin["lsc_per_planet"] > 1e-6      # the films do move with the loads


def test_single_precision_meets_its_stated_accuracy(model):
    """float32 against float64 on the same 2000 samples, evaluated whole and in odd-sized pieces (another
    split of the products): every output within ``ACCURACY["single"]``, and the two splits agree to it."""
    st, prep, units, tables = model
    _, C = draw(prep["variables"], 7, 0, 2000)
    ref = evaluate(tables["double"], C)
    whole = evaluate(tables["single"], C)
    pieces = [evaluate(tables["single"], C[i:i + 137]) for i in range(0, len(C), 137)]
    acc = ACCURACY["single"]
    for got in (whole, {k: np.concatenate([p[k] for p in pieces]) for k in whole}):
        for k in ref:
            if k.startswith(("lsc.", "B.")):
                assert np.abs(got[k] - ref[k]).max() <= acc["lsc_abs"], k
        assert (np.abs(got["peak"] - ref["peak"]) / ref["peak"]).max() <= acc["peak_rel"]
        assert np.allclose(got["rms_dynamic"], ref["rms_dynamic"], rtol=acc["rms_rel"], atol=0)
    assert np.abs(whole["B.encased"] - ref["B.encased"]).max() > 0          # float32 is exercised, not bypassed


def _write(tmp_path, text):
    p = tmp_path / "study.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("patch, message", [
    (("[errors.transmission_error]", "[errors.backlash]"), "errors.backlash: unknown error family"),
    (('distribution = "uniform", low = "0 um", high = "1 tol"', 'distribution = "normal", mean = "0 um", std = "1 tol"'),
     "errors.eccentricity.amplitude: an amplitude must be >= 0"),
    (('"s1", "p2"', '"s1", "p7"'), "errors.eccentricity.gears: no gear named 'p7'"),
    (('high = "1 tol"', 'high = "1 tolerance"'), "errors.eccentricity.amplitude.high: cannot read"),
    (('std = "0.5 tol"', 'std = "-1 um"'), "errors.pin_position.tangential.std: must be >= 0"),
    (('precision = "single"', 'precision = "half"'), "montecarlo.precision: 'half' is not allowed"),
    (("samples = 600", 'solver = "transient"'), "montecarlo.solver: 'transient' is not available"),
    (("solver.n_mesh_periods = 40", "solver.n_mesh_periods = 4"), "config: the gearbox configuration is invalid"),
])
def test_bad_studies_are_one_line_errors_and_write_nothing(tmp_path, patch, message):
    text = STUDY.format(precision="single").replace(*patch)
    with pytest.raises(ConfigError) as e:
        loads_study(text)
    assert str(e.value).startswith(message) and "\n" not in str(e.value)
    r = CliRunner().invoke(app, ["montecarlo", str(_write(tmp_path, text)), "--out", str(tmp_path / "mc")])
    assert r.exit_code == 2 and "error: " + message in r.output
    assert not (tmp_path / "mc").exists()


def test_bad_options_are_one_line_errors(tmp_path):
    p = _write(tmp_path, STUDY.format(precision="single"))
    for args, message in ((["--samples", "0"], "--samples: must be >= 1"), (["--seed", "-1"], "--seed: expected an integer in [0, 2**64 - 1"),
                          (["--scheduler", "localhost:8786"], "--scheduler: 'localhost:8786' is not a scheduler address"),
                          (["--samples", "5", "--verify", "6"], "--verify: must be between 0 and the number of samples (5)")):
        r = CliRunner().invoke(app, ["montecarlo", str(p), "--out", str(tmp_path / "mc"), *args])
        assert r.exit_code == 2 and message in r.output, r.output
    assert not (tmp_path / "mc").exists()


@pytest.mark.slow    # the example's 41 unit responses and 10 full runs on the reduced case: ~1.5 min
def test_readme_quotes_the_measured_linearisation_error(tmp_path):
    """The README's linearisation figures are what `--verify 10` measures on the example study (the first 10
    samples do not depend on --samples: the stream is (seed, chunk))."""
    import re
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    r = CliRunner().invoke(app, ["montecarlo", str(root / "studies" / "montecarlo_grade5.toml"), "--out",
                                 str(tmp_path / "mc"), "--samples", "100", "--verify", "10", "--serial", "--no-figures"])
    assert r.exit_code == 0, r.output
    m = json.loads((tmp_path / "mc" / "summary.json").read_text())["verification"]["max_abs_rel_diff"]
    text = " ".join((root / "README.md").read_text().split())
    quoted = re.search(r"encased B − 1 ([0-9.]+) %, a planet's LSC − 1 ([0-9.]+) %, differential B − 1 ([0-9.]+) %, "
                       r"bearing and foundation RMS ([0-9.]+) %, dynamic RMS ([0-9.]+) %, peaks ([0-9.]+) %", text)
    assert quoted, "the README's --verify sentence"
    for k, q in zip(("B.encased", "lsc_per_planet", "B.differential", "rms_total", "rms_dynamic", "peak"), quoted.groups()):
        digits = len(q.split(".")[1])
        assert round(100 * m[k], digits) == float(q), (k, 100 * m[k], q)
