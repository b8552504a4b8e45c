"""docs/performance.md is the one home of the benchmark tables: every benchmark script
owns a block there, and writing it replaces that block only."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"
PAGE = ROOT / "docs" / "performance.md"

if not (BENCH / "_docs.py").is_file() or not PAGE.is_file():
    pytest.skip(
        f"benchmarks/ and docs/ are not beside the tests in {ROOT}", allow_module_level=True
    )


def docs_module():
    spec = importlib.util.spec_from_file_location("bench_docs", BENCH / "_docs.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_script_has_its_block():
    text = PAGE.read_text(encoding="utf-8")
    for script in sorted(BENCH.glob("bench_*.py")):
        source = script.read_text(encoding="utf-8")
        call = source[source.index("_docs.section(") :]
        names = re.findall(r'"(bench_\w+)"', call.split("main()")[0])
        assert names, f"{script.name} does not write its block of docs/performance.md"
        for name in names:
            assert f"<!-- bench:{name} start" in text and f"<!-- bench:{name} end -->" in text


def test_writing_a_block_replaces_it_alone():
    docs = docs_module()
    text = "a\n<!-- bench:x start: by x -->\nold\n<!-- bench:x end -->\n<!-- bench:y start -->\nkeep\n<!-- bench:y end -->\n"
    new = docs.replace_block(text, "x", "| new |")
    assert "old" not in new and "| new |" in new and "keep" in new
    assert new.count("<!-- bench:x start: by x -->") == 1
    with pytest.raises(SystemExit, match="no block 'z'"):
        docs.replace_block(text, "z", "")


def test_the_stamp_names_the_machine():
    assert re.fullmatch(r"\d+ cores, .+, load \d+\.\d\d", docs_module().machine())
