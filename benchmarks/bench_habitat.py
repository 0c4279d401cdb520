"""Time per episode through habitat.Env (Semnav-v0 + HabitatAgent) against our own runner, same episodes.

Run in an environment with habitat-lab (``make test`` builds ``.venv-habitat``):
``.venv-habitat/bin/semnav bench habitat --episodes 10`` (prints JSON lines). Without habitat-sim, pass
``--standins``: the test stand-ins of habitat-sim's compiled modules (``tests/habitat/standins.py``) let
habitat-lab import; Semnav-v0 uses none of habitat-sim's code.

Both paths run the same agent on the same exported episodes; the figures are wall seconds per episode and
milliseconds per step (agent included), and the ratio habitat / ours.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--agent", default="semnav")
    p.add_argument("--houses", default="procedural")
    p.add_argument("--asset-sizes", default=None)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="sim.* settings of the export")
    p.add_argument("--standins", action="store_true", help="install habitat-sim stand-ins (no habitat-sim here)")
    a = p.parse_args(argv)
    if a.standins:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from tests.habitat.standins import install

        install()
    import habitat
    from semnav.agents import make_agent
    from semnav.cli.common import run_config
    from semnav.datasets.habitat.objectnav import episode_specs, export_dataset
    from semnav.datasets.sources import house_source
    from semnav.envs.habitat.agent import HabitatAgent
    from semnav.envs.habitat.embodiment import sim_config_from_habitat
    from semnav.envs.habitat.env import habitat_config
    from semnav.eval.runner import run_episode
    from semnav.sim.env import ObjectNavEnv
    from semnav.sim.episodes import sample_episodes

    cfg0 = run_config(a.set)
    houses, ident = house_source(a.houses, a.asset_sizes, cfg0.procedural)
    eps = sample_episodes(houses, a.episodes, a.seed, cfg0.sampler, cfg0.sim.occupancy, cfg0.sim.camera_height,
                          cfg0.sim.success_distance)
    with tempfile.TemporaryDirectory() as tmp:
        path = export_dataset(houses, ident, eps, tmp, cfg0.sim)
        cfg = habitat_config(path)
        sim = sim_config_from_habitat(cfg)
        specs = episode_specs(Path(tmp) / "objectnav" / "val" / "val.json.gz")
        steps_h = steps_o = 0
        env = habitat.Env(cfg)
        agent = HabitatAgent(a.agent, config=cfg, categories=env._dataset, privileged=lambda: env.sim.semnav_info)
        t0 = time.perf_counter()
        for ep in list(env.episodes):
            env.current_episode = ep
            obs = env.reset()
            agent.reset()
            while not env.episode_over:
                obs = env.step(agent.act(obs))
                steps_h += 1
        t_h = time.perf_counter() - t0
        env.close()
        with ObjectNavEnv(houses, sim) as ours:
            t0 = time.perf_counter()
            for spec in specs:
                steps_o += run_episode(ours, make_agent(a.agent, sim.embodiment), spec, a.agent).steps
            t_o = time.perf_counter() - t0
    n = len(specs)
    rows = [
        {"bench": "habitat_env", "episodes": n, "steps": steps_h, "s_per_episode": round(t_h / n, 3),
         "ms_per_step": round(1000 * t_h / max(1, steps_h), 2)},
        {"bench": "our_runner", "episodes": n, "steps": steps_o, "s_per_episode": round(t_o / n, 3),
         "ms_per_step": round(1000 * t_o / max(1, steps_o), 2)},
        {"bench": "habitat_over_ours", "ratio": round(t_h / t_o, 3), "image": f"{sim.width}x{sim.height}",
         "python": platform.python_version(), "habitat_lab": habitat.__version__},
    ]
    for r in rows:
        print(json.dumps(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
