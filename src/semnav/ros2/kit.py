"""Message kits: one way to build ROS 2 messages for rclpy and for rosbags.

The conversions of :mod:`semnav.ros2.messages` read messages by their fields only (an rclpy message and
a rosbags dataclass look the same), and build them through a :class:`MessageKit`:

* :class:`RclpyKit`: the message classes of the installed ROS 2 (``sensor_msgs.msg.Image``, ...), from the
  ``semnav[ros2]`` wheels or a sourced system ROS 2 (Humble, Jazzy, Kilted);
* :class:`RosbagsKit`: the dataclasses of a ``rosbags`` typestore (no ROS needed), for writing bags.

Type names are ROS 2's full names, ``"sensor_msgs/msg/Image"``. Fields not given take their type's
default (0, "", False, an empty array, a default sub-message).
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray


class MessageKit(Protocol):
    """Builds messages by type name; array fields go through :meth:`u8`, :meth:`i8`, :meth:`f64`."""

    def msg(self, typename: str, **fields: Any) -> Any:
        """A message of ``typename`` (``"pkg/msg/Name"``) with ``fields`` set, the rest at their defaults."""
        ...

    def u8(self, a: NDArray[Any]) -> Any:
        """The value of a ``uint8[]`` field holding the bytes of ``a`` (any dtype, C order)."""
        ...

    def i8(self, a: NDArray[Any]) -> Any:
        """The value of an ``int8[]`` field holding ``a`` (converted to int8)."""
        ...

    def f64(self, a: Sequence[float] | NDArray[Any]) -> Any:
        """The value of a ``float64[]`` / ``float64[N]`` field."""
        ...


class RclpyKit:
    """Messages of the installed ROS 2 Python packages (imported on first use of each type)."""

    def __init__(self) -> None:
        self._classes: dict[str, Any] = {}

    def cls(self, typename: str) -> Any:
        """The message class of ``typename`` (``sensor_msgs/msg/Image`` -> ``sensor_msgs.msg.Image``)."""
        c = self._classes.get(typename)
        if c is None:
            pkg, _, name = typename.split("/")
            c = getattr(importlib.import_module(f"{pkg}.msg"), name)
            self._classes[typename] = c
        return c

    def msg(self, typename: str, **fields: Any) -> Any:
        return self.cls(typename)(**fields)

    def u8(self, a: NDArray[Any]) -> Any:
        return np.ascontiguousarray(a).tobytes()  # rclpy copies bytes into its array.array at C speed

    def i8(self, a: NDArray[Any]) -> Any:
        return np.ascontiguousarray(a, dtype=np.int8).tobytes()

    def f64(self, a: Sequence[float] | NDArray[Any]) -> Any:
        return np.asarray(a, dtype=np.float64)


_NUMPY_OF_BASE = {"bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
                  "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
                  "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64}


class RosbagsKit:
    """Messages of a ``rosbags`` typestore (default: ROS 2 Kilted's types), for writing bags without ROS.

    Args:
        typestore: a :class:`rosbags.typesys.store.Typestore`; None: ``Stores.ROS2_KILTED``.
    """

    def __init__(self, typestore: Any = None) -> None:
        if typestore is None:
            from rosbags.typesys import Stores, get_typestore

            typestore = get_typestore(Stores.ROS2_KILTED)
        self.typestore = typestore

    def msg(self, typename: str, **fields: Any) -> Any:
        _, defs = self.typestore.fielddefs[typename]
        values = {}
        for name, desc in defs:
            values[name] = fields.pop(name) if name in fields else self._default(desc)
        if fields:
            raise TypeError(f"{typename} has no fields {sorted(fields)}")
        return self.typestore.types[typename](**values)

    def _default(self, desc: tuple[Any, Any]) -> Any:
        kind, detail = desc
        kind = int(kind)  # rosbags' Nodetype: 1 base, 2 a message, 3 a fixed array, 4 a sequence
        if kind == 1:
            base = detail[0]
            return "" if base in ("string", "wstring") else (False if base == "bool" else
                                                              (0.0 if base.startswith("float") else 0))
        if kind == 2:
            return self.msg(detail)
        (inner_kind, inner), size = detail
        if int(inner_kind) == 1 and inner[0] in _NUMPY_OF_BASE:
            return np.zeros(size if kind == 3 else 0, dtype=_NUMPY_OF_BASE[inner[0]])
        return [self._default((inner_kind, inner)) for _ in range(size if kind == 3 else 0)]

    def u8(self, a: NDArray[Any]) -> Any:
        return np.frombuffer(np.ascontiguousarray(a).tobytes(), dtype=np.uint8)

    def i8(self, a: NDArray[Any]) -> Any:
        return np.ascontiguousarray(a, dtype=np.int8).reshape(-1)

    def f64(self, a: Sequence[float] | NDArray[Any]) -> Any:
        return np.asarray(a, dtype=np.float64).reshape(-1)


__all__ = ["MessageKit", "RclpyKit", "RosbagsKit"]
