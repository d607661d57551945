"""The one option parser: the forms it accepts and the SI values they give."""
import numpy as np
import pytest

from mbs.cli.parse import ISOLATOR_COUNTS, ISOLATOR_STIFFNESS, SPEEDS, Spec, parse_quantity, parse_values
from gearbox_base.units import ConfigError


def test_ranges_and_lists():
    assert np.allclose(parse_values("300:3600:12", SPEEDS), np.linspace(300, 3600, 12) * 2 * np.pi / 60)
    k = parse_values("10:800:12", ISOLATOR_STIFFNESS)                 # log-spaced, N/µm -> N/m
    assert np.allclose(k, np.geomspace(10, 800, 12) * 1e6) and k[0] == pytest.approx(1e7)
    assert parse_values("3:18:16", ISOLATOR_COUNTS).tolist() == list(range(3, 19))
    assert parse_values("18 3,6", ISOLATOR_COUNTS).tolist() == [3, 6, 18]   # sorted, spaces or commas
    mixed = parse_values("3000 rpm, 1000", SPEEDS)                     # a unit where it is written
    assert np.allclose(mixed, [1000 * 2 * np.pi / 60, 3000 * 2 * np.pi / 60])
    assert parse_values("350 N/um", ISOLATOR_STIFFNESS)[0] == pytest.approx(3.5e8)


def test_quantities():
    size = Spec("--mesh-size", "length", "m", 1.0, 0.0, None, lo_open=True)
    assert parse_quantity("25 mm", size) == pytest.approx(0.025) and parse_quantity("0.025", size) == 0.025
    with pytest.raises(ConfigError, match=r"^--mesh-size: 0 m is out of range, allowed \(0, inf\] m$"):
        parse_quantity("0 mm", size)
