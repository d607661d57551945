"""The layers: ``reduced_case`` (mesh -> FE -> superelement) and ``gearbox_base`` import nothing of
``mbs``; one console entry point."""
import pkgutil
import subprocess
import sys
import tomllib
from pathlib import Path

import reduced_case

ROOT = Path(__file__).resolve().parents[1]


def _modules(package) -> list[str]:
    return [package.__name__] + [m.name for m in pkgutil.walk_packages(package.__path__, package.__name__ + ".")]


def test_reduced_case_imports_without_mbs():
    """Every module of reduced_case and gearbox_base, imported in a fresh interpreter, leaves mbs unimported."""
    import gearbox_base

    mods = _modules(reduced_case) + _modules(gearbox_base)
    code = ("import importlib, sys\n"
            f"for m in {mods!r}:\n    importlib.import_module(m)\n"
            "print(sorted(m for m in sys.modules if m == 'mbs' or m.startswith('mbs.')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", r.stdout


def test_one_console_entry_point():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["scripts"] == {"gearbox": "mbs.cli:app"}
    assert not list((ROOT / "reduced_case").glob("__main__.py")) and not (ROOT / "reduced_case" / "cli.py").exists()
