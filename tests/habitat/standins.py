"""Minimal stand-ins for habitat-lab's compiled imports (``habitat_sim``, ``magnum``, ``corrade``).

Test code only, never shipped. habitat-lab's pure-Python task code imports these compiled modules
at import time (mostly for rearrangement tasks and habitat-sim's own simulator class), but the
ObjectNav task, its sensors and measures only talk to ``env.sim`` through habitat's ``Simulator``
interface. :func:`install` puts a meta-path finder in front of the real ones that creates any module
under those three names on demand; every attribute of such a module is a permissive class (it can
be subclassed, called, indexed, compared) so that module-level code such as class definitions,
decorators and default arguments runs. Nothing of it can render or simulate: a test that reached a
stand-in at run time would see a ``StandIn`` object, never a plausible number.

Call :func:`install` only when the real modules are absent (``install`` checks).
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import sys
import types
from typing import Any

ROOTS = ("habitat_sim", "magnum", "corrade")
VERSION = "0.3.3"
"""The habitat-sim version the stand-in claims (habitat-lab checks none at import time)."""


class _StandInMeta(type):
    def __getattr__(cls, name: str) -> Any:
        if name.startswith("__") and name.endswith("__"):
            raise AttributeError(name)
        return _make(f"{cls.__name__}.{name}")

    def __or__(cls, other: Any) -> Any:  # typing unions of stand-in classes in annotations
        return cls

    __ror__ = __or__


class StandIn(metaclass=_StandInMeta):
    """Accepts any construction and any use; attributes are more stand-ins."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        pass

    def __call__(self, *args: Any, **kwargs: Any) -> StandIn:
        return StandIn()

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") and name.endswith("__"):
            raise AttributeError(name)
        return StandIn()

    def __getitem__(self, key: Any) -> StandIn:
        return StandIn()

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(())

    def __mul__(self, other: Any) -> StandIn:
        return StandIn()

    __rmul__ = __add__ = __radd__ = __sub__ = __rsub__ = __truediv__ = __neg__ = __mul__  # type: ignore[assignment]


def _make(name: str) -> type:
    return _StandInMeta(name.rsplit(".", 1)[-1], (StandIn,), {"__module__": name.rsplit(".", 1)[0]})


class _StandInModule(types.ModuleType):
    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") and name.endswith("__"):
            raise AttributeError(name)
        full = f"{self.__name__}.{name}"
        if full in sys.modules:
            return sys.modules[full]
        value = _make(full)
        setattr(self, name, value)
        return value


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> importlib.machinery.ModuleSpec | None:
        if fullname.split(".", 1)[0] not in ROOTS:
            return None
        return importlib.util.spec_from_loader(fullname, self, is_package=True)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        mod = _StandInModule(spec.name)
        mod.__path__ = []  # a package: submodules come from this finder too
        mod.__version__ = VERSION  # type: ignore[attr-defined]
        mod.__semnav_standin__ = True  # type: ignore[attr-defined]
        return mod

    def exec_module(self, module: types.ModuleType) -> None:
        pass


_FINDER = _Finder()


def real_available() -> bool:
    """Whether a real ``habitat_sim`` is importable (then no stand-in is installed)."""
    if any(isinstance(f, _Finder) for f in sys.meta_path):
        return False
    return importlib.util.find_spec("habitat_sim") is not None


def install() -> bool:
    """Install the finder unless the real habitat-sim is importable; return whether it was installed."""
    if any(isinstance(f, _Finder) for f in sys.meta_path):
        return True
    if importlib.util.find_spec("habitat_sim") is not None:
        return False
    sys.meta_path.insert(0, _FINDER)
    return True
