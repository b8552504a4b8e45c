"""Every ```python block of README.md and docs/**/*.md runs as written.

The blocks of one file run in order in one namespace (a page builds on its earlier
blocks), in a temporary directory, with matplotlib on Agg. Skipped when the
documents are not beside the tests (e.g. tests unpacked from the sdist alone).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])
BLOCK = re.compile(r"^```python\n(.*?)^```$", re.M | re.S)


def blocks(path: Path) -> list[str]:
    return BLOCK.findall(path.read_text(encoding="utf-8"))


@pytest.mark.parametrize(
    "path", [p for p in DOCS if p.is_file() and blocks(p)], ids=lambda p: str(p.relative_to(ROOT))
)
def test_examples_run(path, tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    had_pyplot = "matplotlib.pyplot" in sys.modules
    namespace: dict = {"__name__": "__docs__"}
    try:
        for k, code in enumerate(blocks(path)):
            exec(compile(code, f"{path.name}, block {k + 1}", "exec"), namespace)
    finally:
        if not had_pyplot and "matplotlib.pyplot" in sys.modules:
            # A page imported pyplot: forget it again, or every later test's figures
            # would be pyplot figures that pile up (arm5dof.plot uses pyplot when loaded).
            sys.modules.pop("matplotlib.pyplot").close("all")


#: The widest code line the site shows without scrolling sideways: its code blocks are
#: about 85 characters wide at a 1280-pixel window, 80 at Material's narrowest layout
#: with the sidebars shown.
CODE_WIDTH = 79


def test_code_blocks_fit_the_page():
    """The site's code blocks are read, not scrolled: no line wider than CODE_WIDTH
    (the benchmark printouts of the performance page excepted)."""
    fence = re.compile(r"^```\w*\n(.*?)^```$", re.M | re.S)
    wide = [
        f"{path.relative_to(ROOT)}: {line}"
        for path in DOCS
        if path.is_file() and path.parent != ROOT and path.name != "performance.md"
        for block in fence.findall(path.read_text(encoding="utf-8"))
        for line in block.splitlines()
        if len(line) > CODE_WIDTH
    ]
    assert not wide, "\n".join(wide)


def test_documents_found():
    if not (ROOT / "README.md").is_file():
        pytest.skip(f"README.md and docs/ are not beside the tests in {ROOT}")
    pages = [p for p in DOCS if p.is_file() and blocks(p)]
    assert ROOT / "README.md" in pages and len(pages) >= 6, pages


def readme_section(name: str) -> list[str]:
    """The lines of the README's fenced block between its ``[start:name]`` and
    ``[end:name]`` markers (the section the docs include and ``.ci/run`` runs)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(
        rf"--8<-- \[start:{name}\] -->\n```bash\n(.*?)^```\n<!-- --8<-- \[end:{name}\]",
        text,
        re.M | re.S,
    )
    assert m, f"README.md has no bash block in its {name!r} section"
    return m.group(1).splitlines()


def test_release_build_documented_and_run_by_ci():
    """The README's release lines build with zig for manylinux2014, with the build
    venv activated first (maturin runs ``python -m ziglang`` with the ``python`` on
    PATH), and make the sdist; ``.ci/run`` runs that section and the test command."""
    if not (ROOT / "README.md").is_file():
        pytest.skip(f"README.md is not beside the tests in {ROOT}")
    lines = readme_section("release")
    build = [k for k, ln in enumerate(lines) if ln.startswith("maturin build")]
    activate = [k for k, ln in enumerate(lines) if ln.startswith(". build/bin/activate")]
    assert build and "--zig" in lines[build[0]] and "manylinux2014" in lines[build[0]], lines
    assert activate and activate[0] < build[0], lines
    assert any(ln.startswith("maturin sdist") for ln in lines), lines
    ci = ROOT / ".ci" / "run"
    if ci.is_file():  # a source checkout (the sdist ships no .ci/)
        text = ci.read_text(encoding="utf-8")
        assert "readme_section release" in text, "CI does not run the README's release lines"
        assert re.search(r"^TEST_CMD='(.*)'$", text, re.M).group(1) == TEST_COMMAND


#: The README's test command (its first code block), which CI runs in the sdist.
TEST_COMMAND = 'pip install ".[test]" && python -m pytest -q tests'


def test_readme_test_command():
    if not (ROOT / "README.md").is_file():
        pytest.skip(f"README.md is not beside the tests in {ROOT}")
    assert TEST_COMMAND in (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
