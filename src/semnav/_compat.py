"""What semnav needs to run on Python 3.9 as well as 3.10+ (habitat-sim's stable builds are 3.9 only).

* :func:`strict_zip` is ``zip(..., strict=True)`` (3.10+): a ValueError when the iterables have
  different lengths.
* :func:`type_hints` is ``typing.get_type_hints`` for a (dataclass) type whose annotations are
  strings (``from __future__ import annotations``) spelling unions ``int | None``: on 3.9,
  ``eval("int | None")`` is a TypeError (``type`` has no ``|`` before 3.10). Each annotation is
  parsed with :mod:`ast`, every ``A | B`` rewritten as ``typing.Union[A, B]``, and only then
  evaluated, so the hints hold ``typing.Union`` (``Optional[int]`` for ``int | None``) on every
  version and never a ``types.UnionType``.
"""

from __future__ import annotations

import ast
import functools
import sys
import typing
from collections import ChainMap
from collections.abc import Iterable, Iterator, Mapping
from typing import Any, TypeVar, overload

_T1 = TypeVar("_T1")
_T2 = TypeVar("_T2")
_T3 = TypeVar("_T3")
_T4 = TypeVar("_T4")

_UNION = "__semnav_compat_Union__"
"""The name ``typing.Union`` has in the namespace rewritten annotations are evaluated in."""


# --- zip(strict=True) ---------------------------------------------------------------------------

@overload
def strict_zip(a: Iterable[_T1], /) -> Iterator[tuple[_T1]]: ...
@overload
def strict_zip(a: Iterable[_T1], b: Iterable[_T2], /) -> Iterator[tuple[_T1, _T2]]: ...
@overload
def strict_zip(a: Iterable[_T1], b: Iterable[_T2], c: Iterable[_T3], /) -> Iterator[tuple[_T1, _T2, _T3]]: ...
@overload
def strict_zip(a: Iterable[_T1], b: Iterable[_T2], c: Iterable[_T3], d: Iterable[_T4], /
               ) -> Iterator[tuple[_T1, _T2, _T3, _T4]]: ...
@overload
def strict_zip(*iterables: Iterable[Any]) -> Iterator[tuple[Any, ...]]: ...


def strict_zip(*iterables: Iterable[Any]) -> Iterator[tuple[Any, ...]]:
    """``zip(*iterables, strict=True)`` on every Python: ValueError if their lengths differ.

    Sized arguments (lists, tuples, arrays, dicts...) are checked at once and zipped by the
    built-in ``zip``; otherwise the check is made as they run out, as Python 3.10 does (the
    message is 3.10's: ``zip() argument 2 is shorter than argument 1``).

    >>> list(strict_zip("ab", [1, 2]))
    [('a', 1), ('b', 2)]
    >>> list(strict_zip("ab", [1]))
    Traceback (most recent call last):
    ...
    ValueError: zip() argument 2 is shorter than argument 1
    """
    try:
        lengths = [len(it) for it in iterables]  # type: ignore[arg-type]
    except TypeError:  # an iterator (or a 0-d array): check as they run out
        return _checked_zip(iterables)
    for i, n in enumerate(lengths[1:], 2):
        if n != lengths[0]:
            raise ValueError(_mismatch(i, "shorter" if n < lengths[0] else "longer"))
    return zip(*iterables)


def _mismatch(i: int, how: str) -> str:
    """3.10's message for argument ``i`` (1-based) being ``how`` (shorter/longer) than those before it."""
    before = "argument 1" if i == 2 else f"arguments 1-{i - 1}"
    return f"zip() argument {i} is {how} than {before}"


def _checked_zip(iterables: tuple[Iterable[Any], ...]) -> Iterator[tuple[Any, ...]]:
    iterators = [iter(it) for it in iterables]
    if not iterators:
        return
    missing = object()
    while True:
        items = []
        for i, it in enumerate(iterators, 1):
            item = next(it, missing)
            if item is missing:
                if i > 1:
                    raise ValueError(_mismatch(i, "shorter"))
                for j, other in enumerate(iterators[1:], 2):  # the first ran out: so must all the others
                    if next(other, missing) is not missing:
                        raise ValueError(_mismatch(j, "longer"))
                return
            items.append(item)
        yield tuple(items)


# --- type hints without evaluating "A | B" --------------------------------------------------------

