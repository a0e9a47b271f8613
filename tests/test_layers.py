"""DESIGN.md layering, checked on the source (ast, module-level and
function-level imports alike):

* every subpackage imports only its own layer and the layers below, in the
  order errors/_validate < core < vehicle < control < sim < analysis <
  studies < report < cli (the top-level ``lvhinf/__init__.py`` and
  ``__main__.py`` may import anything);
* core/ imports, besides, only the standard library, NumPy and SciPy.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import lvhinf

PACKAGE = Path(lvhinf.__file__).resolve().parent
ALLOWED_THIRD_PARTY = {"numpy", "scipy"}
ALLOWED_LVHINF = ("lvhinf.core", "lvhinf.errors", "lvhinf._validate")
#: Bottom to top; "base" is the dependency-free top-level modules below.
LAYERS = ("base", "core", "vehicle", "control", "sim", "analysis", "studies", "report", "cli")
#: errors.py and _validate.py (DESIGN.md), _files.py (atomic file writes,
#: added with the kernel rewrite) and _jit.py (the numba settings, said
#: once): each may import only lvhinf.errors
#: (test_base_modules_import_nothing_from_higher_layers holds them to it).
BASE_MODULES = ("errors", "_validate", "_files", "_jit")
#: Top-level modules that may import anything.
TOP_MODULES = ("__init__", "__main__")
#: Names that may be imported from the top-level package by any layer: the
#: version string is metadata, not a layer (lvhinf/__init__.py imports only core eagerly;
#: its workflow names from the higher layers are imported on first access).
TOP_LEVEL_NAMES = {"__version__"}
#: Known violations in modules the layer owners still have to move, as
#: (importing module, imported module) -> why it is tolerated for now. Each
#: entry is a debt: remove it with the fix. (Empty: none known.)
KNOWN_VIOLATIONS: dict[tuple[str, str], str] = {}


def _imports(path: Path):
    """(line, absolute module name) of every lvhinf-or-other import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module


def _module_name(root: Path, path: Path) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join([root.name, *parts])


