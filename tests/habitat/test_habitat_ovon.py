"""HM3D-OVON-style string goals in habitat-lab (issue 29, item 5): `export-habitat-dataset --format ovon` writes
open-vocabulary episodes whose goals are category strings; habitat.Env reads them as OVON-v1 (registered by
semnav.envs.habitat), HabitatAgent gives the agent the string, and habitat's success and SPL equal ours."""

from __future__ import annotations

from pathlib import Path

import pytest
from tests.habitat.conftest import HABITAT_LAB

pytestmark = pytest.mark.skipif(not HABITAT_LAB, reason="habitat-lab is not installed here (make test runs these "
                                "tests in .venv-habitat, built with habitat-lab's own pins)")


def _export(out: Path) -> Path:
    from semnav.cli import main

    argv = ["export-habitat-dataset", "--out", str(out), "--houses", "procedural", "--episodes", "4", "--seed", "2",
            "--split", "ovon-val-synonym", "--format", "ovon", "--set", "sim.width=96", "--set", "sim.height=72",
            "--set", "sim.max_steps=120"]
    assert main(argv) == 0
    return out / "objectnav_semnav.yaml"


@pytest.mark.egl
@pytest.mark.slow
def test_ovon_string_goals_through_habitat_env_and_habitat_agent(tmp_path: Path) -> None:
    import habitat
    from semnav.agents import make_agent
    from semnav.datasets.habitat.objectnav import episode_specs
    from semnav.envs.habitat.agent import HabitatAgent
    from semnav.envs.habitat.embodiment import sim_config_from_habitat
    from semnav.envs.habitat.env import habitat_config, load_episodes
    from semnav.eval.runner import run_episode
    from semnav.outcomes.metrics import spl
    from semnav.sim.env import ObjectNavEnv
    from semnav.sim.houses import ProceduralHouses

    cfg_path = _export(tmp_path / "ovon")
    cfg = habitat_config(cfg_path)
    dataset, specs = load_episodes(cfg)
    assert type(dataset).__name__ == "OVONDatasetV1"
    words = sorted({str(ep.object_category) for ep in dataset.episodes})
    assert dataset.category_to_task_category_id == {w: i for i, w in enumerate(words)}
    assert all(s.target_name and s.target_name in words for s in specs)  # "couch", "tv", ...
    assert all(s.object_category != s.target_name for s in specs)  # our world category beside the words
    assert specs == episode_specs(tmp_path / "ovon" / "objectnav" / "ovon-val-synonym" / "ovon-val-synonym.json.gz")

    env = habitat.Env(cfg, dataset)
    measured: dict[str, tuple[str, bool, float]] = {}
    try:
        agent = HabitatAgent("oracle", config=cfg, categories=env._dataset, privileged=lambda: env.sim.semnav_info)
        by_id = {s.episode_id: s for s in specs}
        for ep in list(env.episodes):  # habitat's own order
            spec = by_id[ep.info["semnav_episode_id"]]
            env.current_episode = ep
            obs = env.reset()
            agent.reset()
            while not env.episode_over:
                obs = env.step(agent.act(obs))
            m = env.get_metrics()
            measured[spec.episode_id] = (str(agent.target), bool(m["success"]), float(m["spl"]))
    finally:
        env.close()
    sim = sim_config_from_habitat(cfg)
    with ObjectNavEnv(ProceduralHouses(), sim) as ours:
        for spec in specs:
            rec = run_episode(ours, make_agent("oracle", sim.embodiment), spec, "oracle")
            target, success, hab_spl = measured[spec.episode_id]
            assert target == spec.target_name  # the agent was given the string
            assert success == rec.success and abs(hab_spl - spl(rec)) <= 1e-6, spec.episode_id
    assert any(s for _, s, _ in measured.values())
