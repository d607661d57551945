"""Every option is declared once, in its section (mbs.model.sections: unit, range, default, doc), and the
embedded default TOML (mbs/data/default.toml, the file users read and copy) states exactly those defaults:
every declared field is in it, it has no field the sections do not declare, and each value it gives equals
the declaration's default."""
import dataclasses
import tomllib

from mbs.model.config import GearboxConfig, default_toml_text, from_dict
from mbs.model.sections import SECTIONS

TOP = {"title"}                        # not a section: the gearbox's name


def test_default_toml_lists_every_declared_field_and_no_other():
    t = tomllib.loads(default_toml_text())
    assert set(t) - set(SECTIONS) <= TOP | {"overrides", "bearing_coefficients"}, set(t) - set(SECTIONS)
    for name, cls in SECTIONS.items():
        declared = {f.name for f in dataclasses.fields(cls)}
        given = set(t.get(name, {}))
        assert declared == given, (name, sorted(declared - given), sorted(given - declared))


def test_default_toml_values_are_the_declared_defaults():
    from_toml, declared = from_dict(tomllib.loads(default_toml_text())), GearboxConfig()
    for f in dataclasses.fields(GearboxConfig):
        a, b = getattr(from_toml, f.name), getattr(declared, f.name)
        if dataclasses.is_dataclass(a):
            for g in dataclasses.fields(a):
                assert getattr(a, g.name) == getattr(b, g.name), f"{f.name}.{g.name}: TOML {getattr(a, g.name)!r} " \
                                                                  f"vs declared {getattr(b, g.name)!r}"
        else:
            assert a == b, f.name
