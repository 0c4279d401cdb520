"""Planner timings: the exact LSP DP for n = 4 .. 16 frontiers, and the geodesic distance matrix.

Run: ``.venv/bin/python benchmarks/bench_planner.py`` (prints JSON). ``bench_planner()`` takes an
explored map (traversable grid, cell size, robot cell, waypoint cells) so the simulator's map can be fed
in; without one it builds a synthetic 20 m x 20 m rooms-and-doors raster at 5 cm.

Bars (worst case): DP n = 12 <= 5 ms, n = 14 <= 20 ms, n = 16 <= 100 ms; distances (12 frontiers) <= 50 ms.
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.planning.geodesic import COARSE_CELL_M, geodesic_distances
from semnav.planning.lsp import lsp_plan

DP_SIZES = (4, 8, 10, 12, 14, 16)
DP_BARS_MS = {12: 5.0, 14: 20.0, 16: 100.0}
DISTANCE_BAR_MS = 50.0


def synthetic_house_map(
    size_m: float = 20.0,
    cell_m: float = 0.05,
    room_m: float = 5.0,
    door_m: float = 0.9,
    wall_m: float = 0.1,
    agent_radius_m: float = 0.18,
    n_waypoints: int = 12,
) -> tuple[NDArray[np.bool_], tuple[int, int], NDArray[np.int64]]:
    """A fully explored square of rooms joined by doors, open to unknown space at its border.

    Walls ``wall_m`` thick on a ``room_m`` grid, one door of ``door_m`` in the middle of every interior
    wall segment; obstacles inflated by the agent radius (as a navigable map is). Frontier waypoints
    sit on the outer border at room centres (3 per side for 12).

    Returns:
        (traversable (H, W) bool, robot (row, col), waypoints (n, 2) int64), grid cells of ``cell_m``.
    """
    n = round(size_m / cell_m)
    wall = np.zeros((n, n), dtype=bool)
    room, half_wall, half_door = (
        round(room_m / cell_m),
        max(1, round(wall_m / cell_m / 2)),
        round(door_m / cell_m / 2),
    )
    for k in range(room, n, room):
        wall[:, k - half_wall : k + half_wall] = True
        wall[k - half_wall : k + half_wall, :] = True
    for k in range(room, n, room):  # a door in the middle of each wall segment between two rooms
        for m in range(room // 2, n, room):
            wall[m - half_door : m + half_door, k - half_wall : k + half_wall] = False
            wall[k - half_wall : k + half_wall, m - half_door : m + half_door] = False
    inflate = round(agent_radius_m / cell_m)
    yy, xx = np.mgrid[-inflate : inflate + 1, -inflate : inflate + 1]
    traversable = ~ndimage.binary_dilation(wall, structure=yy**2 + xx**2 <= inflate**2)
    per_side = -(-n_waypoints // 4)
    centres = np.arange(room // 2, n, room, dtype=np.int64)  # room centres along a border
    sides = []
    for s in range(4):
        along = centres[(s + np.arange(per_side)) % centres.shape[0]]
        fixed = np.full_like(along, 0 if s in (0, 3) else n - 1)
        sides.append(np.stack([fixed, along], 1) if s in (0, 2) else np.stack([along, fixed], 1))
    waypoints = np.concatenate(sides)[:n_waypoints]
    if not np.all(traversable[waypoints[:, 0], waypoints[:, 1]]):
        raise ValueError("synthetic map: a waypoint fell on an obstacle; change room_m or n_waypoints")
    robot = (n // 2 + room // 2, n // 2 - room // 2)
    return traversable, robot, waypoints


def _random_instance(
    rng: np.random.Generator, n: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Points in a 20 m square, detour factors 1-1.5, P_S uniform in [0.05, 0.95]."""
    pts = rng.uniform(0.0, 20.0, size=(n + 1, 2))
    dist = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    detour = rng.uniform(1.0, 1.5, size=dist.shape)
    dist = dist * 0.5 * (detour + detour.T)
    return dist[0, 1:], dist[1:, 1:], rng.uniform(0.05, 0.95, size=n)


def _stats(times_s: Sequence[float]) -> dict[str, float]:
    ms = np.asarray(times_s) * 1e3
    return {"median_ms": round(float(np.median(ms)), 3), "worst_ms": round(float(ms.max()), 3)}


