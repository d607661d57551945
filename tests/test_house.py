"""The house rules of the tree, checked statically: no module of a lower room (``LAYERS``, from
``gearbox_base`` up to ``mbs.cli``) imports a higher one, no module import cycle and no package import
cycle, and the size of files and functions (tests/test_import_layers.py imports the lower layers in a
fresh interpreter).

``python tests/test_house.py`` prints the largest files and functions of ``mbs/`` and ``reduced_case/``.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("gearbox_base", "reduced_case", "mbs")
MAX_FILE_LINES = 400
MAX_FUNCTION_LINES = 80


def sources(packages=PACKAGES):
    return sorted(p for pkg in packages for p in (ROOT / pkg).rglob("*.py"))


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> set[str]:
    """Modules of this tree that ``path`` imports (at any depth, relative imports resolved)."""
    mod = module_name(path)
    pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}
    known = {module_name(p) for p in sources()}
    return {m for m in found if m in known and m != mod}


def sizes():
    files, functions = [], []
    for p in sources(("mbs", "reduced_case")):
        text = p.read_text()
        rel = str(p.relative_to(ROOT))
        files.append((len(text.splitlines()), rel))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions.append((node.end_lineno - node.lineno + 1, f"{rel}:{node.name}"))
    return sorted(files, reverse=True), sorted(functions, reverse=True)


# the rooms of the house from the ground up: a module may import its own room and the rooms below it
LAYERS = ("gearbox_base", "reduced_case", "mbs.bearings", "mbs.model", "mbs.solvers", "mbs.post", "mbs.api",
          "mbs.analyses", "mbs.studies", "mbs.cli")
GROUND = {"mbs"}          # the package face (the version): anyone may read it


def layer_of(mod: str) -> int:
    """Index in LAYERS of the longest prefix of ``mod`` (KeyError for a module in no declared room)."""
    best = [i for i, room in enumerate(LAYERS) if mod == room or mod.startswith(room + ".")]
    if not best:
        raise KeyError(mod)
    return max(best, key=lambda i: len(LAYERS[i]))


def package_of(path: Path) -> str:
    mod = module_name(path)
    return mod if path.name == "__init__.py" else mod.rpartition(".")[0]


def test_every_module_stands_in_a_declared_room():
    loose = [module_name(p) for p in sources() if module_name(p) not in GROUND and not _has_layer(module_name(p))]
    assert not loose, f"modules in no room of LAYERS (add the room, in its place): {loose}"


def _has_layer(mod: str) -> bool:
    try:
        layer_of(mod)
    except KeyError:
        return False
    return True


def test_no_module_imports_a_higher_room():
    """gearbox_base < reduced_case < mbs.bearings < mbs.model < mbs.solvers < mbs.post < mbs.api <
    mbs.analyses < mbs.studies < mbs.cli: no import runs up."""
    for p in sources():
        mod = module_name(p)
        if mod in GROUND:
            continue
        up = sorted(m for m in imports_of(p) if m not in GROUND and layer_of(m) > layer_of(mod))
        assert not up, f"{p.relative_to(ROOT)} ({LAYERS[layer_of(mod)]}) imports the higher {up}"


def test_no_package_import_cycle():
    """Packages (folders) as nodes: no package imports, through others, a package that imports it."""
    graph: dict[str, set[str]] = {}
    packages = {module_name(p) for p in sources() if p.name == "__init__.py"}
    for p in sources():
        if p.name == "__init__.py":
            continue                    # a package face offering its own submodules
        here = package_of(p)
        for m in imports_of(p) - GROUND:
            there = m if m in packages else m.rpartition(".")[0]
            if there != here:
                graph.setdefault(here, set()).add(there)
    assert _cycle(graph) is None, "package loop: " + " -> ".join(_cycle(graph))


def test_package_cycle_detection_fails_on_a_loop():
    """The package check sees a loop that no module cycle shows (a -> b.x, b.y -> a)."""
    assert _cycle({"a": {"b"}, "b": {"a"}}) == ["a", "b", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}}) is None


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state and (c := visit(m)):
                return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (c := visit(n)):
            return c
    return None


def test_no_module_import_cycle():
    """No module imports, directly or through others, a module that imports it (package __init__
    re-exports excluded: a package importing its own submodules is how it offers them)."""
    graph = {}
    for p in sources():
        mod = module_name(p)
        if p.name == "__init__.py":
            continue
        graph[mod] = {m for m in imports_of(p) if not (ROOT / m.replace(".", "/") / "__init__.py").exists()}
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_no_library_module_chooses_the_matplotlib_backend():
    """Plots use the caller's backend (a notebook's, a user's); only the gearbox command defaults to a
    non-interactive one, through MPLBACKEND, for the figures it writes."""
    chose = [str(p.relative_to(ROOT)) for p in sources() if "matplotlib.use(" in p.read_text()
             or "switch_backend(" in p.read_text()]
    assert not chose, chose


@pytest.mark.parametrize("what", ["files", "functions"])
def test_small_files_and_functions(what):
    files, functions = sizes()
    rows, limit = (files, MAX_FILE_LINES) if what == "files" else (functions, MAX_FUNCTION_LINES)
    over = [(n, name) for n, name in rows if n > limit]
    assert not over, f"{what} over {limit} lines: {over}"


if __name__ == "__main__":
    f, fn = sizes()
    print("largest files:", *(f"  {n:4d} {name}" for n, name in f[:10]), sep="\n")
    print("largest functions:", *(f"  {n:4d} {name}" for n, name in fn[:10]), sep="\n")
