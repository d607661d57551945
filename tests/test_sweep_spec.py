"""Sweep description and case generation (issue 6): expansion, units, validation errors."""
from pathlib import Path

import pytest

from mbs.studies.sweep import generate_cases, load_spec, loads_spec
from gearbox_base.units import ConfigError

ROOT = Path(__file__).resolve().parents[1]
FAST = """
[config]
case.model = "rigid"
bearings.theory = "short"
solver.n_mesh_periods = 10
"""


def spec(text: str, base_dir="."):
    return loads_spec(FAST + text, base_dir=base_dir)


def test_full_factorial_expansion_with_units():
    s = spec("""
[parameters]
"operating.input_torque" = { start = "1 kN*m", stop = "3 kN*m", num = 3 }
"case.isolator_stiffness" = ["10 N/um", 2e7]
""")
    cases = generate_cases(s)
    assert len(cases) == 6
    got = [(c.values["operating.input_torque"], c.values["case.isolator_stiffness"]) for c in cases]
    assert got == [(1000.0, 1e7), (1000.0, 2e7), (2000.0, 1e7), (2000.0, 2e7), (3000.0, 1e7), (3000.0, 2e7)]
    assert [c.position for c in cases] == [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1)]
    assert len({c.key for c in cases}) == 6
    # the resolved config is all SI and carries the swept value
    assert cases[1].config["case"]["isolator_stiffness"] == 2e7
    assert cases[1].config["operating"]["input_torque"] == 1000.0


def test_zipped_expansion_and_case_table():
    s = spec("""
[sweep]
mode = "zip"
[parameters]
"operating.input_torque" = [1000, 2000, 3000]
"operating.input_speed" = ["1000 rpm", "2000 rpm", "3000 rpm"]
""")
    cases = generate_cases(s)
    assert len(cases) == 3
    assert [c.values["operating.input_torque"] for c in cases] == [1000, 2000, 3000]
    assert cases[2].values["operating.input_speed"] == pytest.approx(3000 * 2 * 3.141592653589793 / 60, rel=1e-12)
    assert [c.position for c in cases] == [(0,), (1,), (2,)]
    t = generate_cases(spec("""
[parameters]
"case.n_isolators" = [6, 12]
[[cases]]
"operating.input_torque" = "1 kN*m"
"operating.input_speed" = "1500 rpm"
[[cases]]
"operating.input_torque" = "2 kN*m"
"operating.input_speed" = "3000 rpm"
"""))
    assert len(t) == 4 and t[3].values == {"case.n_isolators": 12, "operating.input_torque": 2000.0,
                                           "operating.input_speed": pytest.approx(314.159265358979)}


def test_log_range_integer_step_and_same_physical_case_same_key():
    s = spec("""
[parameters]
"case.isolator_stiffness" = { start = "10 N/um", stop = "800 N/um", num = 12, scale = "log" }
""")
    v = [c.values["case.isolator_stiffness"] for c in generate_cases(s)]
    assert v[0] == 1e7 and v[-1] == 8e8 and len(v) == 12
    ratios = [b / a for a, b in zip(v, v[1:])]
    assert max(ratios) == pytest.approx(min(ratios), rel=1e-9)
    n = generate_cases(spec('[parameters]\n"case.n_isolators" = { start = 3, stop = 18, step = 3 }\n'))
    assert [c.values["case.n_isolators"] for c in n] == [3, 6, 9, 12, 15, 18]
    assert all(isinstance(c.values["case.n_isolators"], int) for c in n)
    # "7.3e6 N/m" and "7.3 N/um" are the same case: content-addressed keys
    a = generate_cases(spec('[parameters]\n"case.isolator_stiffness" = ["7.3e6 N/m"]\n'))[0]
    b = generate_cases(spec('[parameters]\n"case.isolator_stiffness" = ["7.3 N/um"]\n'))[0]
    assert a.key == b.key


def test_random_sampling_is_seeded():
    text = """
[sweep]
sample = 4
seed = 7
[parameters]
"operating.input_torque" = { start = 1000, stop = 3000, num = 5 }
"errors.pin_position_error" = { distribution = "uniform", low = "0 um", high = "10 um", num = 3 }
"""
    a, b = generate_cases(spec(text)), generate_cases(spec(text))
    assert [c.key for c in a] == [c.key for c in b] and len(a) == 4
    assert all(0 <= c.values["errors.pin_position_error"] <= 1e-5 for c in a)
    assert [c.position for c in a] == [(0,), (1,), (2,), (3,)]
    other = generate_cases(spec(text.replace("seed = 7", "seed = 8")))
    assert [c.key for c in other] != [c.key for c in a]


def test_base_file_and_inline_overrides(tmp_path):
    (tmp_path / "gb.toml").write_text('[operating]\ninput_torque = "2 kN*m"\n[case]\nmodel = "rigid"\n')
    (tmp_path / "s.toml").write_text('[sweep]\nbase = "gb.toml"\n[config.bearings]\ntheory = "short"\n'
                                     '[parameters]\n"case.n_isolators" = [3, 18]\n')
    cases = generate_cases(load_spec(tmp_path / "s.toml"))
    assert cases[0].config["operating"]["input_torque"] == 2000.0
    assert cases[0].config["bearings"]["theory"] == "short"
    assert cases[0].config["case"]["model"] == "rigid"


