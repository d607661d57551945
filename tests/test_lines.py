"""Line-spectrum evaluation: the factored exp(iωt) tables equal direct trigonometry."""
import numpy as np
import pytest

from mbs.model.lines import Lines, Phasors


@pytest.mark.parametrize("n", [50, 1000, 1024, 4097])
def test_phasor_tables_match_direct_trigonometry(n):
    rng = np.random.default_rng(n)
    freqs = np.sort(rng.uniform(0, 5e3, 37))
    t = 0.013 + 2.5e-5 * np.arange(n)
    amps = rng.standard_normal((37, 5)) + 1j * rng.standard_normal((37, 5))
    arg = 2 * np.pi * np.outer(freqs, t)
    ref = amps.real.T @ np.cos(arg) - amps.imag.T @ np.sin(arg)
    # phase up to 2π·5e3·0.12 ≈ 4e3 rad: both forms are exact to ~eps·phase·Σ|a| ≈ 1e-11
    assert np.abs(Phasors(freqs, t).evaluate(amps) - ref).max() < 1e-10
    assert np.abs(Phasors(freqs, t).evaluate(amps[:, 2]) - ref[2]).max() < 1e-10


def test_nonuniform_grid_falls_back_to_direct_evaluation():
    t = np.sort(np.random.default_rng(1).uniform(0, 0.1, 500))
    x = Lines(np.array([0.0, 120.0, 777.0]), np.array([2.0, 1 - 1j, 0.5j])).evaluate(t)
    ref = 2.0 + np.cos(2 * np.pi * 120 * t) + np.sin(2 * np.pi * 120 * t) - 0.5 * np.sin(2 * np.pi * 777 * t)
    assert np.abs(x - ref).max() < 1e-12
