"""Agent-map snapshots through a real episode: captured by the runner, written, loaded, drawn by the report."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from tests.integration.eval_agents import factory
from tests.integration.eval_helpers import SMALL, lines, plan, six_episodes

from semnav._compat import strict_zip
from semnav.datatypes import Mode, StepRecord
from semnav.eval.evaluate import run_eval
from semnav.eval.records import RecordFile
from semnav.eval.run_config import RunConfig
from semnav.eval.runner import run_episode
from semnav.outcomes.agent_map import AGENT_MAP_KEY, agent_maps
from semnav.sim.env import ObjectNavEnv
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import ProceduralHouses


@pytest.fixture(scope="module")
def eval_episodes() -> tuple[EpisodeSpec, ...]:
    return six_episodes()


def same_cells(snap_layer: np.ndarray, row0: int, col0: int, frame, full: np.ndarray) -> bool:
    """Whether a cropped snapshot layer holds exactly the set cells of a full map layer (global lattice)."""
    r, c = np.nonzero(snap_layer)
    fr, fc = np.nonzero(full)
    return (set(strict_zip((r + row0).tolist(), (c + col0).tolist()))
            == set(strict_zip((fr + frame.row0).tolist(), (fc + frame.col0).tolist())))


@pytest.mark.egl
def test_runner_keeps_the_agents_maps_and_they_survive_the_record_file(tmp_path: Path, eval_episodes) -> None:
    env = ObjectNavEnv(ProceduralHouses(), SMALL.sim)
    seen: list[tuple[int, StepRecord]] = []
    try:
        rec = run_episode(env, factory("mapping", SMALL), eval_episodes[0], "mapping",
                          on_step=lambda obs, info, a, r: seen.append((int(info["steps"]), r)) if r else None)
    finally:
        env.close()
    rf = RecordFile(tmp_path / "episodes.jsonl")
    rf.append(rec.to_json())
    line = (tmp_path / "episodes.jsonl").read_bytes()
    (loaded,) = rf.load().episodes
    maps = agent_maps(loaded.extra)
    assert set(maps) == {"approach", "final"}  # the mapping agent turns to approach when the target is in view
    # the final snapshot is the map of the last step record; the approach one that of the last switch to approach
    modes = [r.mode for _, r in seen]
    switch = max(i for i, m in enumerate(modes) if m == Mode.APPROACH and (i == 0 or modes[i - 1] != Mode.APPROACH))
    for name, (step, r) in (("final", seen[-1]), ("approach", seen[switch])):
        s = maps[name]
        assert s.step == step and s.mode == Mode(r.mode).value and s.res == r.map.frame.res
        for layer in ("explored", "obstacles"):
            assert same_cells(s.layers[layer], s.row0, s.col0, r.map.frame, getattr(r.map, layer)), (name, layer)
        assert [f.id for f in s.frontiers] == [f.id for f in r.frontiers] and s.chosen_frontier == r.chosen_frontier
        assert s.goal_point == pytest.approx(r.goal_point, abs=0.005)
    # compact: the snapshots are a few KB of the line
    added = len(json.dumps({AGENT_MAP_KEY: rec.extra[AGENT_MAP_KEY]}, separators=(",", ":")))
    assert added < 12_000 and added < len(line)
    assert loaded.extra["final_reason"] == seen[-1][1].reason


@pytest.mark.egl
@pytest.mark.slow
def test_report_draws_the_agent_map_beside_the_ground_truth(tmp_path: Path, eval_episodes) -> None:
    import imageio.v2 as imageio

    from semnav.eval.pictures import draw_topdowns

    out = tmp_path / "run"
    cfg = RunConfig(sim=replace(SMALL.sim, max_steps=25))  # the oracle's moves, cut short: failures
    run_eval(plan(out, eval_episodes[:2], agents=("mapping", "oracle"), cfg=cfg))
    rows = {(d["agent"], d["episode_id"]): d for d in lines(out)}
    assert all(AGENT_MAP_KEY in d["extra"] for (a, _), d in rows.items() if a == "mapping")
    assert not any(AGENT_MAP_KEY in d["extra"] for (a, _), d in rows.items() if a == "oracle")  # no map, none kept
    failed = [k for k, d in rows.items() if not d["success"]]
    assert any(a == "mapping" for a, _ in failed), rows
    pngs = draw_topdowns(out, 2)
    by_agent: dict[str, list[Path]] = {}
    for p in pngs:
        by_agent.setdefault(p.parent.name, []).append(p)
    mp = [p for p in by_agent["mapping"] if not p.stem.endswith("_success")]
    assert mp
    for p in mp:
        img = imageio.imread(p)[..., :3]
        # ground truth + one or two agent-map panels: the unknown-grey background of the agent's map is there
        grey = np.all(np.abs(img.astype(int) - 199) <= 1, axis=-1)
        assert grey.sum() > 1000, (p, img.shape)
        panel_cols = np.nonzero(grey.sum(axis=0) > 40)[0]  # the agent map's axes (text antialiasing aside)
        assert panel_cols.size > 100 and panel_cols.min() > 0.4 * img.shape[1]  # right of the ground truth
    # the oracle's failures (no map in its records) get the ground truth alone
    for p in by_agent.get("oracle", []):
        img = imageio.imread(p)[..., :3]
        assert not (np.all(np.abs(img.astype(int) - 199) <= 1, axis=-1).sum(axis=0) > 40).any()
