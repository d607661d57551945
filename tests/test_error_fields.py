"""Per-member manufacturing errors in the config (issue 20) and the isolator seat layouts.

Each table entry replaces the rule value for its member; an entry equal to the rule gives the
very same train, so the tables and the rules are one model."""
import math

import numpy as np
import pytest

from mbs.model.config import loads
from gearbox_base.frames import e_r, e_t
from mbs.model.train import build_train
from mbs.model.train_rules import iso1328_tolerances
from gearbox_base.units import ConfigError

FAST = '[case]\nmodel = "rigid"\n[bearings]\ntheory = "short"\n'


def train(extra: str = ""):
    return build_train(loads(FAST + extra))


def mesh(tr, name):
    return next(m for m in tr.meshes if m.name == name)


def bearing(tr, name):
    return next(b for b in tr.bearings if b.name == name)


def test_iso_tolerances_are_the_rules_the_train_uses():
    tr = train()
    rows = {k: v for k, v, _, _ in tr.derivations}
    tol = iso1328_tolerances(loads(FAST))
    for g in ("s1", "r1", "s2", "r2"):
        assert tol["eccentricity"][g] == rows[f"eccentricity.{g}"]
    assert tol["eccentricity"]["p2"] == rows["eccentricity.p"] and tol["eccentricity"]["m5"] == rows["eccentricity.m"]
    # the default pin error (6.4 um) is f_pt of grade 5 at the ~414 mm encased pin circle
    assert tol["pin"]["m1"] == pytest.approx(6.41e-6, abs=0.01e-6)
    assert tol["transmission_error"]["sp1"] == tol["transmission_error"]["rp3"] > 0
    # one grade coarser: sqrt(2) larger
    assert iso1328_tolerances(loads(FAST), grade=6)["pin"]["p1"] == pytest.approx(math.sqrt(2) * tol["pin"]["p1"])


def test_entries_equal_to_the_rules_give_the_same_train():
    base = train()
    tol = iso1328_tolerances(loads(FAST))
    same = train(f'[errors]\neccentricity_values = {{ s1 = {tol["eccentricity"]["s1"]!r}, p2 = {tol["eccentricity"]["p2"]!r} }}\n'
                 'pin_errors_tangential = { p1 = "6.4 um", m1 = "6.4 um", m3 = 0.0 }\n')
    for a, b in zip(base.meshes, same.meshes):
        assert a.error_lines == b.error_lines
    for a, b in zip(base.bearings, same.bearings):
        assert np.array_equal(a.offset, b.offset)


def test_phase_turns_the_eccentricity_line():
    phi = 0.7
    a, b = mesh(train(), "sp1"), mesh(train(f"[errors]\neccentricity_phases = {{ s1 = {phi} }}\n"), "sp1")
    # the sun's line is first, at its rotation frequency in the carrier frame; the planet's is unchanged
    assert a.error_lines[0][0] == b.error_lines[0][0]
    assert b.error_lines[0][1] == pytest.approx(a.error_lines[0][1] * np.exp(1j * phi), rel=1e-14)
    assert b.error_lines[1] == a.error_lines[1]


def test_pin_errors_per_planet_tangential_and_radial():
    tr = train('[errors]\npin_errors_tangential = { p1 = "0 um", m4 = "-2 um" }\npin_errors_radial = { p2 = "3 um" }\n')
    psi_d, psi_e = tr.stages["differential"]["psi"], tr.stages["encased"]["psi"]
    assert not np.any(bearing(tr, "planet_diff_1").offset)                 # the planet-1 rule replaced by 0
    assert np.allclose(bearing(tr, "planet_diff_2").offset, 3e-6 * e_r(psi_d[1]), rtol=0, atol=1e-18)
    assert np.allclose(bearing(tr, "planet_enc_4").offset, -2e-6 * e_t(psi_e[3]), rtol=0, atol=1e-18)
    assert np.allclose(bearing(tr, "planet_enc_1").offset, 6.4e-6 * e_t(psi_e[0]), rtol=0, atol=1e-18)  # rule kept


def test_transmission_error_entry_replaces_the_switch():
    tol = iso1328_tolerances(loads(FAST))["transmission_error"]["rm2"]
    ruled = mesh(train("[errors]\ntransmission_error = true\n"), "rm2")
    given = mesh(train(f"[errors]\nte_amplitudes = {{ rm2 = {tol!r} }}\nte_phases = {{ rm2 = 0.5 }}\n"), "rm2")
    f = ruled.frequency
    a = [x for fr, x in ruled.error_lines if fr == f][0]
    b = [x for fr, x in given.error_lines if fr == f][0]
    assert abs(a) == pytest.approx(tol, rel=1e-14) and b == pytest.approx(a * np.exp(0.5j), rel=1e-14)
    assert not [x for fr, x in mesh(train(), "rm2").error_lines if fr == f]   # off by default


@pytest.mark.parametrize("text, message", [
    ('[errors]\neccentricity_values = { p4 = "1 um" }', "errors.eccentricity_values.p4: no gear of that name"),
    ('[errors]\npin_errors_radial = { s1 = "1 um" }', "errors.pin_errors_radial.s1: no planet of that name"),
    ('[errors]\nte_phases = { sp9 = 0 }', "errors.te_phases.sp9: no mesh of that name"),
    ('[errors]\neccentricity_values = { s1 = "-1 um" }', "errors.eccentricity_values.s1: -1e-06 m is out of range"),
    ('[errors]\npin_errors_tangential = { m1 = "2 kg" }', "errors.pin_errors_tangential.m1: '2 kg' has the wrong unit"),
    ('[errors]\nte_amplitudes = "1 um"', "errors.te_amplitudes: expected a table of named values"),
    ('[case]\nseat_layout = "ring"', "case.seat_layout: 'ring' is not allowed, choose one of even, bottom"),
])
def test_bad_error_fields_are_one_line_errors(text, message):
    with pytest.raises(ConfigError) as e:
        loads(text)
    assert str(e.value).startswith(message) and "\n" not in str(e.value)


def test_bottom_seat_layout():
    from reduced_case import default_shells
    from reduced_case.seats import Isolators
    layout = default_shells().layout
    for n in (3, 6, 9, 17):
        ang = np.degrees(layout.seat_angles(layout.isolator_seats(n, "bottom"))) % 360
        dist = np.abs((ang - 270 + 180) % 360 - 180)
        others = sorted(np.abs((np.arange(18) * 20 + 90 - 270 + 180) % 360 - 180))   # the 20° pattern from the top
        assert np.allclose(sorted(dist), others[:n])      # the n seats nearest the bottom
    assert np.array_equal(layout.isolator_seats(18, "bottom"), layout.seat_index(18))
    assert "pattern" not in Isolators.make(6).key()        # even sets keep their content hashes
    assert Isolators.make(6, pattern="bottom").key()["pattern"] == "bottom"


def test_seat_layout_reaches_the_case():
    from mbs import api
    even = api.load_case(loads("[case]\nn_isolators = 6\n"))
    bottom = api.load_case(loads('[case]\nn_isolators = 6\nseat_layout = "bottom"\n'))
    assert np.round(np.degrees(bottom.provenance["seat_angles_rad"])).tolist() == [230, 250, 270, 290, 310, 330]
    assert np.round(np.degrees(even.provenance["seat_angles_rad"])).tolist() == [90, 150, 210, 270, 330, 390]
    assert even.content_hash != bottom.content_hash and not np.allclose(even.K, bottom.K)
