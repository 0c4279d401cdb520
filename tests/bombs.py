"""Decompression bombs made on the fly for tests (import as ``tests.bombs``).

Each writer streams its filler through the compressor, so a bomb of gigabytes costs the test no more
memory than one chunk and a file of kilobytes on disk. :func:`map_bomb` writes a SemExp info file
(``<split>_info.pbz2``) whose pickle declares a semantic map of any size; with ``data_bytes`` below the
declared size the pickle is cut short after its declaration (a reader that trusts the declaration
allocates the whole array before it finds out).
"""

from __future__ import annotations

import bz2
import gzip
import pickle
import struct
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

CHUNK = 1 << 20
"""Bytes of filler handed to the compressor at a time."""


def stream(f: BinaryIO, size: int, fill: bytes = b" ") -> None:
    """Write ``size`` bytes of ``fill`` repeated (cut to length) to ``f``, one :data:`CHUNK` at a time."""
    block = (fill * (CHUNK // len(fill) + 1))[:CHUNK]
    left = size
    while left > 0:
        n = min(left, CHUNK)
        f.write(block[:n])
        left -= n


def gzip_bomb(path: Path, size: int, fill: bytes = b" ", prefix: bytes = b"", suffix: bytes = b"") -> Path:
    """A gzip file that expands to ``prefix``, ``size`` bytes of ``fill``, ``suffix``."""
    with gzip.open(path, "wb", compresslevel=9) as f:
        f.write(prefix)
        stream(f, size, fill)
        f.write(suffix)
    return path


def bz2_bomb(path: Path, size: int, fill: bytes = b" ", prefix: bytes = b"", suffix: bytes = b"") -> Path:
    """A bz2 file that expands to ``prefix``, ``size`` bytes of ``fill``, ``suffix``."""
    with bz2.open(path, "wb", compresslevel=9) as f:
        f.write(prefix)
        stream(f, size, fill)
        f.write(suffix)
    return path


_MARK = bytes(range(256)) + b"semnav-bomb-marker" * 4
"""Stand-in raw data of the declared array (long enough to be pickled as BINBYTES, unique in the pickle)."""


class _Declared:
    """Pickles as numpy pickles an ndarray (protocol 3): ``_reconstruct`` + state ``(1, shape, dtype, False,
    raw bytes)``, with :data:`_MARK` as the raw bytes."""

    def __init__(self, shape: tuple[int, ...], dtype: Any) -> None:
        self.shape, self.dtype = shape, np.dtype(dtype)

    def __reduce__(self) -> Any:
        reconstruct = np.zeros(1).__reduce__()[0]
        return reconstruct, (np.ndarray, (0,), b"b"), (1, self.shape, self.dtype, False, _MARK)


def map_bomb(path: Path, shape: tuple[int, ...] = (16, 16384, 8192), dtype: Any = np.bool_,
             fill: bytes = b"\x00", data_bytes: int | None = None, scene: str = "Bomb") -> Path:
    """A SemExp info file ``{scene: {0: {floor_height, sem_map, origin}}}`` whose ``sem_map`` declares
    ``shape`` x ``dtype`` (default 2 GiB of bool) with its data ``fill`` repeated, streamed through bz2.

    Args:
        data_bytes: write only this many bytes of the array's data, then end the file (default: all of it).
    """
    nbytes = int(np.prod(shape)) * np.dtype(dtype).itemsize
    info = {scene: {0: {"floor_height": 0.0, "sem_map": _Declared(shape, dtype), "origin": np.array([0, 0])}}}
    whole = pickle.dumps(info, protocol=3)
    at = whole.index(b"B" + struct.pack("<I", len(_MARK)) + _MARK)
    head, tail = whole[:at], whole[at + 5 + len(_MARK):]
    length = b"B" + struct.pack("<I", nbytes) if nbytes < 1 << 32 else b"\x8e" + struct.pack("<Q", nbytes)
    with bz2.open(path, "wb", compresslevel=9) as f:
        f.write(head + length)
        stream(f, nbytes if data_bytes is None else min(data_bytes, nbytes), fill)
        if data_bytes is None or data_bytes >= nbytes:
            f.write(tail)
    return path


__all__ = ["bz2_bomb", "gzip_bomb", "map_bomb", "stream"]
