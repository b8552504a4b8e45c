"""A griffe extension for the docs site (mkdocs.yml loads it).

1. The compiled ``arm5dof._core`` keeps its prose in the extension module (pyo3 doc
   comments, visible at run time) and its types in the ``_core.pyi`` stub. griffe
   reads the stub; this fills in each stubbed object's docstring from the installed
   module, so the API pages get both.
2. The docstrings use Sphinx roles (``:func:`spiral```); Markdown shows them as
   code (``spiral``).
"""

from __future__ import annotations

import importlib
import inspect
import re
from typing import Any

import griffe

PACKAGE, CORE = "arm5dof", "_core"
ROLE = re.compile(r":(?:func|meth|class|mod|data|attr|obj|exc):`~?([^`]+)`")


class RuntimeDocstrings(griffe.Extension):
    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        if pkg.name != PACKAGE:
            return
        runtime = importlib.import_module(f"{PACKAGE}.{CORE}")
        _fill(pkg.get_member(CORE), runtime)
        _strip_roles(pkg, set())


def _fill(obj: Any, runtime: Any) -> None:
    for name, member in obj.members.items():
        if member.is_alias or not hasattr(runtime, name):
            continue
        value = inspect.getattr_static(runtime, name)
        target = getattr(value, "fget", value)  # properties: the getter's doc
        doc = inspect.cleandoc(getattr(target, "__doc__", None) or "")
        if doc and member.docstring is None and not isinstance(value, (int, float, str)):
            member.docstring = griffe.Docstring(doc, parent=member)
        if member.is_class:
            _fill(member, getattr(runtime, name))


def _strip_roles(obj: Any, seen: set[str]) -> None:
    if obj.path in seen:
        return
    seen.add(obj.path)
    if obj.docstring is not None:
        obj.docstring.value = ROLE.sub(r"`\1`", obj.docstring.value)
    for member in obj.members.values():
        if not member.is_alias:
            _strip_roles(member, seen)
