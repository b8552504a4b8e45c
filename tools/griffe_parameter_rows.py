"""A griffe extension for the docs site (mkdocs.yml loads it): one row per parameter.

Two habits of the docstrings would otherwise render badly:

- related parameters documented together (``vmax, amax: ...``): griffe makes that one
  row named ``vmax, amax``, with no type and "required" as default, since no parameter
  has that name;
- the IK calls' shared options: ``ik_batch``, ``ik_path`` and ``ik_solutions`` say
  "Every other keyword argument is as for ``Arm.ik``" and document only their own.

This gives every function's parameter table one row per parameter of its signature,
in the signature's order, each with the signature's type and default: joint entries
are split into one row per name (the same description), and the rows a docstring
refers to ("... is as for ``Arm.ik``") are copied from the function it names (in the
same module, or from the package for ``arm5dof.name``). ``tests/test_api_reference.py`` checks the result.
"""

from __future__ import annotations

import re
from typing import Any

import griffe
from griffe import DocstringParameter, DocstringSectionKind, DocstringSectionParameters

PACKAGE = "arm5dof"
SHARED = re.compile(
    r"[Ee]very\s+(?:other\s+)?(?:keyword\s+)?argument\s+is\s+as\s+for\s+`+([\w.]+)`+"
)
logger = griffe.get_logger(__name__)


class ParameterRows(griffe.Extension):
    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        if pkg.name != PACKAGE:
            return
        done: set[str] = set()
        for func in _functions(pkg, set()):
            _rows(func, done)


def _functions(obj: Any, seen: set[str]) -> Any:
    """Every function defined in ``obj`` (aliases skipped: they share their target)."""
    if obj.path in seen:
        return
    seen.add(obj.path)
    for member in obj.members.values():
        if member.is_alias:
            continue
        if member.is_function:
            yield member
        elif member.is_class or member.is_module:
            yield from _functions(member, seen)


def _rows(func: griffe.Function, done: set[str]) -> list[DocstringParameter]:
    """``func``'s parameter rows, normalised in its parsed docstring (once)."""
    if func.docstring is None:
        return []
    sections = func.docstring.parsed
    table = next((s for s in sections if s.kind is DocstringSectionKind.parameters), None)
    if func.path in done:
        return [] if table is None else table.value
    done.add(func.path)
    signature = {p.name: p for p in func.parameters}
    rows = [(name, row) for row in _value(table) for name in _names(row)]
    shared = SHARED.search(func.docstring.value)
    if shared:
        shared_rows = _shared_rows(func, shared.group(1), done)
        rows += [(r.name, r) for r in shared_rows if r.name in signature]
    rows = [_row(name, row, signature) for name, row in _unique(rows)]
    order = list(signature)
    rows.sort(key=lambda r: order.index(r.name) if r.name in order else len(order))
    if table is None and rows:
        table = DocstringSectionParameters(rows)
        first_text = 1 if sections and sections[0].kind is DocstringSectionKind.text else 0
        sections.insert(first_text, table)
    elif table is not None:
        table.value = rows
    return rows


def _value(table: Any) -> list[DocstringParameter]:
    return [] if table is None else list(table.value)


def _names(row: DocstringParameter) -> list[str]:
    """``"vmax, amax"`` -> ``["vmax", "amax"]``; ``"**kw"`` -> ``["kw"]``."""
    return [n.strip().lstrip("*") for n in row.name.split(",")]


def _row(name: str, row: DocstringParameter, signature: dict[str, Any]) -> DocstringParameter:
    """The row of ``name``: ``row``'s description, the signature's type and default."""
    param = signature.get(name)
    return DocstringParameter(
        name,
        description=row.description,
        annotation=row.annotation if param is None else param.annotation,
        value=None if param is None else param.default,
    )


def _shared_rows(func: griffe.Function, path: str, done: set[str]) -> list[DocstringParameter]:
    """The rows of the function ``path`` names: ``Arm.ik`` in ``func``'s module, or
    ``arm5dof.reachability_map`` from the package."""
    top, _, rest = path.partition(".")
    scope, name = (func.package, rest) if top == PACKAGE else (func.module, path)
    try:
        source = scope.get_member(name)
        source = source.final_target if source.is_alias else source
    except (KeyError, ValueError, griffe.AliasResolutionError):
        source = None
    if source is None or not source.is_function:
        logger.warning("%s: '%s' names no function", func.path, path)
        return []
    return _rows(source, done)


def _unique(rows: list[tuple[str, DocstringParameter]]) -> list[tuple[str, DocstringParameter]]:
    """The first row of every name: a function's own description over a shared one."""
    first: dict[str, DocstringParameter] = {}
    for name, row in rows:
        first.setdefault(name, row)
    return list(first.items())
