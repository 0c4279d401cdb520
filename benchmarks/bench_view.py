"""Step-time cost of the live view (``--view-save``): prints one JSON line.

Usage::

    semnav bench view [--episodes 2] [--width 320] [--height 240] [--agent semnav] [--max-steps 500]
                      [--repeat 3] [--batch-steps 8]

The same episodes run with no hook and with :class:`semnav.viz.live_view.EpisodeView` writing to a
temporary ``.rrd`` file, alternately (``--repeat`` rounds, each a run without then a run with the view).
Reported per step (per observation, the first one included):

* ``cpu_ms_per_step_plain`` / ``_view``: CPU milliseconds of the process (all its threads: the run, the
  view's thread, Rerun's encoding and writing threads), best round of each; ``cpu_cost_pct``: the relative
  cost of the view from those; ``cpu_cost_pct_rounds``: the same within each round (view run against the
  plain run just before it), whose median ``cpu_cost_pct_median`` moves less with the machine's load;
* ``view_thread_cpu_ms_per_step`` (best round): CPU of the view's own thread (``time.thread_time``):
  turning each step into rows and handing batches to Rerun; ``hook_cpu_ms_per_step``: CPU of the step
  hook on the run's thread (it copies the images); ``view_thread_cpu_pct``: the two against the plain step;
* ``ms_per_step_plain`` / ``_view``, ``cost_pct``, ``cost_pct_rounds``, ``cost_pct_median``: the same in wall
  time (waiting for the view's thread at the end included); sensitive to other work on the machine;
* ``load_avg``: the machine's 1-minute load average before and after (wall figures mean little when it
  exceeds the cores);
* ``rrd_kb_per_step``: the recording's size.

Records are checked to be equal with and without the view (timings aside): the run fails otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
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
from semnav.viz.live_view import BATCH_STEPS, EpisodeView, ViewStream, ViewTarget


class Timed:
    """A step hook around another that adds up the wall and CPU seconds (of the calling thread) spent in it."""

    def __init__(self, hook: Any) -> None:
        self.hook = hook
        self.seconds = 0.0
        self.cpu = 0.0

    def __call__(self, *args: Any) -> None:
        t0, c0 = time.perf_counter(), time.thread_time()
        self.hook(*args)
        self.seconds += time.perf_counter() - t0
        self.cpu += time.thread_time() - c0


def _plain(rec: Any) -> dict[str, Any]:
    d = rec.to_json()
    d["extra"] = {k: v for k, v in d["extra"].items() if k not in TIMING_KEYS}
    return d


def _task_cpu(tids: set[str] | None = None) -> dict[str, float]:
    """CPU seconds (user + system) of this process's threads by thread id (Linux ``/proc``; {} elsewhere)."""
    if not os.path.isdir("/proc/self/task"):
        return {}
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for tid in os.listdir("/proc/self/task") if tids is None else tids:
        try:
            fields = Path(f"/proc/self/task/{tid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:  # the thread ended
            continue
        out[tid] = (int(fields[11]) + int(fields[12])) / tick
    return out


class MeasuredStream(ViewStream):
    """A :class:`ViewStream` that also measures the CPU of the threads Rerun started for it (they encode,
    compress and write; read once all is written, before they end): :attr:`sdk_cpu_seconds`."""

    def __init__(self, target: ViewTarget) -> None:
        self.before = set(_task_cpu())
        super().__init__(target)
        self.sdk_cpu_seconds = float("nan")

    def close(self) -> None:
        self.queue.put(None)  # what super().close() does first: the view's thread ends, all is written
        self.thread.join()
        self.stream.flush()
        new = _task_cpu(set(_task_cpu()) - self.before - {str(self.thread.native_id)})
        self.sdk_cpu_seconds = sum(new.values()) if new else float("nan")
        super().close()


def _load() -> float:
    return round(os.getloadavg()[0], 1) if hasattr(os, "getloadavg") else float("nan")


def _round(env: Any, sim: SimConfig, specs: list[Any], agent_name: str, rrd: Path, batch_steps: int) -> dict[str, Any]:
    """One plain run then one viewed run of ``specs``: seconds of each, and the records of both."""
    agent = make_agent(agent_name, sim.embodiment, {})
    t0, c0, m0 = time.perf_counter(), time.process_time(), time.thread_time()
    plain = [run_episode(env, agent, s, agent_name, seed=0) for s in specs]
    out: dict[str, Any] = {"plain": time.perf_counter() - t0, "cpu_plain": time.process_time() - c0,
                           "main_plain": time.thread_time() - m0}
    agent = make_agent(agent_name, sim.embodiment, {})
    t0, c0, m0 = time.perf_counter(), time.process_time(), time.thread_time()
    stream = MeasuredStream(ViewTarget(save=rrd, batch_steps=batch_steps))
    hooks = [Timed(EpisodeView(stream, agent_name, s.episode_id, s.object_category,
                               (s.start_position[0], s.start_position[1], s.start_yaw), env.camera)) for s in specs]
    viewed = [run_episode(env, agent, s, agent_name, on_step=h, seed=0) for s, h in zip(specs, hooks)]
    stream.close()  # waits for the view's thread: its time counts
    out.update(view=time.perf_counter() - t0, cpu_view=time.process_time() - c0, main_view=time.thread_time() - m0,
               thread=stream.cpu_seconds, sdk=stream.sdk_cpu_seconds,
               hook=sum(h.seconds for h in hooks), hook_cpu=sum(h.cpu for h in hooks))
    if [_plain(x) for x in viewed] != [_plain(x) for x in plain]:
        raise AssertionError("the view changed a record")
    out["steps"] = sum(x.steps + 1 for x in plain)  # observations: the first one too
    out["size"] = rrd.stat().st_size
    return out


def _pct(a: float, b: float) -> float:
    return round(100.0 * (a - b) / b, 1)


def bench_view(episodes: int = 2, width: int = 320, height: int = 240, agent_name: str = "semnav",
               max_steps: int = 500, repeat: int = 3, seed: int = 0, batch_steps: int = BATCH_STEPS) -> dict[str, Any]:
    """Run the episodes without and with the view, ``repeat`` rounds; the figures as a dict."""
    sim = replace(SimConfig(), width=width, height=height, max_steps=max_steps)
    houses = ProceduralHouses()
    specs = sample_episodes(houses, episodes, seed, occupancy=sim.occupancy, camera_height=sim.camera_height)
    env = ObjectNavEnv(houses, sim)
    load0 = _load()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            rounds = [_round(env, sim, specs, agent_name, Path(tmp) / f"bench{r}.rrd", batch_steps) for r in range(repeat)]
    finally:
        env.close()
    return _figures(rounds, {"size": [width, height], "agent": agent_name, "episodes": episodes,
                             "observations": rounds[0]["steps"], "batch_steps": batch_steps, "rounds": repeat,
                             "load_avg": [load0, _load()]})


def _figures(rounds: list[dict[str, Any]], head: dict[str, Any]) -> dict[str, Any]:
    """The reported figures of the rounds (see the module docstring), after ``head``."""
    steps = rounds[0]["steps"]
    for r in rounds:  # what the view itself uses: its thread, its hook on the run's thread, Rerun's threads
        r["own"] = r["thread"] + r["hook_cpu"] + (0.0 if math.isnan(r["sdk"]) else r["sdk"])
    keys = ("plain", "view", "cpu_plain", "cpu_view", "main_plain", "main_view", "thread", "sdk", "hook", "hook_cpu", "own")
    ms = {k: 1000.0 * min(r[k] for r in rounds) / steps for k in keys}
    cpu_rounds = [_pct(r["cpu_view"], r["cpu_plain"]) for r in rounds]
    own_rounds = [round(100.0 * r["own"] / r["cpu_plain"], 1) for r in rounds]
    wall_rounds = [_pct(r["view"], r["plain"]) for r in rounds]
    return {**head,
            "cpu_ms_per_step_plain": round(ms["cpu_plain"], 2), "cpu_ms_per_step_view": round(ms["cpu_view"], 2),
            "cpu_cost_pct": _pct(ms["cpu_view"], ms["cpu_plain"]), "cpu_cost_pct_rounds": cpu_rounds,
            "cpu_cost_pct_median": statistics.median(cpu_rounds),
            "view_cpu_ms_per_step": {"thread": round(ms["thread"], 2), "hook": round(ms["hook_cpu"], 2),
                                     "rerun_threads": round(ms["sdk"], 2), "total": round(ms["own"], 2)},
            "view_cpu_pct": round(100.0 * ms["own"] / ms["cpu_plain"], 1), "view_cpu_pct_rounds": own_rounds,
            "view_cpu_pct_median": statistics.median(own_rounds),
            "main_thread_cpu_ms_per_step": [round(ms["main_plain"], 2), round(ms["main_view"], 2)],
            "ms_per_step_plain": round(ms["plain"], 2), "ms_per_step_view": round(ms["view"], 2),
            "ms_per_step_in_hook": round(ms["hook"], 2),
            "cost_pct": _pct(ms["view"], ms["plain"]), "cost_pct_rounds": wall_rounds,
            "cost_pct_median": statistics.median(wall_rounds),
            "rrd_kb_per_step": round(rounds[-1]["size"] / 1024 / steps, 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--agent", default="semnav")
    ap.add_argument("--max-steps", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=3, help="rounds (a plain run, then a viewed run)")
    ap.add_argument("--batch-steps", type=int, default=BATCH_STEPS, help="the view's --view-batch")
    args = ap.parse_args(argv)
    print(json.dumps(bench_view(args.episodes, args.width, args.height, args.agent, args.max_steps, args.repeat,
                                batch_steps=args.batch_steps)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
