"""Atomic writes of output files: a temporary file beside the target, renamed over it once complete.

Every file semnav writes whole (summaries, configs, episode sets, the record file when rewritten, a
habitat dataset, plots) goes through :func:`atomic_open` or :func:`write_atomic`, so that a reader
sees the old file or the new one, never half of one. When the write fails (a full disk, a read-only
folder, an interrupt) the temporary file is removed, never left behind empty, and an ``OSError``
that names no file (``write`` on a full disk raises ENOSPC without one) is raised again naming the
target, so that the one-line error says which file could not be written.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


def temporary_path(path: Path) -> Path:
    """Where :func:`atomic_open` writes ``path`` first: ``.<name>.tmp`` beside it (hidden)."""
    return path.with_name(f".{path.name}.tmp")


def _named(e: OSError, path: Path, tmp: Path) -> OSError:
    """``e`` naming ``path`` when it names no file or the temporary one (the same class for its errno)."""
    if e.filename not in (None, str(tmp), os.fspath(tmp)) or e.errno is None:
        return e
    return OSError(e.errno, e.strerror or os.strerror(e.errno), str(path))


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "wb", encoding: str | None = None,
                fsync: bool = False) -> Iterator[IO[Any]]:
    """A file to write ``path`` through: its temporary file, renamed over ``path`` when the block ends.

    Args:
        path: the target.
        mode: ``"wb"`` or ``"w"`` (text, with ``encoding``, UTF-8 by default).
        fsync: flush the data to disk before the rename (the record file).

    Raises:
        OSError: the write, the flush or the rename failed; the temporary file is gone and the error names
            ``path`` when the system's named no file. Any exception of the block removes it too.
    """
    p = Path(path)
    tmp = temporary_path(p)
    if "b" not in mode and encoding is None:
        encoding = "utf-8"
    try:
        with open(tmp, mode, encoding=encoding) as f:
            yield f
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(e, OSError):
            named = _named(e, p, tmp)
            if named is not e:
                raise named from e
        raise


def write_atomic(path: str | os.PathLike[str], data: bytes | str, fsync: bool = False) -> None:
    """Write ``data`` (bytes, or text as UTF-8) to ``path`` atomically (:func:`atomic_open`)."""
    with atomic_open(path, "wb", fsync=fsync) as f:
        f.write(data.encode("utf-8") if isinstance(data, str) else data)


__all__ = ["atomic_open", "temporary_path", "write_atomic"]
