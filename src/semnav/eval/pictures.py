"""Top-down PNGs of recorded episodes, rebuilt from a run folder (``semnav report DIR --topdown N``).

Houses come back from the source identity in ``config.json`` (procedural houses regenerate from
their ids; ProcTHOR files are loaded again from their recorded paths) and the success regions from
the run's simulator settings. Each picture shows the house, the success region, the targets and the
trajectory (with blocked moves and first sightings); for a failed episode whose record keeps
snapshots of the agent's map (``extra["agent_map"]``, see :mod:`semnav.outcomes.agent_map`), the
agent's own map at the turn to approach and at its last step is drawn beside it
(:func:`semnav.viz.episode.save_topdown`). Records of older runs have no snapshots and get the
ground truth alone.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from semnav.config import from_mapping
from semnav.errors import SemNavError
from semnav.eval.folder import CONFIG_JSON, run_records
from semnav.eval.records import is_error
from semnav.outcomes.agent_map import AGENT_MAP_KEY
from semnav.outcomes.failures import classify_row
from semnav.outcomes.metrics import EpisodeRecord

log = logging.getLogger(__name__)

TOPDOWN_DIR = "topdown"


def draw_topdowns(run_dir: Path, per_outcome: int = 1) -> list[Path]:
    """For each agent, draw the first ``per_outcome`` episodes (by id) of every outcome.

    Writes ``<run_dir>/topdown/<agent>/<episode_id>_<outcome>.png``; returns the paths.

    Raises:
        SemNavError: no ``config.json`` / ``episodes.jsonl``, or the houses cannot be rebuilt.
    """
    run_dir = Path(run_dir)
    rows = run_records(run_dir).rows
    chosen: dict[tuple[str, str], list[dict]] = {}
    for d in sorted((d for d in rows if not is_error(d)), key=lambda d: (str(d["agent"]), str(d["episode_id"]))):
        key = (str(d["agent"]), classify_row(d))
        if len(chosen.setdefault(key, [])) < per_outcome:
            chosen[key].append(d)
    picked = [(d, run_dir / TOPDOWN_DIR / agent / f"{d['episode_id']}_{outcome}.png")
              for (agent, outcome), ds in sorted(chosen.items()) for d in ds]
    return draw_episodes(run_dir, picked)


def draw_episodes(run_dir: Path, rows: Sequence[tuple[Mapping[str, Any], Path]]) -> list[Path]:
    """Draw the top-down PNG of each given episode record of a run folder to the path beside it.

    Args:
        run_dir: the run folder (its ``config.json`` rebuilds the houses and the success regions).
        rows: (episode record dict, PNG path) pairs; error records are skipped.

    Returns:
        The paths written, in the order given.

    Raises:
        SemNavError: no ``config.json``, or the houses cannot be rebuilt.
    """
    from semnav.datasets.procthor.convert import ProcTHORConfig
    from semnav.datasets.sources import house_source_from_identity
    from semnav.limits import LimitsConfig
    from semnav.sim.env import SimConfig
    from semnav.sim.episodes import HouseTask
    from semnav.sim.procedural import ProceduralConfig
    from semnav.viz.episode import save_topdown

    cfg_path = Path(run_dir) / CONFIG_JSON
    if not cfg_path.is_file():
        raise SemNavError(f"{run_dir}: no {CONFIG_JSON}; cannot rebuild the houses for top-down pictures")
    cfg = json.loads(cfg_path.read_text(encoding="utf-8"))
    run = cfg.get("run") or {}
    sim = from_mapping(SimConfig, run.get("sim") or {}, "sim")
    generator = {k: v for k, v in (run.get("procedural") or {}).items() if k != "agent_radius"}  # sim's radius
    procedural = replace(from_mapping(ProceduralConfig, generator, "procedural"), agent_radius=sim.agent_radius)
    procthor = from_mapping(ProcTHORConfig, run.get("procthor") or {}, "procthor")
    limits = from_mapping(LimitsConfig, run.get("limits") or {}, "limits")  # the run's own (absent: the defaults)
    houses = house_source_from_identity(cfg.get("source") or {}, procedural, procthor, limits)
    tasks: dict[str, HouseTask] = {}
    written: list[Path] = []
    without_map = 0
    for d, path in rows:
        if is_error(d):
            continue
        rec = EpisodeRecord.from_json(d)
        if rec.house_id not in tasks:
            tasks[rec.house_id] = HouseTask(houses.get(rec.house_id), sim.occupancy, sim.camera_height,
                                            sim.success_distance, sim.visibility)
        task = tasks[rec.house_id]
        try:
            goal = task.goal(rec.object_category)
        except SemNavError as e:
            log.warning("%s: %s", rec.episode_id, e)
            goal = None
        if not rec.success and AGENT_MAP_KEY not in (rec.extra or {}):
            without_map += 1
        written.append(save_topdown(task.house, goal, rec, path))
    if without_map:
        log.info("%d failed episode(s) drawn without the agent's map: their records keep none (an older run, or "
                 "an agent without a map)", without_map)
    return written


__all__ = ["TOPDOWN_DIR", "draw_episodes", "draw_topdowns"]
