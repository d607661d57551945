"""Isolator resonance map on a small stand-in case (the reduced twin-layer case has its own tests)."""
import numpy as np
import pytest

from mbs import api
from mbs.model.config import loads
from mbs.analyses.isolator_map import run_isolator_map

from conftest import lumped_twin_layer_case


def lumped_case_of(cfg):
    """The stand-in case for a config's isolators (the factory signature of run_isolator_map)."""
    return lumped_twin_layer_case(cfg.case.n_isolators, cfg.case.isolator_stiffness, cfg.case.isolator_damping)

CFG = '[bearings]\ntheory = "short"\n'


def test_shell_mode_rises_with_isolator_stiffness():
    """Gear-train modes stay put while the inner-shell mode on its isolators moves up with stiffness
    (the train rides on the shell through its bearings and the floating members' case-referenced
    supports, so it is not a bare √(n·k/M) oscillator).  The two lowest modes (≈1.3 Hz, the carrier's
    tilt on its lightly loaded journals near half the carrier speed) do not involve the isolators."""
    cfg = loads(CFG + '[case]\nisolator_damping = "100 N*s/m"\n')   # lightly damped: an oscillatory shell mode
    ks = np.array([1e6, 4e6, 16e6])
    m = run_isolator_map(cfg, "isolator_stiffness_N_m", ks, case_factory=lumped_case_of, n_modes=30)
    F = m.frequencies_Hz
    moved = np.where(np.abs(F[2] - F[0]) > 0.01 * F[0])[0]
    assert len(moved) >= 1 and moved[0] >= 2           # the lowest gear-train modes do not move
    np.testing.assert_allclose(F[:, :moved[0]], np.repeat(F[[0], :moved[0]], 3, axis=0), rtol=1e-2)
    k = moved[0]
    assert F[0, k] < F[1, k] < F[2, k]
    assert set(m.nearest) >= {"f1", "f2"}


def test_counts_validated():
    from gearbox_base.units import ConfigError
    with pytest.raises(ConfigError, match="integers in \\[3, 18\\]"):
        run_isolator_map(loads(CFG), "n_isolators", [2, 5], case_factory=lumped_case_of)


def test_soft_isolators_transmit_less_force_to_the_foundation():
    """Same train, isolators 1000× stiffer (near-rigid mounting): more dynamic force reaches the
    foundation; with soft isolators the transmissibility drops (everything the train puts into the case,
    its bearings and the floating members' case-referenced supports alike, passes the isolators)."""
    cfg = loads(CFG + "[solver]\nn_mesh_periods = 100\n")
    tr = {}
    for k in (7.3e6, 7.3e9):
        res = api.run(cfg, system=api.build_system(cfg, case=lumped_twin_layer_case(18, k, 6.6e3)))
        tr[k] = res.summary()["transmissibility"]["bearings_to_foundation_rms_dynamic"]
    assert 0 < tr[7.3e6] < 0.9 * tr[7.3e9]