def _resolved_imports(root: Path, path: Path):
    """(line, imported lvhinf module) for every import of ``path``, relative ones
    resolved and ``from pkg import sub`` read as ``pkg.sub`` when sub is a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    own = _module_name(root, path)
    package = own if path.name == "__init__.py" else own.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            for alias in node.names:
                sub = root.parent.joinpath(*module.split("."), alias.name)
                if sub.is_dir() or sub.with_suffix(".py").is_file():
                    yield node.lineno, f"{module}.{alias.name}"
                elif module == root.name:
                    yield node.lineno, f"{module}:{alias.name}"  # an attribute of the top-level package
                else:
                    yield node.lineno, module


def _layer(root: Path, module: str) -> str | None:
    """The layer of an lvhinf module (None: not lvhinf; "top": the top-level modules)."""
    module = module.partition(":")[0]  # "lvhinf:name": an attribute of the top-level package
    parts = module.split(".")
    if parts[0] != root.name:
        return None
    if len(parts) == 1 or parts[1] in TOP_MODULES:
        return "top"
    if parts[1] in BASE_MODULES:
        return "base"
    return parts[1] if parts[1] in LAYERS else f"unknown:{parts[1]}"


def layer_violations(root: Path, known: dict = KNOWN_VIOLATIONS) -> list[str]:
    """Every import of a module of ``root`` (the lvhinf package folder) from a
    higher layer, except the ``known`` pairs."""
    offenders = []
    files = sorted(root.rglob("*.py"))
    assert files, f"no modules under {root}"
    for path in files:
        own_module = _module_name(root, path)
        own = _layer(root, own_module)
        if own == "top":
            continue
        if own.startswith("unknown"):
            offenders.append(f"{own_module}: not in a known layer (add it to LAYERS in tests/test_layers.py)")
            continue
        for line, module in _resolved_imports(root, path):
            layer = _layer(root, module)
            if layer is None:
                continue
            if layer == "top":
                if module.partition(":")[2] in TOP_LEVEL_NAMES:
                    continue
                offenders.append(f"{own_module}:{line} imports the top-level package ({module})")
                continue
            if layer.startswith("unknown") or LAYERS.index(layer) > LAYERS.index(own):
                if (own_module, module) in known:
                    continue
                offenders.append(f"{own_module}:{line} ({own}) imports {module} ({layer})")
    return offenders


def test_every_layer_imports_only_its_own_and_lower_layers():
    offenders = layer_violations(PACKAGE)
    assert not offenders, "imports from a higher layer:\n" + "\n".join(offenders)


def test_known_violations_are_still_real():
    """An allow-list entry whose import has gone must be removed with it."""
    if not KNOWN_VIOLATIONS:
        return
    found = set(layer_violations(PACKAGE, known={}))
    for (importer, imported) in KNOWN_VIOLATIONS:
        assert any(f"{importer}:" in o and f"imports {imported} " in o for o in found), (importer, imported)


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
    for name in (f"{m}.py" for m in BASE_MODULES):
        if not (PACKAGE / name).is_file():
            continue
        for line, module in _imports(PACKAGE / name):
            if module.startswith("lvhinf"):
                assert module in ("lvhinf.errors",), f"{name}:{line} imports {module}"


def test_a_planted_violation_is_detected(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import matplotlib.pyplot as plt\nfrom lvhinf.cli import main\n")
    found = [m for _, m in _imports(bad)]
    assert found == ["matplotlib.pyplot", "lvhinf.cli"]


def _plant(root: Path, files: dict) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_planted_layer_violations_are_detected(tmp_path):
    """A fake lvhinf tree: upward imports at module level, inside a function,
    relative, and through ``from package import module`` are all found; a
    downward import, the top-level package's __version__ and the top-level
    modules themselves pass."""
    root = _plant(tmp_path / "lvhinf", {
        "__init__.py": "from lvhinf.cli import main\n__version__ = '0'\n",
        "errors.py": "",
        "cli/__init__.py": "", "cli/main.py": "",
        "report/__init__.py": "", "report/figs.py": "",
        "studies/__init__.py": "", "studies/common.py": "from lvhinf.analysis import margins\n",
        "analysis/__init__.py": "",
        "analysis/margins.py": ("from lvhinf.errors import InputError\nfrom lvhinf import __version__\n"
                                "def f():\n    from lvhinf.report.figs import g\n"),
        "analysis/relative.py": "from ..studies import common\n",
        "core/__init__.py": "", "core/norms.py": "from lvhinf import report\n",
        "vehicle/__init__.py": "", "vehicle/x.py": "import lvhinf\n",
        "control/__init__.py": "", "control/y.py": "from lvhinf import reference_vehicle\n",
    })
    found = layer_violations(root, known={})
    assert any("lvhinf.analysis.margins:4 (analysis) imports lvhinf.report.figs (report)" in o for o in found), found
    assert any("lvhinf.analysis.relative:1 (analysis) imports lvhinf.studies.common (studies)" in o for o in found)
    assert any("lvhinf.core.norms:1 (core) imports lvhinf.report (report)" in o for o in found)
    assert any("lvhinf.vehicle.x:1 imports the top-level package" in o for o in found)
    assert any("lvhinf.control.y:1 imports the top-level package (lvhinf:reference_vehicle)" in o for o in found)
    assert len(found) == 5, found  # studies -> analysis, errors, __version__ and __init__ -> cli pass
    known = {("lvhinf.core.norms", "lvhinf.report"): "planted"}
    assert len(layer_violations(root, known=known)) == 4


def test_an_edited_law_removes_the_numba_caches_compiled_from_it(tmp_path):
    # numba stamps a cache with its function's own file only; the kernel
    # caches the machine code of the laws it calls. An edit of any compiled
    # module must therefore remove the caches (a stale law would fly).
    from lvhinf import _jit

    root = tmp_path / "lvhinf"
    (root / "sim" / "__pycache__").mkdir(parents=True)
    (root / "_jit.py").write_text("# decorators\n")
    law = root / "sim" / "law.py"
    law.write_text("from lvhinf._jit import compiled\n")
    (root / "sim" / "cli.py").write_text("print('no compiled code')\n")
    cache = root / "sim" / "__pycache__" / "kernel.run-1.py311.nbi"
    cache.write_bytes(b"index")
    _jit._refresh_stale_caches(root)  # no stamp yet: made from unknown sources
    assert not cache.exists() and (root / "__pycache__" / _jit._STAMP).is_file()
    cache.write_bytes(b"index")
    _jit._refresh_stale_caches(root)
    (root / "sim" / "cli.py").write_text("print('still no compiled code')\n")
    _jit._refresh_stale_caches(root)
    assert cache.exists()  # same sources of compiled code: kept
    law.write_text("from lvhinf._jit import compiled\n# edited\n")
    _jit._refresh_stale_caches(root)
    assert not cache.exists()
