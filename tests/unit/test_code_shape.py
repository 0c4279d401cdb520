"""The shape of the source: no file in src/ above 600 lines, no function above 80 lines.

Lines are physical lines of the file; a function's are those from its ``def`` (decorators
included) to its last line, nested functions and methods counted on their own as well as inside
their parent. Docstrings and comments count: a long function is long to read.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 80

GENERATED_TABLES: frozenset[str] = frozenset()
"""Files (relative to src/) that are generated data tables, exempt from the file limit. None today."""

TEMPORARY_FILES: dict[str, str] = {}
"""TEMPORARY (issue 25, being split by their owners): file -> owner. Remove each entry when its split lands."""

TEMPORARY_FUNCTIONS: dict[str, str] = {}
"""TEMPORARY (issue 25, being split by their owners): ``file:function`` -> owner. Remove when split."""


def _sources() -> list[Path]:
    return sorted(SRC.rglob("*.py"))


def _rel(path: Path) -> str:
    return path.relative_to(SRC).as_posix()


def function_lengths(source: str) -> list[tuple[str, int, int]]:
    """``(qualified name, first line, line count)`` of every function and method in a source text.

    >>> function_lengths("def f():\\n    def g():\\n        pass\\n    return g\\n")
    [('f', 1, 4), ('f.g', 2, 2)]
    """
    out: list[tuple[str, int, int]] = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = f"{prefix}{child.name}"
                first = min([child.lineno, *(d.lineno for d in child.decorator_list)])
                out.append((name, first, int(child.end_lineno or child.lineno) - first + 1))
                visit(child, name + ".")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return out


def test_the_checker_measures_functions_methods_and_decorators() -> None:
    src = "class A:\n    @staticmethod\n    def m():\n" + "        x = 1\n" * 5 + "def f():\n    return 1\n"
    assert function_lengths(src) == [("A.m", 2, 7), ("f", 9, 2)]


def test_no_source_file_above_600_lines() -> None:
    long = {}
    for path in _sources():
        rel = _rel(path)
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > MAX_FILE_LINES and rel not in GENERATED_TABLES and rel not in TEMPORARY_FILES:
            long[rel] = n
    assert not long, f"files above {MAX_FILE_LINES} lines: {long}"


def test_no_function_above_80_lines() -> None:
    long = {}
    for path in _sources():
        rel = _rel(path)
        for name, line, n in function_lengths(path.read_text(encoding="utf-8")):
            if n > MAX_FUNCTION_LINES and f"{rel}:{name}" not in TEMPORARY_FUNCTIONS:
                long[f"{rel}:{line} {name}"] = n
    assert not long, f"functions above {MAX_FUNCTION_LINES} lines: {long}"


@pytest.mark.parametrize("table", ["files", "functions"])
def test_temporary_allow_list_entries_are_still_needed(table: str) -> None:
    """An entry whose file or function is now short enough (or gone) must be removed from the list."""
    if table == "files":
        stale = [f for f in TEMPORARY_FILES
                 if not (SRC / f).is_file() or len((SRC / f).read_text(encoding="utf-8").splitlines()) <= MAX_FILE_LINES]
    else:
        stale = []
        for key in TEMPORARY_FUNCTIONS:
            rel, _, name = key.partition(":")
            p = SRC / rel
            lengths = {q: n for q, _, n in function_lengths(p.read_text(encoding="utf-8"))} if p.is_file() else {}
            if lengths.get(name, 0) <= MAX_FUNCTION_LINES:
                stale.append(key)
    assert not stale, f"remove these from the temporary allow-list: {stale}"
