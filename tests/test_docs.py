"""The worked examples in docs/*.md run as doctests.

Every fenced code block of a ``docs/*.md`` file that has ``>>>`` lines is an
example; the blocks of one file run in order in one namespace, as in a
notebook, with ELLIPSIS and NORMALIZE_WHITESPACE. A file without ``>>>``
lines (a generated table, say) is not collected.
"""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
#: A fenced block: ```lang ... ``` (the fence lines themselves are not part of it).
FENCE = re.compile(r"^```[^\n]*\n(.*?)^```[ \t]*$", re.DOTALL | re.MULTILINE)


def doc_files() -> list[Path]:
    return sorted(p for p in DOCS.glob("*.md") if ">>>" in p.read_text(encoding="utf-8"))


def example_blocks(text: str) -> list[tuple[int, str]]:
    """(line number of the block's first line, 0-based; the block's text) of
    every fenced block with a ``>>>`` line."""
    out = []
    for m in FENCE.finditer(text):
        body = m.group(1)
        if ">>>" in body:
            out.append((text.count("\n", 0, m.start(1)), body))
    return out


def run_doc(path: Path) -> doctest.TestResults:
    text = path.read_text(encoding="utf-8")
    parser = doctest.DocTestParser()
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    globs: dict = {"__name__": f"docs.{path.stem}"}
    for lineno, body in example_blocks(text):
        test = parser.get_doctest(body, globs, path.name, str(path), lineno)
        runner.run(test, clear_globs=False)
        globs = test.globs  # a DocTest copies its globals: hand the names on to the next block
    return runner.summarize(verbose=False)


def test_example_blocks_are_found_outside_the_text():
    text = "intro\n```python\n>>> 1 + 1\n2\n```\nprose >>> not code\n```\nplain\n```\n"
    assert example_blocks(text) == [(2, ">>> 1 + 1\n2\n")]


def test_there_is_a_worked_example():
    assert "notebook_workflow.md" in [p.name for p in doc_files()]


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: p.name)
def test_doc_examples_print_what_the_page_says(path, capsys):
    blocks = example_blocks(path.read_text(encoding="utf-8"))
    assert blocks, f"{path.name} has '>>>' lines outside fenced code blocks"
    results = run_doc(path)
    report = capsys.readouterr().out
    assert results.attempted > 0
    assert results.failed == 0, f"{results.failed} of {results.attempted} examples of {path.name} fail:\n{report}"
