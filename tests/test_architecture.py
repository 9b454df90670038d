"""The house rules of the source tree, read from the code itself (docs/ARCHITECTURE.md):
no import cycles, no module taking another's private names, core never imports Blender, no
module over 450 lines, and no two test files of one name."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Folders of the source tree: the package `lampcap` (root), and tools/ (scripts on sys.path).
PACKAGE_DIRS = ("core", "lampcap_addon")
MAX_LINES = 450


def _sources() -> dict[str, Path]:
    """Module name -> file, for the package's modules (lampcap.*) and the tools' (tools.*)."""
    modules = {"lampcap": ROOT / "__init__.py"}
    for folder in PACKAGE_DIRS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(("lampcap",) + parts)] = path
    for path in sorted((ROOT / "tools").glob("*.py")):
        modules[f"tools.{path.stem}"] = path
    return modules


MODULES = _sources()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _imports(name: str) -> list[tuple[str, list[str], int]]:
    """(imported module, names taken from it, line) for every import of `name`'s file that
    lands in the tree, function-level imports included."""
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    package = name if _is_package(name) else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _in_tree(alias.name, name)
                if target:
                    found.append((target, [], node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = _in_tree(node.module or "", name)
                if not source:
                    continue
            for alias in node.names:
                submodule = f"{source}.{alias.name}"
                if submodule in MODULES:  # `from package import module`
                    found.append((submodule, [], node.lineno))
                elif source in MODULES:
                    found.append((source, [alias.name], node.lineno))
    return found


def _in_tree(module: str, importer: str) -> str | None:
    """The tree's module that an absolute import names, if any."""
    if module in MODULES:
        return module
    if importer.startswith("tools.") and f"tools.{module}" in MODULES:
        return f"tools.{module}"
    return None


GRAPH = {name: _imports(name) for name in MODULES}


def _cycles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), or a module importing
    itself."""
    index, low, stack, on_stack, result = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w, _, _ in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or any(w == v for w, _, _ in GRAPH[v]):
                result.append(sorted(component))

    for v in MODULES:
        if v not in index:
            visit(v)
    return result


def _is_parent_package(importer: str, imported: str) -> bool:
    """A package's own __init__ importing its submodules (and a submodule reaching its package
    for a name) is not a cycle of modules in the sense of two files needing each other."""
    return imported.startswith(importer + ".") and _is_package(importer)


def test_the_tree_is_read():
    """The graph holds the modules and arrows it should (a guard for the tests below)."""
    assert "lampcap.core.pipeline" in MODULES and "lampcap.lampcap_addon.batch" in MODULES
    assert len(MODULES) > 40
    assert sum(len(edges) for edges in GRAPH.values()) > 100


def test_no_import_cycles():
    cycles = [c for c in _cycles()
              if not (len(c) == 2 and (_is_parent_package(c[0], c[1])
                                       or _is_parent_package(c[1], c[0])))]
    assert cycles == []


def test_a_cycle_is_found_where_there_is_one(monkeypatch):
    """The cycle finder itself: two modules importing each other form one cycle."""
    monkeypatch.setitem(GRAPH, "lampcap.core.lamps",
                        GRAPH["lampcap.core.lamps"] + [("lampcap.core.pipeline", [], 1)])
    assert any("lampcap.core.lamps" in c and "lampcap.core.pipeline" in c for c in _cycles())


def test_no_module_takes_another_modules_private_names():
    taken = [f"{MODULES[name].relative_to(ROOT)}:{line} takes {n} from {source}"
             for name, edges in GRAPH.items() for source, names, line in edges
             for n in names if n.startswith("_") and not n.startswith("__")]
    assert taken == []


def _private_attributes(name: str) -> list[str]:
    """`module._name` reads in `name`'s file, where `module` is a module of the tree bound by an
    import (`from . import detect as d` ... `d._hsv`)."""
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    modules = {source for source, names, _ in GRAPH[name] if not names}
    bound = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                if any(m == alias.name or m.endswith("." + alias.name) for m in modules):
                    bound.add(alias.asname or alias.name.split(".")[0])
    return [f"{MODULES[name].relative_to(ROOT)}:{node.lineno} reads {node.value.id}.{node.attr}"
            for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
            and node.value.id in bound and node.attr.startswith("_")
            and not node.attr.startswith("__")]


def test_no_module_reads_another_modules_private_names():
    assert [found for name in MODULES for found in _private_attributes(name)] == []


def test_core_never_imports_blender():
    blender = {"bpy", "bmesh", "mathutils", "bpy_extras", "addon_utils"}
    found = []
    for name, path in MODULES.items():
        if not name.startswith("lampcap.core"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            modules = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                       [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level
                       else [])
            found += [f"{name}: {m}" for m in modules if m.split(".")[0] in blender]
    assert found == []


@pytest.mark.parametrize("folder", ["core", "lampcap_addon", "tools", "tests"])
def test_no_module_over_the_line_limit(folder):
    long = {str(p.relative_to(ROOT)): n for p in sorted((ROOT / folder).rglob("*.py"))
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert long == {}


def test_test_modules_have_names_of_their_own():
    """tests/ has no packages, so pytest imports each test file by its name alone: two files of
    one name in different folders stop the whole run at collection."""
    seen: dict[str, list[str]] = {}
    for path in sorted((ROOT / "tests").rglob("test_*.py")):
        seen.setdefault(path.name, []).append(str(path.relative_to(ROOT)))
    assert {name: paths for name, paths in seen.items() if len(paths) > 1} == {}
