"""DESIGN.md layering: core/ imports only the standard library, NumPy and SciPy
(plus the dependency-free base modules errors and _validate)."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import lvhinf

PACKAGE = Path(lvhinf.__file__).resolve().parent
ALLOWED_THIRD_PARTY = {"numpy", "scipy"}
ALLOWED_LVHINF = ("lvhinf.core", "lvhinf.errors", "lvhinf._validate")


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module


def test_core_imports_only_numerics():
    offenders = []
    files = sorted((PACKAGE / "core").glob("*.py"))
    assert files, "no core modules found"
    for path in files:
        for line, module in _imports(path):
            top = module.split(".")[0]
            if top == "lvhinf":
                ok = module.startswith(ALLOWED_LVHINF)
            else:
                ok = top in ALLOWED_THIRD_PARTY or top in sys.stdlib_module_names
            if not ok:
                offenders.append(f"core/{path.name}:{line} imports {module}")
    assert not offenders, "\n".join(offenders)


def test_base_modules_import_nothing_from_higher_layers():
    for name in ("errors.py", "_validate.py"):
        for line, module in _imports(PACKAGE / name):
            if module.startswith("lvhinf"):
                assert module in ("lvhinf.errors",), f"{name}:{line} imports {module}"


def test_a_planted_violation_is_detected(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import matplotlib.pyplot as plt\nfrom lvhinf.cli import main\n")
    found = [m for _, m in _imports(bad)]
    assert found == ["matplotlib.pyplot", "lvhinf.cli"]
