"""The limits of a run, :class:`LimitsConfig`: how much an input may hold and how big a run may be.

One owner of every cap that guards against a hostile or mistaken size, and of the line that refuses
it. The run's section is ``limits`` (``--set limits.document_mb=1024``): each refusal names the input,
the limit and the key that raises it, so a genuine file or run that is bigger than the defaults is one
``--set`` away, while a decompression bomb (kilobytes on disk that expand to gigabytes) or a typo
(``--episodes 99999999999999999999``) is refused before it can fill the memory.

The readers that enforce the input caps are in :mod:`semnav.bounded`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields

from semnav.errors import LimitExceeded

SECTION = "limits"
"""The run config's section of :class:`LimitsConfig` (``RunConfig.limits``): the keys are ``limits.<field>``."""

MIB = 1 << 20
"""Bytes in a MiB (the unit of the ``*_mb`` limits)."""


@dataclass(frozen=True)
class LimitsConfig:
    """Caps on what a run reads and on how big it may be (the ``limits`` section of a run's settings).

    Attributes:
        input_mb: MiB one input file may hold once decompressed (gzip and bz2 files are decompressed as
            they are read; a plain file counts its own size): ``--houses``, ``--asset-sizes``,
            ``--semmap``'s info file and ``content/*.json.gz``, episode files, habitat datasets.
        document_mb: MiB of a JSON file that is read whole before it is parsed (``--asset-sizes``,
            episode files, ``content/*.json.gz``, habitat datasets, a ``.json`` house file); its text is
            held in memory, so this bounds what a bomb can take.
        line_mb: MiB of one line of a JSON-lines file (``--houses *.jsonl[.gz]``, one house a line;
            ProcTHOR's houses are well under 1 MiB each).
        array_mb: MiB of one array in a pickled semantic map (``--semmap``'s ``<split>_info.pbz2``),
            refused from the size the pickle declares, before it is allocated; a map of 16 channels of
            2000 x 2000 cells (100 m square at 5 cm) in float64 is 488 MiB.
        episodes: most episodes a run may sample (``--episodes``); they are all drawn before the first runs.
        sweep_labels: most labels of a sweep (agents x grid points), checked before the labels are made.
        workers_per_core: most ``--workers`` per CPU core of this machine (the process backend); above one
            worker a core a warning says that they compete for the cores.
    """

    input_mb: int = 4096
    document_mb: int = 256
    line_mb: int = 16
    array_mb: int = 512
    episodes: int = 100_000
    sweep_labels: int = 1000
    workers_per_core: int = 4

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{f.name} must be an integer >= 1, got {v!r}")

    def bytes_of(self, key: str) -> int:
        """The limit ``key`` (a ``*_mb`` field) in bytes."""
        return int(getattr(self, key)) * MIB

    def describe(self, key: str) -> str:
        """``"limits.line_mb=64 MiB"``: the key and its value, with its unit."""
        unit = " MiB" if key.endswith("_mb") else ""
        return f"{SECTION}.{key}={getattr(self, key)}{unit}"

    def refusal(self, key: str, what: str) -> LimitExceeded:
        """The error of ``what`` (a clause naming the input: ``"x.jsonl.gz: line 3 is longer than 64 MiB"``)
        going beyond the limit ``key``, with how to raise it."""
        return LimitExceeded(f"{what} (the limit {self.describe(key)}); if that is meant, raise it with "
                             f"--set {SECTION}.{key}=N", key=f"{SECTION}.{key}", limit=int(getattr(self, key)))

    def check_episodes(self, count: int | None, flag: str = "--episodes") -> None:
        """Refuse sampling more than :attr:`episodes` episodes (None: not given)."""
        if count is not None and count > self.episodes:
            raise self.refusal("episodes", f"{flag} {count} is more episodes than a run samples up front")

    def check_sweep(self, labels: int, shape: str) -> None:
        """Refuse a sweep of more than :attr:`sweep_labels` labels; ``shape`` says how they multiply."""
        if labels > self.sweep_labels:
            raise self.refusal("sweep_labels", f"the sweep has {labels} labels ({shape})")

    def check_workers(self, workers: int, cores: int) -> bool:
        """Refuse more than :attr:`workers_per_core` workers a core; True when they are more than the cores."""
        if workers > self.workers_per_core * cores:
            raise self.refusal("workers_per_core", f"--workers {workers} is more than {self.workers_per_core} a core "
                                                   f"on this machine's {cores} CPU core{'s' if cores != 1 else ''}")
        return workers > cores


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity where the platform tells it, else the machine's)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


__all__ = ["MIB", "SECTION", "LimitsConfig", "usable_cores"]
