"""What a run folder says about its run: its config, its agents, its episode set, and its own records.

* ``config.json`` (:data:`CONFIG_JSON`): the run's resolved config, its agents in order, how its episodes
  were drawn (:func:`config_value`, :func:`run_agents`);
* ``episodes.json.gz`` (:data:`EPISODES_FILENAME`): the episode set of the latest invocation, which
  episodes are the run's (:func:`run_episodes`);
* ``episodes.jsonl``: the records; :func:`run_records` reads them (every line checked,
  :mod:`semnav.eval.records`) and keeps the run's own, setting the others aside
  (:func:`~semnav.eval.records.split_members`). Every reader of a run folder's records goes through it:
  ``eval`` (its report), ``report``, the run page, ``--topdown`` and ``tools/rescore.py``.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from semnav.errors import SemNavError
from semnav.eval.records import RECORDS_FILENAME, RecordFile, set_aside_lines, split_members

log = logging.getLogger(__name__)

CONFIG_JSON = "config.json"
"""The run's resolved config, written by every run (:mod:`semnav.eval.evaluate`)."""
EPISODES_FILENAME = "episodes.json.gz"
"""The run folder's episode set (of the latest invocation): which episodes are the run's."""


def config_value(run_dir: Path, key: str) -> Any:
    """``config.json``'s value of ``key`` (None if there is no readable config or no such key)."""
    p = Path(run_dir) / CONFIG_JSON
    if not p.is_file():
        return None
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except ValueError:
        return None
    return data.get(key) if isinstance(data, dict) else None


def run_agents(run_dir: Path) -> list[str] | None:
    """The agent order recorded in ``config.json`` (None if there is none)."""
    agents = config_value(run_dir, "agents")
    return [str(a) for a in agents] if isinstance(agents, list) else None


@dataclass(frozen=True)
class RunRecords:
    """The records of a run folder that are the run's own, and those set aside (:func:`run_records`).

    Attributes:
        rows: the run's records (episode and error records), in file order.
        set_aside: the valid records that are not the run's (:func:`~semnav.eval.records.split_members`).
        agents: the run's agents in order (``config.json``), or None when the folder does not say.
    """

    rows: list[dict[str, Any]]
    set_aside: list[dict[str, Any]]
    agents: list[str] | None

    def warn(self, run_dir: Path) -> None:
        """Log one warning line per kind of set-aside record (how many, which, how to repair it)."""
        for line in set_aside_lines(self.set_aside):
            log.warning("%s: %s", run_dir / RECORDS_FILENAME, line)


def run_episodes(run_dir: Path) -> dict[str, Any] | None:
    """The run's episodes by id (``episodes.json.gz``), or None when the folder has no episode set.

    Raises:
        SemNavError: the episode set cannot be read.
    """
    from semnav.sim.episodes import load_episodes

    path = Path(run_dir) / EPISODES_FILENAME
    if not path.is_file():
        return None
    try:
        return {e.episode_id: e for e in load_episodes(path)}
    except (OSError, EOFError, ValueError, KeyError, TypeError) as e:
        raise SemNavError(f"{path}: cannot read the run's episode set ({type(e).__name__}: {e}); "
                          "rerun the eval command to write it again") from None


def run_records(run_dir: Path, agents: Sequence[str] | None = None) -> RunRecords:
    """Read ``episodes.jsonl`` (without repairing it) and keep the records that are the run's own.

    A record is the run's when its agent is one of ``agents`` (default: ``config.json``'s) and its
    episode one of ``episodes.json.gz``'s, with that episode's house and target; a folder without
    one of these files does not limit that side.

    Raises:
        SemNavError: no record file, a bad line in it, or an unreadable episode set.
    """
    run_dir = Path(run_dir)
    path = run_dir / RECORDS_FILENAME
    if not path.is_file():
        raise SemNavError(f"{run_dir}: no {RECORDS_FILENAME} (not a run folder?)")
    loaded = RecordFile(path).load(repair=False)
    order = list(agents) if agents is not None else run_agents(run_dir)
    rows, aside = split_members(loaded.rows, order, run_episodes(run_dir))
    return RunRecords(rows, aside, order)


__all__ = ["CONFIG_JSON", "EPISODES_FILENAME", "RunRecords", "config_value", "run_agents", "run_episodes", "run_records"]
