"""The docstring examples of the package run as tests.

Every module of ``src/lvhinf`` whose source has a ``>>>`` line is imported by
its own dotted name (so nothing is imported twice, as ``--doctest-modules``
under ``--import-mode=importlib`` would for the test helpers) and its
examples run with ELLIPSIS and NORMALIZE_WHITESPACE. Finding no example in
such a module is a failure too: an example the finder does not see never runs.
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

import lvhinf

PACKAGE = Path(lvhinf.__file__).resolve().parent
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def modules_with_examples() -> list[str]:
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "__main__.py" or ">>>" not in path.read_text(encoding="utf-8"):
            continue
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def test_the_known_examples_are_collected():
    names = modules_with_examples()
    for module in ("lvhinf.control.design", "lvhinf.core.hinf", "lvhinf.core.norms"):
        assert module in names


@pytest.mark.parametrize("name", modules_with_examples())
def test_docstring_examples(name, capsys):
    module = importlib.import_module(name)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    for test in doctest.DocTestFinder(exclude_empty=True).find(module, name):
        runner.run(test)
    results = runner.summarize(verbose=False)
    report = capsys.readouterr().out
    assert results.attempted > 0, f"{name} has '>>>' lines but no docstring example the doctest finder sees"
    assert results.failed == 0, f"{results.failed} of {results.attempted} examples of {name} fail:\n{report}"
