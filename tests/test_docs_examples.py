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


def test_documents_found():
    if not (ROOT / "README.md").is_file():
        pytest.skip(f"README.md and docs/ are not beside the tests in {ROOT}")
    pages = [p for p in DOCS if p.is_file() and blocks(p)]
    assert ROOT / "README.md" in pages and len(pages) >= 6, pages


def test_release_build_command_documented():
    readme = ROOT / "README.md"
    if not readme.is_file():
        pytest.skip(f"README.md is not beside the tests in {ROOT}")
    cmd = [ln for ln in readme.read_text().splitlines() if ln.startswith("maturin build")]
    assert cmd and "--zig" in cmd[0] and "manylinux2014" in cmd[0], cmd
