"""Import layering of semnav: which layer may import which, and no import cycle between packages.

Every top-level module and package of ``semnav`` (a *unit*) belongs to one layer of :data:`LAYERS`. A
layer may import the layers :data:`BELOW` names and, through them, every layer below those (the
transitive closure); units of one layer may not import each other, except in the layers of
:data:`SAME_LAYER_OK`. So, for example:

* two stacks share the core: the agent's (config < mapping < planning < scoring, perception, navigation
  < agents) and the world's (measures < sim < datasets); the agent's stack never imports the world's
  (an agent sees the world through its observations and ``Privileged`` only), and the world's never
  imports an agent;
* ``semnav.vlm`` (the VLM client, its cache, prompts, parsing and redaction) sits on the core alone:
  scorers and verifiers use it, and config redacts endpoints with it;
* ``semnav.pixels`` (the shipped ONNX network of the learned detector and scorer, onnxruntime) sits on the
  core alone: the detector (perception) and the scorer (scoring) share it;
* ``semnav.outcomes`` (records, metrics, failure modes) is a leaf that measures, viz and eval import;
* ``semnav.datasets`` (ProcTHOR, semantic maps, habitat export, house sources) is below both
  ``semnav.envs`` and ``semnav.eval``, which never import each other; ``semnav.viz`` never imports eval;
* ``semnav.ros2`` (the ROS 2 node, the sim as a ROS 2 robot, the bench, bags) sits on eval (its run folders)
  and so on the robot interface and the simulator; rclpy and rosbags are imported nowhere else;
* ``semnav.cli`` is on top.

Every import counts, anywhere in a file (function-local imports and ``if TYPE_CHECKING:`` imports too).
The cycle check reads the same imports less the ``TYPE_CHECKING`` ones, which never run and so cannot
make an import cycle.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import pytest
from tests.waiting import HANG_GUARD_S

SRC = Path(__file__).resolve().parents[2] / "src"
PKG = SRC / "semnav"

LAYERS: dict[str, tuple[str, ...]] = {
    "core": ("semnav", "_compat", "errors", "pose", "camera", "datatypes", "categories", "house_stats", "spaces", "plans",
             "interfaces", "limits", "bounded", "atomic"),
    "geometry": ("geometry",),
    "vlm": ("vlm",),
    "pixels": ("pixels",),
    "outcomes": ("outcomes",),
    "config": ("config", "registry"),
    "mapping": ("mapping",),
    "planning": ("planning",),
    "parts": ("scoring", "perception", "navigation"),
    "agents": ("agents",),
    "robot": ("robot",),
    "measures": ("measures",),
    "sim": ("sim",),
    "datasets": ("datasets",),
    "viz": ("viz",),
    "envs": ("envs",),
    "eval": ("eval",),
    "ros2": ("ros2",),
    "cli": ("cli",),
}
"""Layer -> its units: top-level modules and packages of ``semnav`` (``"semnav"``: the package's own ``__init__``)."""

BELOW: dict[str, tuple[str, ...]] = {
    "core": (),
    "geometry": ("core",),
    "vlm": ("core",),
    "pixels": ("core",),
    "outcomes": ("core",),
    "config": ("vlm",),
    "mapping": ("config", "geometry"),
    "planning": ("mapping",),
    "parts": ("planning", "vlm", "pixels"),
    "agents": ("parts",),
    "robot": ("agents",),
    "measures": ("outcomes",),
    "sim": ("config", "geometry", "measures"),
    "datasets": ("sim",),
    "viz": ("datasets", "mapping"),
    "envs": ("agents", "datasets"),
    "eval": ("robot", "datasets", "viz"),
    "ros2": ("eval",),
    "cli": ("envs", "ros2"),
}
"""Layer -> the layers directly below it: it may import them and everything below them."""

SAME_LAYER_OK = frozenset({"core", "config"})
"""Layers whose units may import each other (the core modules; config and registry)."""

KNOWN_VIOLATIONS: dict[tuple[str, str], str] = {
    # (importing unit, imported unit): who removes it, and how. The rule stands: these edges are the
    # only ones let through, and the test fails once one of them is gone, so that the list shrinks.
}
"""Edges that break the matrix today and have an owner who removes them (empty when the layering holds)."""

KNOWN_CYCLES: dict[frozenset[str], str] = {
    # units on a known runtime cycle: who removes it, and how (the test fails once it is gone).
}
"""Cycles between units that exist today, each with its owner (empty when the graph is acyclic)."""


# ------------------------------------------------------------------------------ the import checker
@dataclass(frozen=True)
class Import:
    """One import in a source file.

    Attributes:
        line: its line number.
        module: the absolute dotted module name imported.
        type_only: inside an ``if TYPE_CHECKING:`` block (never runs).
    """

    line: int
    module: str
    type_only: bool = False


def _module_name(path: Path) -> str:
    """Dotted module name of a file under ``src`` (``__init__`` names its package)."""
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imports_of(source: str, module: str, is_package: bool = False) -> list[Import]:
    """Every import of a source text, anywhere in it (function-local ones and ``TYPE_CHECKING`` ones too).

    Args:
        source: Python source text.
        module: the dotted name the source has (relative imports are resolved against it).
        is_package: the source is the package's ``__init__``.

    ``from a import b`` yields both ``a`` and ``a.b`` (``b`` may be a submodule).
    """
    package = module if is_package else module.rpartition(".")[0]
    out: list[Import] = []

    def visit(node: ast.AST, type_only: bool) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.body:
                visit(child, True)
            for child in node.orelse:
                visit(child, type_only)
            return
        if isinstance(node, ast.Import):
            out.extend(Import(node.lineno, alias.name, type_only) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - (node.level - 1)]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            out.append(Import(node.lineno, base, type_only))
            out.extend(Import(node.lineno, f"{base}.{alias.name}", type_only) for alias in node.names if alias.name != "*")
        for child in ast.iter_child_nodes(node):
            visit(child, type_only)

    visit(ast.parse(source), False)
    return out


def imported_modules(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """(line number, absolute dotted module name) of every import of a source text (see :func:`imports_of`)."""
    return [(i.line, i.module) for i in imports_of(source, module, is_package)]


def _is_under(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def unit_of(module: str) -> str | None:
    """The unit of a dotted module name (``semnav.eval.runner`` -> ``eval``); None outside semnav."""
    parts = module.split(".")
    if parts[0] != "semnav":
        return None
    if len(parts) == 1:
        return "semnav"
    if (PKG / parts[1]).is_dir() or (PKG / f"{parts[1]}.py").is_file():
        return parts[1]
    return "semnav"  # a name defined in semnav/__init__ (``from semnav import __version__``)


@dataclass(frozen=True)
class Edge:
    """One import from one unit into another: ``file:line`` imports ``module``."""

    src: str
    dst: str
    where: str
    module: str
    type_only: bool


@lru_cache(maxsize=1)
def unit_edges() -> tuple[Edge, ...]:
    """Every import of a semnav source file into another unit."""
    edges = []
    for path in sorted(PKG.rglob("*.py")):
        mod = _module_name(path)
        src = unit_of(mod)
        assert src is not None
        for imp in imports_of(path.read_text(encoding="utf-8"), mod, path.name == "__init__.py"):
            dst = unit_of(imp.module)
            if dst is not None and dst != src:
                edges.append(Edge(src, dst, f"{path.relative_to(SRC)}:{imp.line}", imp.module, imp.type_only))
    return tuple(edges)


def layer_of_unit() -> dict[str, str]:
    return {u: layer for layer, units in LAYERS.items() for u in units}


def allowed_layers(below: Mapping[str, Iterable[str]] = BELOW) -> dict[str, frozenset[str]]:
    """Layer -> every layer it may import (the transitive closure of :data:`BELOW`)."""
    out: dict[str, frozenset[str]] = {}

    def close(layer: str, seen: tuple[str, ...] = ()) -> frozenset[str]:
        assert layer not in seen, f"BELOW has a cycle: {' -> '.join((*seen, layer))}"
        if layer not in out:
            acc: set[str] = set()
            for b in below[layer]:
                acc |= {b} | close(b, (*seen, layer))
            out[layer] = frozenset(acc)
        return out[layer]

    for layer in below:
        close(layer)
    return out


def may_import(src_unit: str, dst_unit: str) -> bool:
    """Whether the matrix lets unit ``src_unit`` import unit ``dst_unit``."""
    layers = layer_of_unit()
    a, b = layers[src_unit], layers[dst_unit]
    return b in allowed_layers()[a] or (a == b and a in SAME_LAYER_OK)


def violations(edges: Iterable[Edge]) -> list[Edge]:
    return [e for e in edges if not may_import(e.src, e.dst)]


def find_cycle(graph: Mapping[str, Iterable[str]]) -> list[str] | None:
    """One cycle of a directed graph as ``[a, b, ..., a]``, or None when it is acyclic."""
    state: dict[str, int] = {}  # 1: on the path, 2: done
    path: list[str] = []

    def dfs(n: str) -> list[str] | None:
        state[n] = 1
        path.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return path[path.index(m):] + [m]
            if m not in state:
                found = dfs(m)
                if found:
                    return found
        path.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = dfs(n)
            if found:
                return found
    return None


# ------------------------------------------------------------------------------ the checker can fail
def test_checker_sees_absolute_relative_local_and_type_checking_imports() -> None:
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
        "if TYPE_CHECKING:\n"
        "    from semnav.eval.runner import run_episode\n"
    )
    found = imports_of(src, "semnav.viz.probe")
    lines = sorted({i.line for i in found if _is_under(i.module, "semnav.eval")})
    assert lines == [1, 2, 3, 5, 10], found
    assert Import(7, "semnav.viz.topdown") in found
    assert [i.line for i in found if i.type_only] == [10, 10]


def test_matrix_rejects_upward_sideways_and_cross_stack_imports() -> None:
    assert may_import("eval", "sim") and may_import("agents", "planning") and may_import("config", "registry")
    assert not may_import("sim", "eval")  # upward
    assert not may_import("envs", "eval") and not may_import("eval", "envs")  # sideways, one layer
    assert not may_import("agents", "sim") and not may_import("sim", "agents")  # the two stacks
    assert not may_import("viz", "eval") and not may_import("outcomes", "viz")
    assert not may_import("datasets", "envs") and not may_import("datasets", "eval")
    assert not may_import("perception", "scoring")  # both parts: they share semnav.vlm instead
    fake = [Edge("sim", "eval", "semnav/sim/x.py:3", "semnav.eval.runner", False)]
    assert violations(fake) == fake


def test_cycle_finder_finds_a_cycle_and_passes_a_dag() -> None:
    assert find_cycle({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": ["b", "c"], "b": ["c"], "c": []}) is None


# ------------------------------------------------------------------------------ the rules
def test_every_unit_has_a_layer_and_every_layer_its_place() -> None:
    units = {p.stem if p.is_file() else p.name for p in PKG.iterdir()
             if (p.suffix == ".py" and p.stem != "__init__") or (p.is_dir() and (p / "__init__.py").exists())}
    units.add("semnav")
    placed = [u for us in LAYERS.values() for u in us]
    assert len(placed) == len(set(placed)), "a unit is in two layers"
    assert units == set(placed), f"add to LAYERS: {sorted(units - set(placed))}; gone: {sorted(set(placed) - units)}"
    assert set(BELOW) == set(LAYERS)
    allowed_layers()  # BELOW itself is acyclic


def test_no_import_breaks_the_layer_matrix() -> None:
    """Each import of each package against the matrix (the known violations aside, each with its owner)."""
    bad = violations(unit_edges())
    unexplained = sorted({f"{e.where} imports {e.module} ({e.src} -> {e.dst})"
                          for e in bad if (e.src, e.dst) not in KNOWN_VIOLATIONS})
    assert unexplained == []


def test_known_violations_still_occur() -> None:
    """An allow-listed edge that is gone must leave the list (it only ever shrinks)."""
    present = {(e.src, e.dst) for e in violations(unit_edges())}
    assert sorted(set(KNOWN_VIOLATIONS) - present) == []


def runtime_graph(edges: Iterable[Edge]) -> dict[str, set[str]]:
    """Unit -> the units it imports at run time (``TYPE_CHECKING`` imports left out)."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        if not e.type_only:
            graph.setdefault(e.src, set()).add(e.dst)
    return graph


def test_no_import_cycle_between_packages() -> None:
    """The package graph is acyclic once each known cycle's edges are taken out (and each still exists)."""
    graph = runtime_graph(unit_edges())
    for units in KNOWN_CYCLES:
        a, b = sorted(units)
        assert b in graph.get(a, set()) and a in graph.get(b, set()), f"the known cycle {a} <-> {b} is gone: remove it"
        graph[a].discard(b)
    cycle = find_cycle(graph)
    if cycle:
        where = {(e.src, e.dst): e.where for e in unit_edges() if not e.type_only}
        pytest.fail("import cycle " + " -> ".join(cycle) + ": "
                    + "; ".join(where[(a, b)] for a, b in zip(cycle, cycle[1:])))


@pytest.mark.subprocess
def test_importing_viz_loads_no_eval_module() -> None:
    """Transitively too: importing every viz module in a fresh interpreter loads no semnav.eval."""
    mods = [_module_name(p) for p in sorted((PKG / "viz").glob("*.py"))]
    code = (
        "import importlib, sys\n"
        f"for m in {mods!r}: importlib.import_module(m)\n"
        "print('\\n'.join(m for m in sys.modules if m == 'semnav.eval' or m.startswith('semnav.eval.')))\n"
    )
    env = {**os.environ, "MPLBACKEND": "Agg"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG_GUARD_S, env=env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == []
