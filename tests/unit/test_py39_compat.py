"""semnav runs on Python 3.9 (habitat-sim's stable builds) as well as 3.10+.

There is no 3.9 interpreter in CI, so this is checked statically and by emulation:

* ``zip(strict=True)`` (3.10+) is :func:`semnav._compat.strict_zip`, with 3.10's errors;
* config annotations (strings under ``from __future__ import annotations``) spelling ``int | None``
  are resolved by :func:`semnav._compat.type_hints`, which rewrites every ``A | B`` as
  ``typing.Union[A, B]`` before evaluating: here, for every config dataclass a run reads, it gives
  what ``typing.get_type_hints`` gives on 3.10+ (modulo the union's spelling) and never a
  ``types.UnionType``; and it works where types have no ``|`` at all (as on 3.9);
* no module applies ``|`` to types at run time outside annotations (``Alias = A | B``);
* ``vermin`` finds nothing in ``src`` (and ``tests``) that needs more than Python 3.9.
"""

from __future__ import annotations

import ast
import builtins
import dataclasses
import importlib
import importlib.util
import pkgutil
import re
import subprocess
import sys
import types
import typing
from pathlib import Path
from typing import Any, Optional, Union

import pytest

import semnav
from semnav._compat import annotation_ast, eval_annotation, strict_zip, type_hints
from semnav.config import from_mapping
from semnav.registry import lookup, names, table

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"
UNION_TYPE = getattr(types, "UnionType", None)  # 3.10+ only
NEEDS_310 = pytest.mark.skipif(sys.version_info < (3, 10), reason="typing.get_type_hints cannot evaluate 'int | None' before 3.10")


# --- strict_zip ---------------------------------------------------------------------------------

@pytest.mark.parametrize("make", [list, iter], ids=["sized", "iterators"])
def test_strict_zip_zips_equal_lengths(make: Any) -> None:
    assert list(strict_zip(make("abc"), make([1, 2, 3]), make((True, False, None)))) == [
        ("a", 1, True), ("b", 2, False), ("c", 3, None)]
    assert list(strict_zip(make([]), make(()))) == []
    assert list(strict_zip(make([1, 2]))) == [(1,), (2,)]
    assert list(strict_zip()) == []


@pytest.mark.parametrize("make", [list, iter], ids=["sized", "iterators"])
@pytest.mark.parametrize(("lengths", "message"), [
    ((2, 1), "zip() argument 2 is shorter than argument 1"),
    ((1, 2), "zip() argument 2 is longer than argument 1"),
    ((2, 2, 1), "zip() argument 3 is shorter than arguments 1-2"),
    ((2, 2, 3), "zip() argument 3 is longer than arguments 1-2"),
    ((0, 1), "zip() argument 2 is longer than argument 1"),
])
def test_strict_zip_refuses_unequal_lengths_like_python_3_10(make: Any, lengths: tuple[int, ...], message: str) -> None:
    args = [make(range(n)) for n in lengths]
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        list(strict_zip(*args))
    if sys.version_info >= (3, 10):  # the built-in says the same
        with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
            list(zip(*[make(range(n)) for n in lengths], **{"strict": True}))


def test_strict_zip_takes_arrays_and_mixed_arguments() -> None:
    np = pytest.importorskip("numpy")
    assert list(strict_zip(np.arange(2), iter("ab"))) == [(0, "a"), (1, "b")]
    with pytest.raises(ValueError, match="argument 2 is shorter"):
        list(strict_zip(np.zeros((3, 2)), np.zeros(2)))


# --- type hints: every config class ------------------------------------------------------------

def _config_classes() -> list[type]:
    """Every config dataclass the config layer reads: the run config tree, each agent's config,
    every part a :class:`~semnav.config.Choice` field may name, and every dataclass nested in them."""
    from semnav.eval.run_config import RunConfig

    out: list[type] = []

    def nested(tp: Any) -> list[type]:
        if dataclasses.is_dataclass(tp) and isinstance(tp, type):
            return [tp]
        return [c for a in typing.get_args(tp) for c in nested(a)]

    def walk(cls: type) -> None:
        if cls in out:
            return
        out.append(cls)
        hints = type_hints(cls)
        for f in dataclasses.fields(cls):
            spec = f.metadata.get("choice")
            if spec is not None:
                for name in table(spec[0]):
                    walk(lookup(spec[0], name).config_cls)
            for c in nested(hints[f.name]):
                walk(c)

    walk(RunConfig)
    for name in names("agent"):
        walk(lookup("agent", name).config_cls)
    return out


CONFIG_CLASSES = _config_classes()


def _every_semnav_class() -> list[type]:
    """Every class defined in an importable semnav module (a wider net than the configs)."""
    out = []
    for info in pkgutil.walk_packages(semnav.__path__, "semnav."):
        try:
            module = importlib.import_module(info.name)
        except ImportError:  # an optional dependency
            continue
        out.extend(obj for obj in vars(module).values() if isinstance(obj, type) and obj.__module__ == info.name)
    return out


def _normal(tp: Any) -> Any:
    """``tp`` with each union, however spelled (``typing.Union``, ``Optional``, ``X | Y``), as one form."""
    if isinstance(tp, list):  # Callable's argument list
        return [_normal(a) for a in tp]
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is typing.Union or (UNION_TYPE is not None and origin is UNION_TYPE):
        return ("Union", tuple(_normal(a) for a in args))
    if origin is typing.Literal:
        return ("Literal", args)
    if args:
        return (origin, tuple(_normal(a) for a in args))
    return tp


def _union_types_in(tp: Any) -> list[Any]:
    if isinstance(tp, list):
        return [u for a in tp for u in _union_types_in(a)]
    found = [tp] if UNION_TYPE is not None and isinstance(tp, UNION_TYPE) else []
    return found + [u for a in typing.get_args(tp) for u in _union_types_in(a)]


def test_the_config_classes_are_all_there() -> None:
    names = {c.__qualname__ for c in CONFIG_CLASSES}
    assert {"RunConfig", "SimConfig", "SamplerConfig", "SemNavConfig", "OracleConfig", "LSPConfig",
            "ControllerConfig", "MapConfig"} <= names
    assert len(CONFIG_CLASSES) >= 20


@pytest.mark.parametrize("cls", CONFIG_CLASSES, ids=lambda c: c.__qualname__)
def test_config_hints_hold_no_union_types(cls: type) -> None:
    got = type_hints(cls)
    assert got.keys() == {f.name for f in dataclasses.fields(cls)} | set(got)  # every field resolved
    for name, tp in got.items():
        assert not _union_types_in(tp), f"{cls.__qualname__}.{name}: {tp!r}"
    assert type_hints(cls) == got and type_hints(cls) is not type_hints(cls)  # cached, a new dict each call


@NEEDS_310
@pytest.mark.parametrize("cls", CONFIG_CLASSES, ids=lambda c: c.__qualname__)
def test_config_hints_match_get_type_hints(cls: type) -> None:
    got = type_hints(cls)
    want = typing.get_type_hints(cls)
    assert list(got) == list(want)
    for name, tp in got.items():
        assert _normal(tp) == _normal(want[name]), f"{cls.__qualname__}.{name}: {tp!r} != {want[name]!r}"


@NEEDS_310
def test_every_resolvable_semnav_class_resolves_the_same() -> None:
    classes = _every_semnav_class()
    checked = 0
    for cls in classes:
        try:
            want = typing.get_type_hints(cls)
        except NameError:  # names imported only for type checkers: not read at run time
            continue
        got = type_hints(cls)
        assert {k: _normal(v) for k, v in got.items()} == {k: _normal(v) for k, v in want.items()}, cls
        assert not [u for v in got.values() for u in _union_types_in(v)], cls
        checked += 1
    assert checked > 100


def _annotation_strings(cls: type) -> list[str]:
    return [a for base in cls.__mro__ for a in vars(base).get("__annotations__", {}).values() if isinstance(a, str)]


def test_the_rewritten_config_annotations_hold_no_bitor() -> None:
    texts = {a for cls in CONFIG_CLASSES for a in _annotation_strings(cls)}
    assert any("|" in t for t in texts)  # the test would prove nothing otherwise
    for text in texts:
        tree = annotation_ast(text)
        assert not [n for n in ast.walk(tree) if isinstance(n, ast.BitOr)], text


# --- the resolver never applies "|" to types (emulating Python 3.9) ----------------------------

class _NoPipe(type):
    """A metaclass whose classes refuse ``|``, as every class does on Python 3.9."""

    def __or__(cls, other: Any) -> Any:
        raise TypeError(f"unsupported operand type(s) for |: {cls.__name__!r} and {other!r}")

    __ror__ = __or__


A = _NoPipe("A", (), {})
B = _NoPipe("B", (), {})

_MODULE = '''
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Optional

@dataclass(frozen=True)
class Old:
    a: A | None = None
    ab: A | B | None = None
    nested: dict[str, tuple[A | B, ...]] = field(default_factory=dict)
    quoted: list["A | None"] = field(default_factory=list)
    mode: Literal["x | y", "z"] = "z"
    n: int | None = None
    spelled: Optional[A] = None

@dataclass(frozen=True)
class Newer(Old):
    m: float | None = 1.0
'''


@pytest.fixture
def py39_module(monkeypatch: pytest.MonkeyPatch) -> types.ModuleType:
    """A module whose annotations spell unions with ``|`` between classes that have no ``|``."""
    module = types.ModuleType("semnav_fake_py39_module")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    module.A, module.B = A, B  # type: ignore[attr-defined]
    exec(compile(_MODULE, "<semnav_fake_py39_module>", "exec"), vars(module))
    return module


def test_the_emulation_fails_as_python_3_9_would(py39_module: types.ModuleType) -> None:
    with pytest.raises(TypeError, match="unsupported operand"):
        typing.get_type_hints(py39_module.Old)
    with pytest.raises(TypeError, match="unsupported operand"):
        eval("A | None", vars(py39_module))


