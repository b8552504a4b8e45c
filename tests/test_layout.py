"""Issue 19, item 1: the Python modules form layers — no import circle (lazy imports
inside functions included) and no module imports another's private names."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import arm5dof

PACKAGE = Path(arm5dof.__file__).parent

#: Imports exempt from the layer rule (none: the Rust core imports
#: ``arm5dof._validate`` and ``arm5dof._memory`` itself).
CORE_ALIAS: set[tuple[str, str]] = set()


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_type_checking(node: ast.If) -> bool:
    return isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"


def imports(path: Path) -> list[tuple[str, list[str]]]:
    """``(module, names)`` of every ``arm5dof`` import of a file, at any depth, but
    not those under ``if TYPE_CHECKING:`` (annotations only, never run)."""
    found = []
    skip: set[int] = set()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and is_type_checking(node):
            skip.update(id(n) for n in ast.walk(node))
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] == "arm5dof":
                found.append((node.module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            found += [(a.name, []) for a in node.names if a.name.split(".")[0] == "arm5dof"]
    return found


def graph() -> dict[str, set[str]]:
    modules = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    edges: dict[str, set[str]] = {m: set() for m in modules}
    for mod, path in modules.items():
        for target, names in imports(path):
            # "from arm5dof import _core" imports the module arm5dof._core
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in modules]
            for t in subs or [target]:
                if t in modules and t != mod and (mod, t) not in CORE_ALIAS:
                    edges[mod].add(t)
    return edges


def cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import circle of ``edges``, or None (depth-first search)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for t in sorted(edges[m]):
            if state.get(t) == 1:
                return stack[stack.index(t) :] + [t]
            if t not in state and (found := visit(t)):
                return found
        state[m] = 2
        stack.pop()
        return None

    for m in sorted(edges):
        if m not in state and (found := visit(m)):
            return found
    return None


def test_no_import_circle():
    # A package imports its own modules (arm5dof/__init__ -> arm5dof.arm ...): its
    # modules do not import the package back, except for the lazy arm5dof.plot.
    edges = graph()
    for mod in edges:
        edges[mod].discard("arm5dof") if mod.startswith("arm5dof.") else None
    found = cycle(edges)
    assert found is None, " -> ".join(found or [])


def test_the_circle_check_can_fail():
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b"}, "b": set()}) is None


def test_no_module_imports_anothers_private_names():
    modules = {module_name(p) for p in PACKAGE.rglob("*.py")} | {"arm5dof._core"}
    private = [
        f"{module_name(path)}: from {target} import {name}"
        for path in PACKAGE.rglob("*.py")
        for target, names in imports(path)
        for name in names
        if name.startswith("_") and not name.startswith("__")
        if f"{target}.{name}" not in modules
        if (module_name(path), target) not in CORE_ALIAS
    ]
    assert private == []


def test_import_is_light():
    """``import arm5dof`` loads neither matplotlib, SciPy nor tqdm."""
    code = "import sys, arm5dof; print(sorted({m.split('.')[0] for m in sys.modules}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(eval(out.stdout))
    assert not loaded & {"matplotlib", "scipy", "tqdm", "dask", "sympy", "ruckig"}, loaded
