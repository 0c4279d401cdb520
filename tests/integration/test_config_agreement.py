"""Values that must agree are one setting (issue 25): the success distance and the robot's radius.

Both tests drive only public entry points (``semnav eval``, ``semnav show-house``, :class:`ObjectNavEnv`),
so they run unchanged against older checkouts: on 1d1c90c both fail (the sampler kept its own success
distance, and procedural houses were always generated for the default radius).
"""

from __future__ import annotations

import json
from pathlib import Path

from semnav.cli import main
from semnav.config import from_mapping
from semnav.datatypes import Action
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import load_episodes
from semnav.sim.house import House

TINY = ["--set", "sim.width=32", "--set", "sim.height=24", "--set", "sim.max_steps=3"]


def test_eval_samples_episodes_for_the_success_distance_it_scores(tmp_path: Path) -> None:
    """``--set sim.success_distance=1.5``: every start's geodesic distance is measured to the 1.5 m view
    points the run scores against (the env's distance to goal before any move), not to 1 m ones."""
    out = tmp_path / "run"
    assert main(["eval", "--agent", "oracle", "--episodes", "3", "--seed", "0", "--out", str(out), "--quiet",
                 "--set", "sim.success_distance=1.5", *TINY]) == 0
    run = json.loads((out / "config.json").read_text(encoding="utf-8"))["run"]
    sim = from_mapping(SimConfig, run["sim"], "sim")
    assert sim.success_distance == 1.5
    env = ObjectNavEnv(config=sim)
    episodes = load_episodes(out / "episodes.json.gz")
    assert len(episodes) == 3
    for spec in episodes:
        env.reset(options={"episode": spec})
        info = env.step(Action.TURN_LEFT)[4]  # no move: the distance from the start
        assert info["distance_to_goal"] == spec.geodesic_distance, spec.episode_id


def _door_widths(house: House) -> list[float]:
    return sorted(round(o.end - o.start, 6) for w in house.walls for o in w.openings if o.kind == "door")


def test_generated_houses_are_made_for_the_agent_radius() -> None:
    """``sim.agent_radius=0.25``: the env's procedural houses have doors sized for the wider robot."""
    default = ObjectNavEnv(config=SimConfig(width=32, height=24)).houses.get("proc-0")
    wide = ObjectNavEnv(config=SimConfig(width=32, height=24, agent_radius=0.25)).houses.get("proc-0")
    d, w = _door_widths(default), _door_widths(wide)
    assert d and len(w) == len(d)
    assert all(0.9 <= x <= 1.0 for x in d)
    assert all(b > a for a, b in zip(d, w)), (d, w)  # each door 2 x 0.07 m wider


def test_show_house_draws_the_houses_of_the_agent_radius(tmp_path: Path) -> None:
    """The command line's procedural source (``--houses procedural``) is generated for ``sim.agent_radius``."""
    pictures = {}
    for radius in ("0.18", "0.25"):
        out = tmp_path / radius
        assert main(["show-house", "--houses", "procedural", "--limit", "1", "--out", str(out),
                     "--set", f"sim.agent_radius={radius}"]) == 0
        (png,) = sorted(out.glob("*.png"))
        pictures[radius] = png.read_bytes()
    assert pictures["0.18"] != pictures["0.25"]


def test_a_run_folder_rebuilds_the_houses_of_its_radius() -> None:
    """Pictures of a finished run (``semnav report --topdown``) rebuild its procedural houses with the run's
    generator settings, its ``sim.agent_radius`` included."""
    from semnav.datasets.sources import house_source_from_identity
    from semnav.sim.procedural import ProceduralConfig

    ident = {"houses": "procedural", "asset_sizes": None}
    default = house_source_from_identity(ident).get("proc-0")
    wide = house_source_from_identity(ident, ProceduralConfig(agent_radius=0.25)).get("proc-0")
    assert all(b > a for a, b in zip(_door_widths(default), _door_widths(wide)))
