"""The API reference documents every parameter of every public call it shows.

The objects of ``docs/api/*.md`` (``::: name`` lines) are loaded the way the site
loads them — griffe with the extensions, docstring style and options of
``mkdocs.yml`` — and every function and method among them must document, in its
parameter table, exactly the parameters of its signature (no row for a parameter it
lacks, none missing), each row with the signature's type and default; Args, Returns
and Raises must parse as sections, not stay in the prose; Returns is one row.

Skipped when ``mkdocs.yml`` and ``docs/`` are not beside the tests, or without griffe
(the API reference's parser; the test extra installs it on CPython >= 3.11, the
oldest it supports).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "mkdocs.yml"
SECTION = re.compile(r"^(Args|Arguments|Parameters|Returns|Raises):", re.M)

if not CONFIG.is_file():
    pytest.skip(f"mkdocs.yml and docs/ are not beside the tests in {ROOT}", allow_module_level=True)
griffe = pytest.importorskip(
    "griffe",
    reason="griffe is not installed (the test extra installs griffelib on CPython >= 3.11)",
)
yaml = pytest.importorskip("yaml", reason="PyYAML is not installed (to read mkdocs.yml)")


def python_options() -> dict:
    """The mkdocstrings options of mkdocs.yml's Python handler."""
    config = yaml.safe_load(CONFIG.read_text(encoding="utf-8"))
    (plugin,) = [p["mkdocstrings"] for p in config["plugins"] if isinstance(p, dict)]
    return plugin["handlers"]["python"]["options"]


@pytest.fixture(scope="module")
def package():
    options = python_options()
    extensions = [str(ROOT / e) for e in options["extensions"]]
    loader = griffe.GriffeLoader(
        extensions=griffe.load_extensions(*extensions),
        search_paths=[ROOT / "python", *sys.path],
        docstring_parser=griffe.Parser(options["docstring_style"]),
        docstring_options=options.get("docstring_options", {}),
    )
    pkg = loader.load("arm5dof", try_relative_path=False)
    loader.resolve_aliases(implicit=False, external=None)
    return pkg


def shown_objects() -> list[str]:
    """The identifiers of the ``::: name`` lines of the API pages."""
    names = []
    for page in sorted((ROOT / "docs" / "api").glob("*.md")):
        names += re.findall(r"^::: ([\w.]+)$", page.read_text(encoding="utf-8"), re.M)
    return names


def shown(obj, seen: set[str]):
    """Every object the page of ``obj`` shows: itself and its public members."""
    if obj.path in seen:
        return
    seen.add(obj.path)
    yield obj
    if obj.is_class or obj.is_module:
        members = obj.all_members if obj.is_class else obj.members
        for name, member in members.items():
            if name.startswith("_") or (obj.is_module and not member.is_public):
                continue
            yield from shown(member.final_target if member.is_alias else member, seen)


def functions(obj, seen: set[str]):
    return (f for f in shown(obj, seen) if f.is_function)


def sections(func, kind: str) -> list:
    return [s for s in func.docstring.parsed if s.kind.value == kind] if func.docstring else []


def test_api_pages_found():
    assert len(shown_objects()) >= 20, shown_objects()


@pytest.mark.parametrize("name", shown_objects())
def test_every_parameter_documented_with_type_and_default(package, name):
    problems = []
    for func in functions(package.get_member(name.removeprefix("arm5dof.")), set()):
        signature = {p.name: p for p in func.parameters if p.name not in ("self", "cls")}
        rows = [row for s in sections(func, "parameters") for row in s.value]
        names = [row.name.lstrip("*") for row in rows]
        where = func.path
        if sorted(names) != sorted(signature):
            problems.append(
                f"{where}: documents {sorted(set(names) - set(signature))} the signature "
                f"lacks; lacks {sorted(set(signature) - set(names))}"
                + ("; documents a parameter twice" if len(set(names)) < len(names) else "")
            )
            continue
        for row, name_ in zip(rows, names):
            param = signature[name_]
            if param.annotation is not None and row.annotation is None:
                problems.append(f"{where}: {name_} has no type")
            if param.default is not None and str(row.default) != str(param.default):
                problems.append(f"{where}: {name_} default {row.default} != {param.default}")
        prose = "\n".join(str(s.value) for s in sections(func, "text"))
        if SECTION.search(prose):
            problems.append(f"{where}: a section stayed in the prose: {SECTION.findall(prose)}")
        if sum(len(s.value) for s in sections(func, "returns")) > 1:
            problems.append(f"{where}: Returns split into several rows")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("name", shown_objects())
def test_types_shown_are_public_names(package, name):
    """No private alias of the stub (``_F``) stands for a type on the page."""
    private = re.compile(r"(?<![\w.])_[A-Za-z]\w*(?![\w.])")  # a name, not _core.Arm
    problems = []
    for obj in shown(package.get_member(name.removeprefix("arm5dof.")), set()):
        types = [obj.annotation] if obj.is_attribute else []
        if obj.is_function:
            types += [obj.returns, *(p.annotation for p in obj.parameters)]
        problems += [f"{obj.path}: {t}" for t in types if t is not None and private.search(str(t))]
    assert not problems, "\n".join(problems)