def bench_planner(
    traversable: NDArray[np.bool_] | None = None,
    cell_size_m: float = 0.05,
    robot_cell: tuple[int, int] | None = None,
    waypoint_cells: NDArray[np.int64] | None = None,
    *,
    sizes: Sequence[int] = DP_SIZES,
    instances: int = 10,
    distance_repeats: int = 10,
    coarse_cell_m: float = COARSE_CELL_M,
    seed: int = 0,
) -> dict[str, Any]:
    """Time the DP (cap disabled) on random instances and the distance matrix on an explored map.

    Args:
        traversable: (H, W) bool explored navigable map; None builds :func:`synthetic_house_map`.
        cell_size_m: its cell size in metres.
        robot_cell: (row, col) of the robot (required with ``traversable``).
        waypoint_cells: (n, 2) frontier waypoints (required with ``traversable``).
        sizes: frontier counts for the DP.
        instances: random instances per size (median and worst over them; one untimed warm-up).
        distance_repeats: timed repeats of the distance computation (after one warm-up).
        coarse_cell_m: coarse cell side of the distance computation, metres.
        seed: random seed of the DP instances.

    Returns:
        A JSON-serialisable dict of figures, bars and pass flags.
    """
    rng = np.random.default_rng(seed)
    dp: dict[str, Any] = {}
    for n in sizes:
        warm = _random_instance(rng, n)
        lsp_plan(*warm, cap=None)
        times = []
        for _ in range(instances):
            inst = _random_instance(rng, n)
            t0 = time.perf_counter()
            lsp_plan(*inst, cap=None)
            times.append(time.perf_counter() - t0)
        dp[str(n)] = _stats(times)
    if traversable is None:
        traversable, robot_cell, waypoint_cells = synthetic_house_map(cell_m=cell_size_m)
        source = "synthetic 20 m x 20 m rooms-and-doors raster"
    else:
        if robot_cell is None or waypoint_cells is None:
            raise ValueError("a given traversable map needs robot_cell and waypoint_cells")
        source = "given map"
    dm = geodesic_distances(traversable, cell_size_m, robot_cell, waypoint_cells, coarse_cell_m)
    times = []
    for _ in range(distance_repeats):
        t0 = time.perf_counter()
        dm = geodesic_distances(traversable, cell_size_m, robot_cell, waypoint_cells, coarse_cell_m)
        times.append(time.perf_counter() - t0)
    worst_ms = _stats(times)["worst_ms"]
    distances: dict[str, Any] = {
        "map": source,
        "grid_cells": list(np.shape(traversable)),
        "cell_size_m": cell_size_m,
        "coarse_cell_m": coarse_cell_m,
        "frontiers": int(np.asarray(waypoint_cells).reshape(-1, 2).shape[0]),
        "reachable": int(dm.kept.shape[0]),
        "mean_robot_distance_m": round(float(dm.robot_to_frontier.mean()), 3) if dm.kept.shape[0] else None,
        **_stats(times),
    }
    passed = {f"dp_n{n}": dp[str(n)]["worst_ms"] <= bar for n, bar in DP_BARS_MS.items() if str(n) in dp}
    passed["distances"] = worst_ms <= DISTANCE_BAR_MS
    return {
        "dp": dp,
        "distances": distances,
        "bars_ms": {**{f"dp_n{n}": b for n, b in DP_BARS_MS.items()}, "distances": DISTANCE_BAR_MS},
        "pass": passed,
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpus": os.cpu_count(),
            "processor": platform.processor() or platform.machine(),
        },
    }


