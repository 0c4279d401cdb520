"""Mapping timings: the whole per-step map update (obstacles + explored + value map + frontiers).

Run: ``.venv/bin/python benchmarks/bench_mapping.py [--source sim|synthetic] [--seed N]`` (prints
JSON). The update runs on every step of one episode; steps ``measure_from`` .. ``measure_to``
(default 200-300, when the map has reached a realistic size) are timed, on one CPU core (the
process is pinned to one core and OpenCV to one thread).

Sources of observations (640 x 480 depth, Habitat conventions):

* ``sim``: the embedded simulator (:class:`semnav.sim.env.ObjectNavEnv`), a procedural house of
  150-200 m^2 toured along ground-truth shortest paths to random goals (:class:`HouseTour`);
* ``synthetic``: :func:`tests.synthetic.grid_house` (a 19.5 m square house of 3 x 3 rooms with doors
  and furniture; a test fixture of the source checkout) with ray-cast depth, an agent spinning once
  then walking its ring.

``bench_mapping(frames)`` takes any iterable of :class:`~semnav.datatypes.Observation`, so other
episode sources can be fed in. Bar: median <= 15 ms per step on one core, aim 10 ms.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from collections.abc import Generator, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from semnav.datatypes import Action, CameraSpec, Observation
from semnav.errors import RendererUnavailable
from semnav.mapping import EpisodeMap, MapConfig

BAR_MS = 15.0
AIM_MS = 10.0


def pin_to_one_core() -> None:
    """Run this process on one CPU core with single-threaded OpenCV (best effort)."""
    import cv2

    cv2.setNumThreads(1)
    if hasattr(os, "sched_setaffinity"):
        cores = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cores[-1]})


def bench_mapping(
    frames: Iterable[Observation],
    camera: CameraSpec,
    config: MapConfig | None = None,
    measure_from: int = 200,
    measure_to: int = 300,
    score_every: int = 1,
) -> dict[str, Any]:
    """Time :meth:`EpisodeMap.update` on every frame; report steps ``[measure_from, measure_to)``.

    Args:
        frames: one episode's observations, in order (consumed lazily).
        camera: the camera that produced them.
        config: map options (defaults if None).
        measure_from: first timed step (0-based).
        measure_to: one past the last timed step.
        score_every: fuse a score into the value map every this many steps (1 = every step,
            as when the scorer runs on each view; 0 = never).

    Returns:
        ``median_ms``, ``mean_ms``, ``p90_ms``, ``max_ms`` over the timed steps, ``steps_timed``,
        and the map's size at the end (``map_cells``, ``map_m``, ``explored_m2``, ``frontiers``).
    """
    m = EpisodeMap(camera, config)
    rng = np.random.default_rng(0)
    times: list[float] = []
    n = 0
    for i, obs in enumerate(frames):
        if i >= measure_to:
            break
        score = float(rng.uniform()) if score_every and i % score_every == 0 else None
        t0 = time.perf_counter()
        m.update(obs, score)
        dt = time.perf_counter() - t0
        if i >= measure_from:
            times.append(dt)
        n = i + 1
    if not times:
        raise ValueError(f"the episode has {n} frames, fewer than measure_from={measure_from} + 1")
    ms = np.array(times) * 1e3
    res = m.frame.res
    return {
        "median_ms": round(float(np.median(ms)), 3),
        "mean_ms": round(float(ms.mean()), 3),
        "p90_ms": round(float(np.percentile(ms, 90)), 3),
        "max_ms": round(float(ms.max()), 3),
        "steps_timed": int(ms.size),
        "timed_steps": [measure_from, measure_from + int(ms.size)],
        "map_cells": list(m.frame.shape),
        "map_m": [round(m.frame.rows * res, 2), round(m.frame.cols * res, 2)],
        "explored_m2": round(float(m.explored.sum()) * res * res, 1),
        "frontiers": len(m.frontiers),
        "depth_stride": m.config.depth_stride,
        "image": [camera.height, camera.width],
    }


def synthetic_episode(steps: int = 300, camera: CameraSpec | None = None, seed: int = 0) -> Iterator[Observation]:
    """Observations of a walk around :func:`tests.synthetic.grid_house` (ray-cast depth, exact poses)."""
    root = str(Path(__file__).resolve().parents[1])  # the checkout, whose tests/ holds the fixture
    if root not in sys.path:
        sys.path.append(root)
    from tests.synthetic import grid_house, loop_poses, make_observation, render_depth

    cam = camera or CameraSpec()
    scene = grid_house(seed=seed)
    for pose in loop_poses(steps):
        yield make_observation(render_depth(scene, cam, pose), pose)


class HouseTour:
    """Benchmark driver: tours a simulator house along ground-truth shortest paths.

    Not an agent (it reads the simulator's occupancy grid and world pose): it only carries the
    camera through the house the way an exploring agent would, so that the map being timed grows
    to the house's size. It picks a random navigable goal at least ``min_goal_m`` away in the
    largest navigable component, runs fast marching from the goal, and each step either moves
    forward (when the 0.25 m step is free and descends the distance field the most among the 12
    reachable headings) or turns 30 deg towards that heading.

    Args:
        grid: the simulator's :class:`~semnav.sim.occupancy.OccupancyGrid`.
        seed: goal sampling seed.
        min_goal_m: least straight-line distance to a new goal, metres.
    """

    def __init__(self, grid: Any, seed: int = 0, min_goal_m: float = 4.0) -> None:
        self.grid = grid
        self.rng = np.random.default_rng(seed)
        self.min_goal_m = min_goal_m
        self._cells = np.argwhere(grid.largest_component())
        self._dist: np.ndarray | None = None

    def _new_goal(self, xy: np.ndarray) -> None:
        import skfmm

        pts = self.grid.to_world(self._cells)
        far = np.flatnonzero(np.hypot(*(pts - xy).T) >= self.min_goal_m)
        pick = self._cells[self.rng.choice(far) if far.size else self.rng.integers(len(self._cells))]
        phi = np.ones(self.grid.shape)
        phi[tuple(pick)] = -1.0
        d = skfmm.distance(np.ma.MaskedArray(phi, ~self.grid.navigable), dx=self.grid.resolution)
        self._dist = np.ma.filled(d, np.inf)

    def _d(self, xy: np.ndarray) -> float:
        assert self._dist is not None
        c = self.grid.to_cell(xy)
        if not self.grid.inside(c):
            return math.inf
        return float(self._dist[c[0], c[1]])

    def act(self, pose: Any, step_m: float = 0.25, turn_deg: float = 30.0) -> Action:
        """The next action from the world pose (:class:`~semnav.datatypes.Pose2D`)."""
        xy = pose.xy
        if self._dist is None or self._d(xy) < 0.5 or not math.isfinite(self._d(xy)):
            self._new_goal(xy)
        turn = math.radians(turn_deg)
        best_k, best_d = 0, math.inf
        for k in range(-5, 7):  # the 12 headings reachable by turning
            yaw = pose.yaw + k * turn
            nxt = xy + step_m * np.array([math.cos(yaw), math.sin(yaw)])
            if self.grid.segment_free(xy, nxt):
                d = self._d(nxt)
                if d < best_d - 1e-9 or (abs(d - best_d) <= 1e-9 and abs(k) < abs(best_k)):
                    best_k, best_d = k, d
        if not math.isfinite(best_d):
            return Action.TURN_LEFT
        if best_k == 0:
            return Action.MOVE_FORWARD
        return Action.TURN_LEFT if best_k > 0 else Action.TURN_RIGHT


def sim_episode(steps: int = 300, seed: int = 0) -> tuple[CameraSpec, Generator[Observation, None, None]]:
    """The embedded simulator's camera and one episode's observations along a house tour.

    The house is procedural with 7-10 rooms and 150-200 m^2 of floor (the simulator's default
    range reaches down to 30 m^2). The agent first turns once around in place (as agents do at
    the start), then :class:`HouseTour` drives. The episode runs for ``steps`` observations (the
    step limit is raised if needed).
    """
    from semnav.sim.env import ObjectNavEnv, SimConfig
    from semnav.sim.houses import ProceduralHouses
    from semnav.sim.procedural import ProceduralConfig

    cfg = SimConfig(max_steps=max(steps + 1, SimConfig().max_steps))
    houses = ProceduralHouses(ProceduralConfig(min_rooms=7, min_area=150.0, max_area=200.0))
    env = ObjectNavEnv(houses, config=cfg)

    def run() -> Generator[Observation, None, None]:
        with env:
            raw, info = env.reset(seed=seed)
            tour = HouseTour(env.task_for(info["episode"]).grid, seed)
            spin = round(360.0 / cfg.turn_deg)
            for i in range(steps):
                yield Observation.from_dict(raw)
                if i == steps - 1:
                    return
                action = Action.TURN_LEFT if i < spin else tour.act(info["pose"], cfg.forward_step, cfg.turn_deg)
                raw, _, term, trunc, info = env.step(action)
                if term or trunc:
                    return

    return env.camera, run()


def main(argv: list[str] | None = None) -> int:
    """Print the benchmark as one JSON object."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", choices=["sim", "synthetic"], default="sim")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--measure-from", type=int, default=200)
    ap.add_argument("--measure-to", type=int, default=300)
    args = ap.parse_args(argv)
    pin_to_one_core()
    steps = args.measure_to
    source, note = args.source, ""
    out: dict[str, Any] | None = None
    if source == "sim":
        try:
            camera, frames = sim_episode(steps, args.seed)
            try:
                out = bench_mapping(frames, camera, measure_from=args.measure_from, measure_to=steps)
            finally:
                frames.close()
        except (ImportError, RendererUnavailable) as e:  # no simulator here: say so, use synthetic
            source, note = "synthetic", f"sim unavailable: {e}"
    if out is None:
        camera = CameraSpec()
        out = bench_mapping(synthetic_episode(steps, camera, args.seed), camera, measure_from=args.measure_from,
                            measure_to=steps)
    out.update(
        source=source,
        seed=args.seed,
        bar_ms=BAR_MS,
        aim_ms=AIM_MS,
        passes_bar=out["median_ms"] <= BAR_MS,
        machine=platform.processor() or platform.machine(),
        cores_used=1,
    )
    if note:
        out["note"] = note
    print(json.dumps(out))
    return 0 if math.isfinite(out["median_ms"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
