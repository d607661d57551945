"""The default case is installed with the package (a first run needs no reduction) and the cache is
shown and pruned by `gearbox cache list|clear`."""
import os
import time
import tomllib
from pathlib import Path

from typer.testing import CliRunner

from mbs.cli import app
from reduced_case import case_file
from reduced_case.mesh_io import load_npz
from reduced_case.seats import Layout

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


def test_cache_list_and_clear(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    cache.mkdir()
    monkeypatch.setenv("MARINE_GEARBOX_CACHE", str(cache))
    (cache / "shells-0123456789abcdef.npz").write_bytes(b"x" * 2_000_000)
    old = cache / "shells-fedcba9876543210.partial.inner.npz"
    old.write_bytes(b"y" * 1_000_000)
    os.utime(old, (time.time() - 10 * 86400,) * 2)
    r = CliRunner().invoke(app, ["cache", "list"])
    assert r.exit_code == 0, r.output
    assert f"cache: {cache}" in r.output and "2 cached file(s), 3.0 MB" in r.output
    assert "resume point of an interrupted reduction (inner shell)" in r.output
    assert "installed with the package (kept)" in r.output
    r = CliRunner().invoke(app, ["cache", "clear", "--older-than", "5"])
    assert r.exit_code == 0 and "removed 1 file(s), 1.0 MB" in r.output and not old.exists()
    r = CliRunner().invoke(app, ["cache", "clear", "--dry-run"])
    assert "would remove 1 file(s), 2.0 MB" in r.output and (cache / "shells-0123456789abcdef.npz").exists()
    r = CliRunner().invoke(app, ["cache", "clear"])
    assert r.exit_code == 0 and list(cache.iterdir()) == []
    assert list(case_file.PACKAGE_DATA.glob("shells-*.npz"))       # the installed ones stay
