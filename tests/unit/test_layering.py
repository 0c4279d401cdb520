"""Import layering: pictures (``semnav.viz``) never import evaluation (``semnav.eval``).

Episode records, metrics and failure modes live in the leaf package ``semnav.outcomes``, which both
``semnav.eval`` and ``semnav.viz`` may import; ``semnav.outcomes`` imports neither.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
PKG = SRC / "semnav"


def _module_name(path: Path) -> str:
    """Dotted module name of a file under ``src`` (``__init__`` names its package)."""
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """Every module a source text imports, anywhere in it (function-local imports too).

    Args:
        source: Python source text.
        module: the dotted name the source has (relative imports are resolved against it).
        is_package: the source is the package's ``__init__``.

    ``from a import b`` yields both ``a`` and ``a.b`` (``b`` may be a submodule).

    Returns:
        (line number, absolute dotted module name) pairs.
    """
    package = module if is_package else module.rpartition(".")[0]
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.extend((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - (node.level - 1)]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            out.append((node.lineno, base))
            out.extend((node.lineno, f"{base}.{alias.name}") for alias in node.names if alias.name != "*")
    return out


def _is_under(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def forbidden_imports(path: Path, forbidden: tuple[str, ...]) -> list[str]:
    """``file:line imports module`` for each import of a module under one of ``forbidden``."""
    found = imported_modules(path.read_text(encoding="utf-8"), _module_name(path), path.name == "__init__.py")
    return sorted({f"{path.relative_to(SRC)}:{line} imports {mod}"
                   for line, mod in found if any(_is_under(mod, p) for p in forbidden)})


def test_checker_sees_absolute_relative_and_local_imports() -> None:
    """The checker itself can fail: it flags each import form that would break the layering."""
    src = (
        "import semnav.eval.metrics\n"
        "from ..eval import failures\n"
        "from .. import eval\n"
        "def f():\n"
        "    from semnav.eval.stats import bootstrap_ci\n"
        "from semnav.outcomes import metrics\n"
        "from . import topdown\n"
        "import semnav.evaluation_extra\n"
    )
    found = imported_modules(src, "semnav.viz.probe")
    lines = sorted({line for line, mod in found if _is_under(mod, "semnav.eval")})
    assert lines == [1, 2, 3, 5], found
    assert (7, "semnav.viz.topdown") in found


@pytest.mark.parametrize("path", sorted((PKG / "viz").glob("*.py")), ids=lambda p: p.name)
def test_viz_never_imports_eval(path: Path) -> None:
    assert forbidden_imports(path, ("semnav.eval",)) == []


@pytest.mark.parametrize("path", sorted((PKG / "outcomes").glob("*.py")), ids=lambda p: p.name)
def test_outcomes_is_a_leaf(path: Path) -> None:
    assert forbidden_imports(path, ("semnav.eval", "semnav.viz")) == []


def test_importing_viz_loads_no_eval_module() -> None:
    """Transitively too: importing every viz module in a fresh interpreter loads no semnav.eval."""
    mods = [_module_name(p) for p in sorted((PKG / "viz").glob("*.py"))]
    code = (
        "import importlib, sys\n"
        f"for m in {mods!r}: importlib.import_module(m)\n"
        "print('\\n'.join(m for m in sys.modules if m == 'semnav.eval' or m.startswith('semnav.eval.')))\n"
    )
    env = {**os.environ, "MPLBACKEND": "Agg"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == []
