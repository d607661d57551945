"""Exudyn transient (issue 4): single planetary stage vs the frequency-domain steady state, the
inertial <-> carrier-frame map, user function vs C++ path, tooth separation, CLI.

Step and settling used here (why they give < 1 %): h = T_mesh/96 (generalized-α, ρ∞ = 0.9,
phase error ≈ (ωh)²/12 ≈ 3.6e-4 on the mesh fundamental); start from the static solution and
settle 0.05 s = 20 mesh periods, many time constants of the mesh modes (ζ = 0.05 at
460–1500 Hz: τ = 1/(ζω) ≤ 7 ms); the lightly damped bearing modes are barely excited because
the start is the static deflection.  The remaining difference to the Fourier solution is the
ΔK·ΔX term it neglects, second order in the 10 % stiffness harmonic here.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import assert_lsc_close
from mbs import api
from mbs.model.config import loads
from mbs.post.results import Results
from mbs.solvers.fourier import run_fourier
from mbs.solvers.static import static_solution
from mbs.solvers.inertial import build_inertial_model
from mbs.solvers.transient import TransientOptions, run_transient


def lumped_toml(harmonic=0.1, carrier_speed=50.0, errors=("5 um", "0 um", "0 um"), torque=200.0, f_mesh=400.0):
    errs = ", ".join(f'"{e}"' for e in errors)
    return f'''
[lumped_stage]
n_planets = 3
sun_speed = "{2 * math.pi * f_mesh + carrier_speed} rad/s"
carrier_speed = "{carrier_speed} rad/s"
sun_torque = "{torque} N*m"
stiffness_harmonic = {harmonic}
mesh_damping_ratio = 0.05
k_torsion_carrier = "1e8 N/m"
pin_position_errors = [{errs}]
'''


def lumped_system(**kw):
    cfg = loads(lumped_toml(**kw))
    return cfg, api.build_system(cfg)


def test_inertial_map_roundtrip_and_rotating_static_equilibrium():
    """Static deflection X̄ of the rotating-frame model, carried into the inertial frame (planets
    orbiting), is in equilibrium there: M q̈e (orbit acceleration) = forces, with no G, Kω or
    centrifugal term written in the inertial model (they come out of the inertial dynamics)."""
    cfg = loads('[case]\nmodel = "rigid"\n[operating]\ngravity = "0 m/s**2"\n[mesh]\nharmonics = 0\n'
                '[errors]\neccentricity = false\n')
    s = api.build_system(cfg)
    m = build_inertial_model(s)
    q0 = static_solution(s)
    scale = np.abs(m.Ke).max() * np.abs(q0).max()
    for t in (0.0, 0.0371, 0.2):
        qe, ve = m.from_linear(t, q0, np.zeros_like(q0))
        q, qd = m.to_linear(np.array([t]), qe[:, None], ve[:, None])
        np.testing.assert_allclose(q[:, 0], q0, atol=1e-15 * np.abs(q0).max() + 1e-18)
        assert np.abs(qd).max() < 1e-12
        h = 1e-6
        acc = (m.from_linear(t + h, q0, 0 * q0)[1] - m.from_linear(t - h, q0, 0 * q0)[1]) / (2 * h)
        res = m.Me @ acc - m.total_force(t, qe, ve)
        assert np.abs(res).max() < 1e-7 * scale
    assert set(m.split["rotating"]) >= {"sp1", "rp1", "planet_diff_1"}
    assert {"input", "output", "sm1", "planet_enc_1"} <= set(m.split["constant"])


def test_single_planetary_stage_transient_vs_steady_states_within_1_percent():
    cfg, s = lumped_system()
    r = run_transient(s, TransientOptions(n_periods=100, initial="static", settle=0.05))
    tr = Results.from_response(r)
    fo = Results.from_response(run_fourier(s, t=r.t))
    assert r.meta["threads"] == 1
    for name in tr.bearing:
        assert tr.rms_resultant(name) == pytest.approx(fo.rms_resultant(name), rel=1e-2)
        # the dynamic part alone (mean removed) within a few per cent as well
        dt = np.sqrt(np.mean(np.sum((tr.bearing[name] - tr.bearing[name].mean(1, keepdims=True)) ** 2, 0)))
        df = np.sqrt(np.mean(np.sum((fo.bearing[name] - fo.bearing[name].mean(1, keepdims=True)) ** 2, 0)))
        assert dt == pytest.approx(df, rel=3e-2)
    # load sharing as B − 1 against the exact orbit (ΔK·ΔX kept; the Fourier method drops it, 2.5 % of B − 1
    # here), from that orbit: from the static state after 0.05 s the start transient still shifts B − 1 by
    # 3 % and a planet's LSC − 1 by 22 % (mesh forces 14 N off on a 23 N fluctuation), which a 1 % test on B
    # itself called agreement.  Measured from the orbit: 0.14 %.
    from mbs.solvers.exact import run_periodic
    r0 = run_transient(s, TransientOptions(n_periods=100, initial="exact", settle=0.0))
    t0, ex = Results.from_response(r0), Results.from_response(run_periodic(s, t=r0.t))
    assert_lsc_close(t0.lsc("stage")["B"], ex.lsc("stage")["B"], 1e-2, "B")
    for kind in ("external", "internal"):
        assert_lsc_close(t0.lsc("stage")[kind], ex.lsc("stage")[kind], 1e-2, kind)


def test_automatic_steady_state_detection():
    """settle = "auto": chunks of one period of the lowest line (rotating gravity at the carrier
    speed here) until the chunk means of bearing and mesh forces change by < settle_tol (relative
    to their RMS) between chunks."""
    cfg, s = lumped_system()
    r = run_transient(s, TransientOptions(n_periods=40, initial="fourier", settle="auto", settle_tol=1e-3))
    h = r.meta["settle_history"]
    assert r.meta["settled"] and h[0]["chunk_s"] == pytest.approx(2 * math.pi / 50.0, rel=0.05)
    assert h[-1]["max_rel_change"] < 1e-3 and r.meta["t_record_start_s"] >= 2 * h[0]["chunk_s"]
    tr, fo = Results.from_response(r), Results.from_response(run_fourier(s, t=r.t))
    assert tr.rms_resultant("planet_1") == pytest.approx(fo.rms_resultant("planet_1"), rel=1e-2)


def test_user_function_model_equals_builtin_model_constant_stiffness():
    """Trap 1: user functions + threads are silently wrong.  Threads stay at 1, and the same
    constant-stiffness model integrated with every element in the Python force equals the one
    with everything in Exudyn's C++ matrices."""
    from mbs.solvers.exudyn_model import build_exudyn, read_sensors, simulation_settings, solve_chunk
    cfg, s = lumped_system(harmonic=0.0, carrier_speed=0.0, errors=("0 um", "0 um", "0 um"))
    q0 = static_solution(s)
    q_start = q0 + 2e-6 * np.random.default_rng(1).standard_normal(s.n)
    out = []
    for all_user in (False, True):
        m = build_inertial_model(s, all_in_user=all_user)
        if not all_user:
            assert not m.split["rotating"]
        qe, ve = m.from_linear(0.0, q_start, np.zeros(s.n))
        em = build_exudyn(m, qe, ve, user_functions=all_user)
        h = 1 / (400.0 * 192)
        st = simulation_settings(h, 960, 0.0, 6 * h)
        assert st.parallel.numberOfThreads == 1
        solve_chunk(em, st)
        out.append(read_sensors(em)[1])
        if all_user:
            assert m.n_calls > 0
    a, b = out
    dyn = np.abs(a - a[:, -1:]).max()
    assert dyn > 1e-8                      # something happened
    assert np.abs(a - b).max() < 1e-7 * dyn         # Newton tolerance level


