"""Agent CPU time per step with and without pose correction (``agent.localization``), issue 27.

Run: ``.venv/bin/python benchmarks/bench_localization.py [--episodes 2] [--seed 0] [--noise robot-drift]``
(prints JSON). The SemNav agent acts on the same procedural episodes at 320 x 240 under ``sim.noise``,
once with ``localization=odometry`` and once with ``scan_match``; each ``act()`` is timed with
``time.thread_time`` (CPU seconds of the agent's thread, so the load of other processes does not count;
the stand-in scorer and detector run in that thread). Reported: mean and median CPU ms per step, and for
``scan_match`` the matcher's own share (``extra.localization.cpu_ms_per_step``).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from dataclasses import replace
from typing import Any

from semnav.agents import make_agent
from semnav.datatypes import Observation
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import SamplerConfig, sample_episodes
from semnav.sim.houses import ProceduralHouses
from semnav.sim.noise import NoiseConfig
from semnav.sim.wrappers import PrivilegedInfo


def run(localization: str, episodes: int, seed: int, noise: str) -> dict[str, Any]:
    """CPU ms per step of the agent over the episodes."""
    cfg = replace(SimConfig(), width=320, height=240, noise=NoiseConfig.preset_named(noise))
    houses = ProceduralHouses.for_agent(cfg.agent_radius)
    specs = sample_episodes(houses, episodes, seed, SamplerConfig(), cfg.occupancy, cfg.camera_height,
                            cfg.success_distance, cfg.visibility)
    env = ObjectNavEnv(houses, cfg)
    agent = make_agent("semnav", cfg.embodiment, {"localization": localization})
    penv = PrivilegedInfo(env, agent.privileged)
    per_step: list[float] = []
    matcher = []
    for spec in specs:
        obs, _ = penv.reset(options={"episode": spec})
        agent.reset(spec.object_category)
        done = False
        while not done:
            t0 = time.thread_time()
            action, _ = agent.act(Observation.from_dict(obs), penv.privileged)
            per_step.append(1000.0 * (time.thread_time() - t0))
            obs, _, term, trunc, _ = penv.step(action)
            done = term or trunc
        loc = agent.episode_facts().get("localization")
        if loc:
            matcher.append(loc["cpu_ms_per_step"])
    env.close()
    out = {"steps": len(per_step), "cpu_ms_mean": round(statistics.fmean(per_step), 2),
           "cpu_ms_median": round(statistics.median(per_step), 2)}
    if matcher:
        out["matcher_cpu_ms_per_step"] = round(statistics.fmean(matcher), 2)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--noise", default="robot-drift")
    a = p.parse_args(argv)
    res = {loc: run(loc, a.episodes, a.seed, a.noise) for loc in ("odometry", "scan_match")}
    res["machine"] = {"python": platform.python_version(), "cpu": platform.processor() or platform.machine()}
    json.dump(res, sys.stdout, indent=2)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
