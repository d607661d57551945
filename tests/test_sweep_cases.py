"""Sweep cases resolved a config section at a time (issue 24) are the cases of the whole-config path: the same
keys, resolved configs, values and positions, the same first error; counted in closed form."""
import copy

import pytest

from gearbox_base.units import ConfigError
from mbs.model.config import from_dict
from mbs.studies.sweep import generate_cases, loads_spec
from mbs.studies.sweep.cases import MAX_CASES, _points, case_key, count_cases, resolved_config
from mbs.studies.sweep.spec import get_path, set_path

COEFFS = "".join(f"{k} = {v}\n" for k, v in (("kxx", 1e8), ("kxy", 0), ("kyx", 0), ("kyy", 1e8), ("cxx", 1e5),
                                              ("cxy", 0), ("cyx", 0), ("cyy", 1e5)))
SPECS = {
    "sampled, four sections": '''[sweep]
sample = 5
seed = 3
[parameters]
"case.n_isolators" = [3, 6, 9]
"operating.input_torque" = { start = "1 kN*m", stop = "3 kN*m", num = 4 }
"overrides.mass.s1" = ["10 kg", "12 kg"]
"floating.g1.z" = [251, 252]
''',
    "tables, tuples and nested fields": f'''[config.bearing_coefficients.input]
{COEFFS}[parameters]
"bearing_coefficients.input.kxx" = [1e8, 2e8]
"floating.g1.modules" = [[2e-3, 2e-3], [2.5e-3, 2e-3]]
"case.isolator_rows" = [[0.1], [0.2, 0.3]]
"errors.eccentricity_values" = [{{s1 = "3 um"}}, {{r1 = "2 um"}}]
"coupling.carrier_tilt" = [true, false]
"case.n_isolators" = [3, 6]
''',
    "zip across sections with a cases table": '''[sweep]
mode = "zip"
[parameters]
"differential.z_sun" = [41, 44]
"differential.z_ring" = [229, 232]
"errors.pin_errors_tangential" = [{p1 = "2 um"}, {p2 = "3 um"}]
[[cases]]
"operating.input_speed" = "1500 rpm"
[[cases]]
"operating.input_speed" = "2000 rpm"
''',
    "lumped stage": '''[config]
lumped_stage.n_planets = 3
[parameters]
"lumped_stage.k_mesh_sun" = [1e8, 2e8]
"lumped_stage.pin_position_errors" = [[1e-6, 0, 0], [0, 0, 0]]
"solver.n_mesh_periods" = [10, 20]
''',
    "a grid of one section": '''[parameters]
"case.isolator_stiffness" = { start = "10 N/um", stop = "800 N/um", num = 7, scale = "log" }
"case.isolator_damping" = { start = "1e4 N*s/m", stop = "1e6 N*s/m", num = 6, scale = "log" }
''',
}
BAD = {
    "spacing across a zip": ('''[sweep]
mode = "zip"
[parameters]
"differential.z_sun" = [41, 43]
"differential.z_ring" = [229, 231]
''', "case 1 (differential.z_sun=43, differential.z_ring=231): differential.n_planets: equal spacing"),
    "error names across sections": ('''[parameters]
"encased.n_planets" = [5, 4]
"errors.pin_errors_tangential" = [{m5 = "2 um"}]
''', "case 1 (encased.n_planets=4, errors.pin_errors_tangential={'m5': '2 um'}): errors.pin_errors_tangential.m5"),
    "a range of one field": ('''[parameters]
"case.isolator_stiffness" = ["3 N/um", "4 N/um", "-1 N/m"]
''', "case 2 (case.isolator_stiffness='-1 N/m'): case.isolator_stiffness: -1 N/m is out of range"),
}


def whole_config_cases(spec):
    """The replaced path: every case's whole config built from the raw tables, resolved and rebuilt."""
    out = []
    for i, (point, pos) in enumerate(_points(spec)):
        table = copy.deepcopy(spec.base)
        for path, v in point.items():
            set_path(table, path, v)
        try:
            cfg = from_dict(table)
        except ConfigError as e:
            where = ", ".join(f"{k}={v!r}" for k, v in point.items())
            raise ConfigError(f"case {i} ({where}): {str(e).splitlines()[0]}") from None
        conf = resolved_config(cfg)
        assert from_dict(conf) == cfg
        out.append((case_key(conf, spec.solver), conf, {p: get_path(conf, p) for p in point}, tuple(pos)))
    return out


@pytest.mark.parametrize("text", SPECS.values(), ids=SPECS)
def test_cases_equal_the_whole_config_path(text):
    spec = loads_spec(text)
    cases = generate_cases(spec)
    assert [(c.key, c.config, c.values, c.position) for c in cases] == whole_config_cases(spec)
    assert count_cases(spec) == len(cases)


@pytest.mark.parametrize("text, message", BAD.values(), ids=BAD)
def test_first_bad_case_is_the_same_error(text, message):
    spec = loads_spec(text)
    with pytest.raises(ConfigError) as fast:
        generate_cases(spec)
    with pytest.raises(ConfigError) as whole:
        whole_config_cases(spec)
    assert str(fast.value) == str(whole.value) and str(fast.value).startswith(message)


def test_cases_are_counted_before_they_are_generated(monkeypatch):
    grid = ('[parameters]\n"case.n_isolators" = [3, 6, 9, 12]\n'
            '"operating.input_torque" = { start = "1 kN*m", stop = "3 kN*m", num = 30000 }\n')
    sampled = loads_spec("[sweep]\nsample = 7\nseed = 2\n" + grid)
    assert count_cases(sampled) == len(generate_cases(sampled)) == 7        # drawn without listing the 120000
    big = loads_spec(grid)
    monkeypatch.setattr("mbs.studies.sweep.cases._Resolver", None)      # nothing may be resolved
    for f in (count_cases, generate_cases):
        with pytest.raises(ConfigError, match=r"^sweep: 120000 cases \(4 × 30000\) exceed the limit of 100000"):
            f(big)
    assert MAX_CASES == 100000