def test_prestep_linear_element_equals_force_user_function():
    """The two ways of putting the time-varying part into Exudyn give the same history."""
    cfg, s = lumped_system()
    out = []
    for coupling in ("force", "prestep"):
        r = run_transient(s, TransientOptions(n_periods=4, initial="fourier", settle=0.0, coupling=coupling,
                                              newton_rel_tol=1e-10, newton_abs_tol=1e-6))
        assert r.meta["coupling"] == coupling
        out.append(r.q)
    dyn = np.abs(out[0] - out[0][:, :1]).max()
    assert np.abs(out[0] - out[1]).max() < 1e-7 * dyn


def test_tooth_separation_switch():
    cfg, s = lumped_system(harmonic=0.3, torque=2.0, errors=("40 um", "0 um", "0 um"))
    r = run_transient(s, TransientOptions(n_periods=40, initial="static", settle=0.01, contact_loss=True))
    assert r.contact_loss
    res = Results.from_response(r)
    P = np.vstack(list(res.mesh.values()))
    assert P.min() >= 0.0 and (P == 0).any()      # some tooth pairs separate


def test_cli_transient_and_compare(tmp_path):
    from typer.testing import CliRunner
    from mbs.cli import app
    cfgfile = tmp_path / "stage.toml"
    cfgfile.write_text(lumped_toml() + "\n[solver]\nn_mesh_periods = 30\n")
    runner = CliRunner()
    out = tmp_path / "tr"
    r = runner.invoke(app, ["transient", str(cfgfile), "--out", str(out), "--settle", "0.01", "--no-figures"])
    assert r.exit_code == 0, r.output
    summ = json.loads((out / "summary.json").read_text())
    assert summ["solver"] == "transient" and "planet_1" in summ["bearing_force_N"]
    assert (out / "results.nc").is_file()
    out2 = tmp_path / "cmp"
    r = runner.invoke(app, ["compare", str(cfgfile), "--out", str(out2), "--settle", "0.01"])
    assert r.exit_code == 0, r.output
    cmp = json.loads((out2 / "compare.json").read_text())
    for ref in ("exact", "fourier"):                      # a block per reference, each with its verdict
        row = cmp[ref]["bearings"]["planet_1"]["rms_resultant_N"]
        assert set(row) == {"transient", ref, "rel_diff"} and abs(row["rel_diff"]) < 1e-2
        assert "B" in cmp[ref]["lsc"]["stage"] and cmp[ref]["spectral_lines"]["planet_1"]["Z"]
        v = cmp[ref]["verdict"]
        assert v["agree"] == (v["max_abs_rel_diff"] <= v["tolerance"]) and v["text"] in r.output
    assert "transient vs exact: max |rel|" in r.output and "over RMS, min, max, peak and B − 1" in r.output
    assert all(cmp[ref]["verdict"]["verdict"] in ("agree", "differ") for ref in ("exact", "fourier"))
    assert "settling not checked (a fixed --settle time)" in r.output     # --settle 0.01: nothing checked it
    assert (out2 / "compare.md").read_text().startswith("# Transient")
    assert list(out2.glob("compare_*.png"))
    bad = runner.invoke(app, ["transient", str(cfgfile), "--out", str(tmp_path / "x"), "--initial", "cold"])
    assert bad.exit_code == 2 and not (tmp_path / "x").exists()
