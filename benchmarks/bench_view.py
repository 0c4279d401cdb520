"""Step-time cost of the live view (``--view-save``): prints one JSON line.

Usage::

    .venv/bin/python benchmarks/bench_view.py [--episodes 2] [--width 320] [--height 240] [--agent semnav]
                                              [--max-steps 500] [--repeat 2]

The same episodes run with no hook and with :class:`semnav.viz.live_view.EpisodeView` writing to a
temporary ``.rrd`` file, alternately (``--repeat`` rounds; the machine is shared, so the best round of
each is kept). Reported per step: wall milliseconds without and with the view, the milliseconds spent
inside the view's hook (it copies the images; a thread of the view and the SDK's own threads log and write,
which the wall time, waiting for them at the end, catches),
the relative cost, the same in CPU seconds of the process (all its threads; less sensitive to a
loaded machine than wall time), and the recording's bytes per step. Records are checked to be equal (timings aside).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from semnav.agents import make_agent
from semnav.eval.runner import TIMING_KEYS, run_episode
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import sample_episodes
from semnav.sim.houses import ProceduralHouses
from semnav.viz.live_view import EpisodeView, ViewStream, ViewTarget


class Timed:
    """A step hook around another that adds up the seconds spent in it."""

    def __init__(self, hook: Any) -> None:
        self.hook = hook
        self.seconds = 0.0

    def __call__(self, *args: Any) -> None:
        t0 = time.perf_counter()
        self.hook(*args)
        self.seconds += time.perf_counter() - t0


def _plain(rec: Any) -> dict[str, Any]:
    d = rec.to_json()
    d["extra"] = {k: v for k, v in d["extra"].items() if k not in TIMING_KEYS}
    return d


def bench_view(episodes: int = 2, width: int = 320, height: int = 240, agent_name: str = "semnav",
               max_steps: int = 500, repeat: int = 2, seed: int = 0) -> dict[str, Any]:
    """Run the episodes without and with the view; the figures as a dict."""
    sim = replace(SimConfig(), width=width, height=height, max_steps=max_steps)
    houses = ProceduralHouses()
    specs = sample_episodes(houses, episodes, seed, occupancy=sim.occupancy, camera_height=sim.camera_height)
    env = ObjectNavEnv(houses, sim)
    best = {k: float("inf") for k in ("plain", "view", "hook", "cpu_plain", "cpu_view")}
    steps, size = 0, 0
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for r in range(repeat):
                agent = make_agent(agent_name, sim.embodiment, {})
                t0, c0 = time.perf_counter(), time.process_time()
                plain = [run_episode(env, agent, s, agent_name, seed=0) for s in specs]
                best["plain"] = min(best["plain"], time.perf_counter() - t0)
                best["cpu_plain"] = min(best["cpu_plain"], time.process_time() - c0)
                rrd = Path(tmp) / f"bench{r}.rrd"
                stream = ViewStream(ViewTarget(save=rrd))
                hooks = [Timed(EpisodeView(stream, agent_name, s.episode_id, s.object_category,
                                           (s.start_position[0], s.start_position[1], s.start_yaw), env.camera))
                         for s in specs]
                agent = make_agent(agent_name, sim.embodiment, {})
                t0, c0 = time.perf_counter(), time.process_time()
                viewed = [run_episode(env, agent, s, agent_name, on_step=h, seed=0) for s, h in zip(specs, hooks)]
                stream.close()  # waits for the view's thread: its time counts
                best["view"] = min(best["view"], time.perf_counter() - t0)
                best["cpu_view"] = min(best["cpu_view"], time.process_time() - c0)
                best["hook"] = min(best["hook"], sum(h.seconds for h in hooks))
                if [_plain(x) for x in viewed] != [_plain(x) for x in plain]:
                    raise AssertionError("the view changed a record")
                steps = sum(x.steps + 1 for x in plain)  # observations: the first one too
                size = rrd.stat().st_size
    finally:
        env.close()
    ms = {k: 1000.0 * v / steps for k, v in best.items()}
    return {"size": [width, height], "agent": agent_name, "episodes": episodes, "observations": steps,
            "ms_per_step_plain": round(ms["plain"], 2), "ms_per_step_view": round(ms["view"], 2),
            "ms_per_step_in_hook": round(ms["hook"], 2),
            "cost_pct": round(100.0 * (ms["view"] - ms["plain"]) / ms["plain"], 1),
            "cpu_ms_per_step_plain": round(ms["cpu_plain"], 2), "cpu_ms_per_step_view": round(ms["cpu_view"], 2),
            "cpu_cost_pct": round(100.0 * (ms["cpu_view"] - ms["cpu_plain"]) / ms["cpu_plain"], 1),
            "rrd_kb_per_step": round(size / 1024 / steps, 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--agent", default="semnav")
    ap.add_argument("--max-steps", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    print(json.dumps(bench_view(args.episodes, args.width, args.height, args.agent, args.max_steps, args.repeat)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
