"""A griffe extension for the docs site (mkdocs.yml loads it): the compiled ``_core``.

1. The compiled ``arm5dof._core`` keeps its types in the ``_core.pyi`` stub and its
   prose in the extension module (pyo3 doc comments, visible at run time). griffe
   finds ``_core.pyi`` and, in a source tree built in place, ``_core.*.so`` beside it,
   and then may document the inspected ``.so`` with its run-time signatures
   (``**options``), depending on the directory's order. This always loads the stub
   alone, its private aliases (``_F``) written out, so every page shows the stub's
   real types and defaults.
2. It fills in each stubbed object's docstring from the installed module, parsed as
   every other docstring is (the loader's docstring style and options).
3. The docstrings use Sphinx roles (``:func:`spiral```); Markdown shows them as
   code (``spiral``).
"""

from __future__ import annotations

import importlib
import inspect
import re
from pathlib import Path
from typing import Any

import griffe

PACKAGE, CORE = "arm5dof", "_core"
ROLE = re.compile(r":(?:func|meth|class|mod|data|attr|obj|exc):`~?([^`]+)`")
# A private module-level alias of the stub: ``_F = npt.NDArray[np.float64]``.
ALIAS = re.compile(r"^(_\w+) = (.+)$", re.M)


class RuntimeDocstrings(griffe.Extension):
    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if pkg.name != PACKAGE:
            return
        found = pkg.get_member(CORE)
        stub = _stub(pkg, loader)
        pkg.del_member(CORE)  # set_member would merge the stub into the inspected module
        pkg.set_member(CORE, stub)
        _retarget(found, stub)
        runtime = importlib.import_module(f"{PACKAGE}.{CORE}")
        _fill(pkg.get_member(CORE), runtime, loader)
        _strip_roles(pkg, set())


def _stub(pkg: griffe.Module, loader: griffe.GriffeLoader) -> griffe.Module:
    """The ``_core`` module as its stub declares it, private aliases expanded."""
    path = Path(pkg.filepath).parent / f"{CORE}.pyi"  # type: ignore[arg-type]
    code = path.read_text(encoding="utf-8")
    for name, value in ALIAS.findall(code):
        code = re.sub(rf"(?<![\w.]){name}\b(?! =)", value, code)
    return griffe.visit(
        CORE,
        filepath=path,
        code=code,
        parent=pkg,
        extensions=loader.extensions,
        docstring_parser=loader.docstring_parser,
        docstring_options=loader.docstring_options,
        lines_collection=loader.lines_collection,
        modules_collection=loader.modules_collection,
    )


def _retarget(old: Any, new: Any) -> None:
    """Aliases already resolved to members of ``old`` (``from arm5dof._core import
    IKResult``) point to the same members of ``new``."""
    for name, member in old.members.items():
        if member.is_alias or name not in new.members:
            continue
        for alias in list(member.aliases.values()):
            alias.target = new.members[name]
        if member.is_class:
            _retarget(member, new.members[name])


def _fill(obj: Any, runtime: Any, loader: griffe.GriffeLoader) -> None:
    for name, member in obj.members.items():
        if member.is_alias or not hasattr(runtime, name):
            continue
        value = inspect.getattr_static(runtime, name)
        target = getattr(value, "fget", value)  # properties: the getter's doc
        doc = inspect.cleandoc(getattr(target, "__doc__", None) or "")
        if doc and member.docstring is None and not isinstance(value, (int, float, str)):
            member.docstring = griffe.Docstring(
                doc,
                parent=member,
                parser=loader.docstring_parser,
                parser_options=loader.docstring_options,
            )
        if member.is_class:
            _fill(member, getattr(runtime, name), loader)


def _strip_roles(obj: Any, seen: set[str]) -> None:
    if obj.path in seen:
        return
    seen.add(obj.path)
    if obj.docstring is not None:
        obj.docstring.value = ROLE.sub(r"`\1`", obj.docstring.value)
    for member in obj.members.values():
        if not member.is_alias:
            _strip_roles(member, seen)
