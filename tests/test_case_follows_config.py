"""The case follows the config: its pin bores, masters and dimensions come from the train's rules
(mbs.model.case_rules), and the reduced-case layer's default gearbox is what the default config gives."""
import pytest

from mbs import api
from mbs.model.case_rules import case_gears, case_geometry_for
from mbs.model.config import loads
from reduced_case.geometry import GEARS, CaseGeometry
from gearbox_base.units import ConfigError


def test_reduced_case_defaults_are_the_default_configs_rules():
    """reduced_case knows no gears: its GEARS constant must be what the default config derives."""
    assert case_gears(api.load_config()) == GEARS
    assert case_geometry_for(api.load_config()) == CaseGeometry.from_gears()


def test_pin_bores_follow_the_encased_planet_count():
    g = case_geometry_for(loads("[encased]\nn_planets = 6\n"))
    assert g.n_pins == 6 and [m for m in g.masters() if m.startswith("m")] == [f"m{j}" for j in range(1, 7)]
    assert api.case_masters(loads("[encased]\nn_planets = 6\n")) == ("in", "out", "m1", "m2", "m3", "m4", "m5", "m6")


def test_other_gears_give_other_bores():
    """A bigger module moves the pin circle and the bores with it (to 0.1 mm)."""
    g0, g1 = case_gears(api.load_config()), case_gears(loads("[encased]\nmodule = \"3 mm\"\n"))
    assert g1["pin_radius"] == pytest.approx(g0["pin_radius"] * 3 / 2.5, abs=1e-4)
    assert g1["r2_pitch_diameter"] > g0["r2_pitch_diameter"]


def test_a_case_file_with_other_bores_is_one_line(tmp_path):
    """A reduced case file whose pin bores do not match the config is refused, naming both counts."""
    case = api.load_case(api.load_config())
    path = case.save(tmp_path / "case5.npz")
    cfg = loads(f'[encased]\nn_planets = 6\n[case]\nfile = "{path}"\n')
    with pytest.raises(ConfigError, match=r"case5.npz has 5 pin bores \(m1, m2, m3, m4, m5\); the config's encased "
                                          r"stage has 6 planets"):
        api.load_case(cfg)


@pytest.mark.parametrize("toml, message", [
    ("[encased]\nn_planets = 7\n", "encased.n_planets: equal spacing needs (z_sun + z_ring) divisible by n_planets; "
                                    "(91+209)/7 is not an integer"),
    ("[encased]\nn_planets = 12\n", "encased.n_planets: 12 planets of tip diameter"),
    ("[encased]\nz_ring = 210\n", "encased.z_ring: coaxiality needs z_ring = z_sun + 2·z_planet = 209, got 210"),
])
def test_a_planet_count_the_geometry_forbids_is_one_line(toml, message):
    with pytest.raises(ConfigError) as e:
        loads(toml)
    assert message in str(e.value) and "\n" not in str(e.value)