def sim_explored_map(steps: int = 500, seed: int = 0, n_waypoints: int = 12,
                     min_extent_m: float = 20.0) -> tuple[NDArray[np.bool_], float, tuple[int, int], NDArray[np.int64], dict[str, Any]]:
    """An explored map from the embedded simulator: the SemNav agent's own map after ``steps`` steps.

    The agent (``frontier`` variant, detector blinded so it never stops) explores procedural houses
    of 150-200 m^2 (up to five, seeds from ``seed`` on) until its map's explored extent spans
    ``min_extent_m`` on its longer side (else the widest is used); waypoints are its frontier waypoints, topped up with explored free cells next
    to unknown space when it has fewer than ``n_waypoints``.
    """
    from dataclasses import replace

    from semnav.agents import make_agent
    from semnav.datatypes import Observation, Privileged
    from semnav.sim.env import ObjectNavEnv, SimConfig
    from semnav.sim.episodes import sample_episodes
    from semnav.sim.houses import ProceduralHouses
    from semnav.sim.procedural import ProceduralConfig

    cfg = replace(SimConfig(), max_steps=steps + 1)
    houses = ProceduralHouses(ProceduralConfig(min_area=150.0, max_area=200.0))
    best = None
    for s in range(seed, seed + 5):
        spec = sample_episodes(houses, 1, s)[0]
        agent = make_agent("frontier", cfg.embodiment, {"detector": {"miss_rate": 1.0}})
        with ObjectNavEnv(houses, cfg) as env:
            obs, info = env.reset(options={"episode": spec})
            agent.reset(spec.object_category)
            for _ in range(steps):
                action, _ = agent.act(Observation.from_dict(obs), Privileged.select(agent.privileged, info))
                obs, _, term, trunc, info = env.step(action)
                if term or trunc:
                    break
        m = agent.map
        rows = np.flatnonzero(m.explored.any(axis=1))
        cols = np.flatnonzero(m.explored.any(axis=0))
        extent = max(np.ptp(rows), np.ptp(cols)) * m.frame.res
        if best is None or extent > best[1]:
            best = (m, extent, spec)
        if extent >= min_extent_m:
            break
    assert best is not None
    m, extent, spec = best
    free = np.asarray(m.free)
    wps = [m.frame.world_to_cell(np.array(f.waypoint)) for f in m.frontiers][:n_waypoints]
    if len(wps) < n_waypoints:
        from scipy import ndimage

        edge = free & ndimage.binary_dilation(~np.asarray(m.explored))
        cand = np.argwhere(edge)
        rng = np.random.default_rng(seed)
        wps += list(cand[rng.choice(len(cand), n_waypoints - len(wps), replace=False)])
    info = {"house": spec.house_id, "steps": steps, "explored_extent_m": round(float(extent), 1),
            "frame_m": [round(m.frame.rows * m.frame.res, 1), round(m.frame.cols * m.frame.res, 1)],
            "explored_m2": round(float(np.asarray(m.explored).sum()) * m.frame.res**2, 1),
            "frontiers_on_map": len(m.frontiers)}
    info["planning_step_ms"] = bench_planning_step(agent)
    return free, m.frame.res, tuple(int(v) for v in m.agent_cell), np.array(wps, dtype=np.int64), info


def bench_planning_step(agent: Any, repeats: int = 5) -> dict[str, Any]:
    """Milliseconds of one SemNav planning step on the agent's map: its NavGrid and one distance field
    per frontier (what both the planner and the follower use), for the frontiers on the map."""
    from semnav.planning.fields import frontier_fields, goal_disk

    m = agent.map
    frontiers = list(m.frontiers)
    pose = m.pose
    cfg = agent.config
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        keep = np.zeros(m.frame.shape, dtype=bool)
        for f in frontiers:
            win, mk = m.frame.disk(f.waypoint, cfg.waypoint_tolerance_m)
            if not win.empty:
                keep[win.slices] |= mk
        grid = agent.shared.grid(agent.explore.traversable(), keep, pose)  # the agent's own rule (margin cost included)
        goals = [goal_disk(grid, f.waypoint, cfg.waypoint_tolerance_m) for f in frontiers]
        dm, _ = frontier_fields(grid, pose.xy, goals)
        times.append(1000.0 * (time.perf_counter() - t0))
    return {"frontiers": len(frontiers), "reachable": int(dm.kept.size), "grid_cells": list(grid.free.shape),
            "median_ms": round(float(np.median(times)), 2)}


def main(argv: list[str] | None = None) -> int:
    """Print the planner figures as JSON; the distance map comes from the simulator when it can render."""
    import argparse

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--source", choices=["sim", "synthetic"], default="sim")
    args = p.parse_args(argv)
    if args.source == "sim":
        try:
            free, res, robot, wps, info = sim_explored_map()
        except Exception as e:  # noqa: BLE001 - e.g. no EGL: fall back to the synthetic map
            print(json.dumps({"warning": f"simulator map unavailable ({e}); using the synthetic map"}))
        else:
            out = bench_planner(free, res, robot, wps)
            out["distances"]["map"] = f"embedded simulator: SemNav agent's own map, {info}"
            print(json.dumps(out, indent=2))
            return 0
    print(json.dumps(bench_planner(), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