def test_type_hints_never_apply_pipe_to_types(py39_module: types.ModuleType) -> None:
    hints = type_hints(py39_module.Newer)
    assert hints == {
        "a": Optional[A],
        "ab": Union[A, B, None],
        "nested": dict[str, tuple[Union[A, B], ...]],
        "quoted": list[Optional[A]],
        "mode": typing.Literal["x | y", "z"],  # values, not annotations: left as written
        "n": Optional[int],
        "spelled": Optional[A],
        "m": Optional[float],
    }
    assert not [u for v in hints.values() for u in _union_types_in(v)]


def test_from_mapping_reads_such_a_config(py39_module: types.ModuleType) -> None:
    cfg = from_mapping(py39_module.Newer, {"n": "3", "m": None, "mode": "x | y"})
    assert (cfg.n, cfg.m, cfg.mode) == (3, None, "x | y")


def test_eval_annotation_looks_in_the_module_then_the_class_then_builtins() -> None:
    assert eval_annotation("int | Thing", {"Thing": A}, {"Thing": B}) == Union[int, A]
    assert eval_annotation("Thing | None", {"Thing": A}, {"Thing": B}) == Optional[A]
    assert eval_annotation("Thing | None", {}, {"Thing": B}) == Optional[B]
    assert eval_annotation("  float | None", {}) == Optional[float]  # leading space, as in some strings
    assert eval_annotation("None", {}) is None
    assert eval_annotation("list[Thing]", {}, {"Thing": B}) == list[B]
    with pytest.raises(NameError):
        eval_annotation("Missing | None", {})


# --- nothing applies "|" to types at run time, outside annotations -----------------------------

def _annotation_nodes(tree: ast.AST) -> set[int]:
    ids: set[int] = set()
    for node in ast.walk(tree):
        anns: list[ast.expr | None] = []
        if isinstance(node, ast.AnnAssign):
            anns.append(node.annotation)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = node.args
            anns.extend(arg.annotation for arg in [*a.posonlyargs, *a.args, *a.kwonlyargs, a.vararg, a.kwarg] if arg)
            anns.append(node.returns)
        ids.update(id(n) for ann in anns if ann is not None for n in ast.walk(ann))
    return ids


def _is_type(node: ast.expr, namespace: dict[str, Any]) -> bool:
    """``node`` is ``None``, a generic alias (``list[int]``) or a name of a class or typing form in ``namespace``."""
    if isinstance(node, ast.Constant):
        return node.value is None
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr):
        return _is_type(node.left, namespace) or _is_type(node.right, namespace)
    if isinstance(node, ast.Subscript):
        return _is_type(node.value, namespace)
    chain: list[str] = []
    while isinstance(node, ast.Attribute):
        chain.insert(0, node.attr)
        node = node.value
    if not isinstance(node, ast.Name) or not (node.id in namespace or hasattr(builtins, node.id)):
        return False
    obj = namespace[node.id] if node.id in namespace else getattr(builtins, node.id)
    for attr in chain:
        obj = getattr(obj, attr, None)
    return isinstance(obj, (type, types.GenericAlias)) or getattr(obj, "__module__", None) == "typing"


def test_no_module_applies_pipe_to_types_at_run_time() -> None:
    found = []
    for path in sorted((SRC / "semnav").rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        try:
            namespace = vars(importlib.import_module(name))
        except ImportError:
            namespace = {}
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skip = _annotation_nodes(tree)
        skip |= {id(side) for n in ast.walk(tree) if isinstance(n, ast.BinOp) and isinstance(n.op, ast.BitOr)
                 for side in (n.left, n.right)}  # report A | B | C once
        for node in ast.walk(tree):
            if (isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr) and id(node) not in skip
                    and (_is_type(node.left, namespace) or _is_type(node.right, namespace))):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    assert not found, "a union of types with | fails on Python 3.9 (use typing.Union or quote it):\n" + "\n".join(found)


def test_the_scan_sees_a_runtime_union() -> None:
    tree = ast.parse("Alias = int | None\nx: int | None = None\nflags = a | b\nT = dict[str, A | B]\n")
    skip = _annotation_nodes(tree)
    hits = [ast.unparse(n) for n in ast.walk(tree) if isinstance(n, ast.BinOp) and id(n) not in skip
            and (_is_type(n.left, {"A": A, "B": B}) or _is_type(n.right, {"A": A, "B": B}))]
    assert hits == ["int | None", "A | B"]


# --- vermin ------------------------------------------------------------------------------------

@pytest.mark.subprocess
@pytest.mark.parametrize("folder", ["src", "tests"])
def test_vermin_finds_nothing_that_needs_more_than_python_3_9(folder: str) -> None:
    if importlib.util.find_spec("vermin") is None:
        pytest.skip("vermin is not installed (it is in the dev extra)")
    run = subprocess.run(
        [sys.executable, "-c", "import sys, vermin; sys.exit(vermin.main())", "--no-tips", "--violations", "--eval-annotations", "-t=3.9-", folder],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # (vermin has no __main__ module: "-m vermin" does not run)
    assert run.returncode == 0, run.stdout + run.stderr


def test_compat_doctests() -> None:
    import doctest

    import semnav._compat

    assert doctest.testmod(semnav._compat).failed == 0
