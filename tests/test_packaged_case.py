"""The default case is installed with the package: a first run needs no reduction."""
import tomllib
from pathlib import Path

from reduced_case import case_file
from reduced_case.mesh_io import load_npz
from reduced_case.substructure import Layout

ROOT = Path(__file__).resolve().parents[1]


def _default_key() -> str:
    mesh = load_npz(case_file.DEFAULT_MESH)
    return case_file.shells_key(mesh, Layout.from_geometry(case_file.default_geometry()), case_file.DEFAULT_CUTOFF_HZ,
                                case_file.LEVEL1_FACTOR)


def test_installed_shells_match_the_current_key():
    """A change of the key (mesh, layout, cutoff, CODE_VERSION) needs the installed shells written again:
    python -c 'from reduced_case.case_file import package_default_shells; package_default_shells()'."""
    key = _default_key()
    shipped = sorted(case_file.PACKAGE_DATA.glob("shells-*.npz"))
    assert [p.name for p in shipped] == [f"shells-{key[:16]}.npz"], "installed default shells are stale"
    assert shipped[0].stat().st_size < 10e6


def test_package_data_is_installed():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    data = cfg["tool"]["setuptools"]["package-data"]
    assert "data/*.npz" in data["reduced_case"] and "data/*.toml" in data["mbs"]
    assert case_file.DEFAULT_MESH.parent == case_file.PACKAGE_DATA and case_file.DEFAULT_MESH.is_file()


def test_empty_cache_uses_the_installed_shells(tmp_path, monkeypatch):
    monkeypatch.setattr(case_file, "_memo", {})
    monkeypatch.setenv("MARINE_GEARBOX_CACHE", str(tmp_path / "cache"))
    case = case_file.default_shells()
    assert case.content_hash == _default_key()
    assert list((tmp_path / "cache").iterdir()) == []          # nothing reduced, nothing written
