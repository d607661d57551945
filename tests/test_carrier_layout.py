"""The carrier's layout from the config: its output shaft (mass, inertia, mass centre) and the journals'
stations, each a derived quantity with a rule, shown by `gearbox info`, overridable and validated."""
import math

import pytest

from mbs.model.config import loads
from gearbox_base.units import ConfigError

from conftest import RIGID, rigid_system


def _rows(system):
    return {r[0]: r[1] for r in system.train.derivations}


def test_output_shaft_is_a_solid_cylinder_from_the_cheek_to_the_output_journal():
    cfg, s = rigid_system()
    d = _rows(s)
    L = d["station.output_journal"] - (d["station.carrier"] + cfg.differential.face_width / 2
                                       + cfg.masses.carrier_plate_ratio * cfg.differential.face_width)
    D = d["geometry.carrier_journal_diameter"]
    assert d["mass.output_shaft"] == pytest.approx(cfg.material.density * math.pi * D ** 2 / 4 * L, rel=1e-12)
    c = s.train.body("c")
    m = d["mass.c"] + d["mass.output_shaft"]
    assert c.mass == pytest.approx(m) and c.station == pytest.approx(d["station.carrier_mass_centre"])
    assert c.station == pytest.approx((d["mass.c"] * d["station.carrier"] + d["mass.output_shaft"]
                                       * d["station.output_shaft"]) / m)
    assert c.inertia == pytest.approx(d["inertia.c"] + d["inertia.output_shaft"])


def test_the_shaft_moves_the_carriers_weight_toward_the_output_journal():
    """Statically determinate: the journals share the carrier's weight by the lever rule about its mass
    centre, which the shaft moves from 0.09 m to 0.23 m (output share 15 % -> 37 %)."""
    with_shaft = rigid_system()[1]
    without = rigid_system('[masses]\noutput_shaft = false\n')[1]
    assert "mass.output_shaft" not in _rows(without) and without.train.body("c").station == pytest.approx(0.09)
    out_with = with_shaft.coupling("output").info["load_N"][1]
    out_without = without.coupling("output").info["load_N"][1]
    assert out_with < 2 * out_without < 0                      # more than twice the load, downwards


def test_journal_stations_are_overridable_and_validated():
    cfg = loads(RIGID + '[overrides]\n"station.output_journal" = "0.5 m"\n')
    from mbs import api
    s = api.build_system(cfg)
    assert _rows(s)["station.output_journal"] == 0.5
    with pytest.raises(ConfigError, match="station.output_journal: .* must lie beyond station.input_journal"):
        api.build_system(loads(RIGID + '[overrides]\n"station.input_journal" = "0.7 m"\n'))