def _is_named(node: ast.expr, name: str) -> bool:
    """``node`` spells ``name`` or ``<module>.name`` (``Literal``, ``typing.Literal``)."""
    return (isinstance(node, ast.Name) and node.id == name) or (isinstance(node, ast.Attribute) and node.attr == name)


class _PipeToUnion(ast.NodeTransformer):
    """Rewrites ``A | B`` as ``Union[A, B]`` everywhere in an annotation, nested string annotations included."""

    def visit_BinOp(self, node: ast.BinOp) -> ast.expr:
        self.generic_visit(node)
        if not isinstance(node.op, ast.BitOr):
            return node
        union = ast.Subscript(value=ast.Name(id=_UNION, ctx=ast.Load()),
                              slice=ast.Tuple(elts=[node.left, node.right], ctx=ast.Load()), ctx=ast.Load())
        return ast.copy_location(union, node)

    def visit_Subscript(self, node: ast.Subscript) -> ast.expr:
        if _is_named(node.value, "Literal"):  # values, not types: its strings are no annotations
            return node
        if _is_named(node.value, "Annotated") and isinstance(node.slice, ast.Tuple) and node.slice.elts:
            node.slice.elts[0] = self.visit(node.slice.elts[0])  # the type; the metadata is left alone
            return node
        self.generic_visit(node)
        return node

    def visit_Constant(self, node: ast.Constant) -> ast.expr:
        if isinstance(node.value, str):  # a forward reference inside the annotation: list["Foo | None"]
            return ast.copy_location(annotation_ast(node.value), node)
        return node


def annotation_ast(text: str) -> ast.expr:
    """The expression of the annotation string ``text`` with every ``A | B`` as ``Union[A, B]``.

    The ``Union`` is a reserved name, bound to :data:`typing.Union` where :func:`type_hints`
    evaluates it: the result holds no ``ast.BitOr`` (but inside ``Literal[...]``, which holds values).
    """
    tree = ast.parse(text.strip(), mode="eval")
    return typing.cast(ast.expr, _PipeToUnion().visit(tree.body))


def eval_annotation(text: str, globalns: dict[str, Any], localns: Mapping[str, Any] | None = None) -> Any:
    """Evaluate the annotation string ``text`` as 3.10+ would, without ever applying ``|`` to types.

    Names are looked up in ``globalns`` first, then ``localns`` (the order ``typing.get_type_hints``
    uses for a class's annotations on 3.10+), then the builtins.
    """
    expr = ast.Expression(body=annotation_ast(text))
    code = compile(ast.fix_missing_locations(expr), f"<annotation {text!r}>", "eval")
    names: ChainMap[str, Any] = ChainMap({_UNION: typing.Union}, globalns, dict(localns or {}))
    return eval(code, globalns, names)  # as get_type_hints does: annotations are code of their module


@functools.cache
def _class_hints(cls: type) -> dict[str, Any]:
    hints: dict[str, Any] = {}
    for base in reversed(cls.__mro__):
        ann = base.__dict__.get("__annotations__", {})
        if not isinstance(ann, dict):  # e.g. a getset descriptor on some builtins
            continue
        module = sys.modules.get(base.__module__)
        globalns: dict[str, Any] = vars(module) if module is not None else {}
        for name, value in ann.items():
            if isinstance(value, str):
                value = eval_annotation(value, globalns, vars(base))
            if value is None:  # "x: None" (as get_type_hints)
                value = type(None)
            if typing.get_origin(value) is typing.Annotated:  # as get_type_hints(include_extras=False)
                value = typing.get_args(value)[0]
            hints[name] = value
    return hints


def type_hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints(cls)`` that works on Python 3.9 for annotations spelling ``int | None``.

    Every string annotation of ``cls`` and its bases is parsed, its unions rewritten as
    ``typing.Union`` and evaluated in its class's module namespace (then the class's own
    attributes). Unions come back as ``typing.Union`` (``Optional[X]`` for ``X | None``); an
    annotation that is already an object (not a string) is kept as it is. Results are cached per
    class (a new dict each call).

    >>> from dataclasses import dataclass
    >>> @dataclass
    ... class C:
    ...     a: "int | None" = None
    >>> type_hints(C)
    {'a': typing.Optional[int]}
    """
    if not isinstance(cls, type):
        raise TypeError(f"type_hints needs a class, got {cls!r}")
    return dict(_class_hints(cls))