def test_paper_sweep_files():
    count = generate_cases(load_spec(ROOT / "sweeps" / "paper_isolator_count.toml"))
    assert [c.values["case.n_isolators"] for c in count] == list(range(3, 19))
    assert all(c.config["case"]["isolator_stiffness"] == 7.3e6 and c.config["case"]["model"] == "reduced" for c in count)
    stiff = generate_cases(load_spec(ROOT / "sweeps" / "paper_isolator_stiffness.toml"))
    v = [c.values["case.isolator_stiffness"] for c in stiff]
    assert v[0] == 1e7 and v[-1] == 8e8 and all(b > a for a, b in zip(v, v[1:]))
    assert all(c.config["case"]["n_isolators"] == 18 for c in stiff)


BAD = [
    ('"case.n_isolator" = [3]', "parameters.case.n_isolator: not a config field"),
    ('"casing.n_isolators" = [3]', "parameters.casing.n_isolators: not a config field"),
    ('"case" = [3]', "parameters.case: write a dotted config path"),
    ('"floating.g1" = [3]', "parameters.floating.g1: is a table of settings"),
    ('"case.n_isolators" = []', "parameters.case.n_isolators: empty list"),
    ('"case.isolator_stiffness" = { start = "10 N/um", stop = "800 N/um", num = 0 }', "empty range"),
    ('"operating.input_torque" = { start = 3000, stop = 1000, step = 500 }', "empty range"),
    ('"case.isolator_stiffness" = { start = "10 kg", stop = "800 N/um", num = 3 }',
     "parameters.case.isolator_stiffness.start: '10 kg' has the wrong unit"),
    ('"case.isolator_stiffness" = ["10 kg"]', "parameters.case.isolator_stiffness: case.isolator_stiffness: '10 kg' has the wrong unit"),
    ('"case.isolator_stiffness" = { start = 0, stop = 8e8, num = 3, scale = "log" }', "a log range needs start and stop > 0"),
    ('"case.isolator_stiffness" = { start = 1, stop = 2, num = 3, scale = "cubic" }', "scale: 'cubic' is not allowed"),
    ('"case.isolator_stiffness" = { start = 1, stop = 2 }', "give exactly one of num and step"),
    ('"case.isolator_stiffness" = { begin = 1, stop = 2, num = 2 }', "begin: unknown range key"),
    ('"case.n_isolators" = { start = 3, stop = 18, num = 5 }', "the field takes integers"),
    ('"case.n_isolators" = [2, 3]', "parameters.case.n_isolators: case.n_isolators: 2 is out of range"),
    ('"case.n_isolators" = [3, 19]', "case 1 (case.n_isolators=19): case.n_isolators: 19 is out of range"),
    ('"case.n_isolators" = [3, 3]', "case 1: same resolved config as case 0"),
    ('"case.isolator_stiffness" = 5', "expected a list of values, a range"),
    ('"errors.pin_position_error" = { distribution = "cauchy", num = 3 }', "distribution: 'cauchy' is not allowed"),
]


@pytest.mark.parametrize("line, message", BAD, ids=[m[:40] for _, m in BAD])
def test_bad_parameter_is_one_line_error(line, message):
    with pytest.raises(ConfigError) as e:
        generate_cases(spec("[parameters]\n" + line + "\n"))
    text = str(e.value)
    assert message in text and "\n" not in text


@pytest.mark.parametrize("text, message", [
    ('[sweep]\nsolver = "euler"\n[parameters]\n"case.n_isolators" = [3]\n', "sweep.solver: 'euler' is not available"),
    ('[sweep]\nmode = "grid"\n[parameters]\n"case.n_isolators" = [3]\n', "sweep.mode: 'grid' is not allowed"),
    ('[sweep]\nworkers = 2\n[parameters]\n"case.n_isolators" = [3]\n', "sweep.workers: unknown setting"),
    ('[sweep]\nmode = "zip"\n[parameters]\n"case.n_isolators" = [3, 4]\n"operating.input_torque" = [1, 2, 3]\n',
     "zip needs factors of equal length"),
    ('[sweep]\nsample = 5\n[parameters]\n"case.n_isolators" = [3, 4]\n', "sweep.sample: 5 cases asked for"),
    ('[sweep]\nbase = "nowhere.toml"\n[parameters]\n"case.n_isolators" = [3]\n', "sweep.base: file"),
    ('[params]\n"case.n_isolators" = [3]\n', "params: unknown table of a sweep file"),
    ('[sweep]\nsolver = "fourier"\n', "nothing to sweep"),
    ('[parameters]\n"case.n_isolators" = [3]\n[[cases]]\n"case.n_isolators" = 4\n', "already swept in [parameters]"),
])
def test_bad_sweep_file_is_one_line_error(text, message):
    with pytest.raises(ConfigError) as e:
        generate_cases(loads_spec(text))
    assert message in str(e.value) and "\n" not in str(e.value)
