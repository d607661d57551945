"""One route from config to case: every command builds its case through `mbs.api.load_case`, so every
`[case]` field acts everywhere.  Statically: no module of mbs but the api builds a case; dynamically:
each command, run on a non-default case (bottom seats, 6 isolators), asks load_case for exactly that case."""
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mbs import api
from mbs.cli import app

ROOT = Path(__file__).resolve().parents[1]
BUILDERS = re.compile(r"\b(with_isolators|geometry_shells|default_case|default_shells|shells_for_mesh|"
                      r"load_superelement|CaseSuperelement\.load)\(")


def test_no_module_but_the_api_builds_a_case():
    found = [f"{p.relative_to(ROOT)}: {m.group(1)}" for p in sorted((ROOT / "mbs").rglob("*.py"))
             if p.name != "api.py" for m in BUILDERS.finditer(p.read_text())]
    assert not found, found


CASE = '[case]\nseat_layout = "bottom"\nn_isolators = 6\n'
BASE = CASE + '[solver]\nn_mesh_periods = 20\n[bearings]\ntheory = "short"\n'
FLAT = ('case.seat_layout = "bottom"\ncase.n_isolators = 6\nsolver.n_mesh_periods = 20\n'
        'bearings.theory = "short"\n')
SWEEP = "[config]\n" + FLAT + '[parameters]\n"case.isolator_stiffness" = ["10 N/um", "20 N/um"]\n'
OPTIMIZE = ("[optimize]\npopulation = 2\ngenerations = 1\nseed = 2\nreport = 1\n[config]\n" + FLAT
            + '[variables]\n"case.isolator_stiffness" = { low = "10 N/um", high = "800 N/um" }\n'
            + "[objectives]\nfoundation = true\n[constraints]\nlsc = { encased = 1.5 }\n")
MONTECARLO = ("[montecarlo]\nsamples = 10\nseed = 1\nchunk = 10\n[config]\n" + FLAT
              + '[errors.eccentricity]\ngears = ["s1"]\namplitude = { distribution = "uniform", low = "0 um", '
                'high = "1 tol" }\n')
COMMANDS = {
    "run": (BASE, ["run", "{cfg}", "--no-figures"]),
    "modes": (BASE, ["modes", "{cfg}", "--no-stability"]),
    "check": (BASE, ["check", "{cfg}"]),
    "isolator-map": (BASE, ["isolator-map", "{cfg}", "--stiffness", "10,20", "--counts", "6,9"]),
    "campbell": (BASE, ["campbell", "{cfg}", "--speeds", "2900:3100:2", "--modes", "10"]),
    "sweep": (SWEEP, ["sweep", "{cfg}", "--serial", "--no-figures"]),
    "optimize": (OPTIMIZE, ["optimize", "{cfg}", "--serial"]),
    "montecarlo": (MONTECARLO, ["montecarlo", "{cfg}", "--serial", "--no-figures"]),
}


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_asks_load_case_for_its_case(command, tmp_path, monkeypatch):
    pytest.importorskip("pymoo")
    seen, real = [], api.load_case

    def spy(cfg):
        seen.append((cfg.case.seat_layout, cfg.case.n_isolators))
        return real(cfg)

    monkeypatch.setattr(api, "load_case", spy)
    text, args = COMMANDS[command]
    (tmp_path / "in.toml").write_text(text)
    argv = [a.replace("{cfg}", str(tmp_path / "in.toml")) for a in args] + ["--out", str(tmp_path / "out")]
    r = CliRunner().invoke(app, argv)
    assert r.exit_code in (0, 1), r.output           # check and optimize may judge; they must run
    assert seen, f"{command} built its case without mbs.api.load_case"
    assert all(layout == "bottom" for layout, _ in seen), seen
    expected = {6, 9} if command == "isolator-map" else {6}
    assert {n for _, n in seen} <= expected and 6 in {n for _, n in seen}, seen
