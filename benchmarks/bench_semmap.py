"""Semantic-map floors (SemExp / PONI format): build time, navigable agreement and render speed.

Prints one JSON line per floor: ``house``, ``cells`` (H x W of the map), ``walls``, ``objects``, ``build_s`` (the
conversion, best of ``--repeat``), ``occupancy_s`` (our occupancy grid of the built house), ``iou``,
``precision`` and ``recall`` of our navigable cells against the closed channel 0, and ``render_fps`` at
``--width`` x ``--height`` (RGB + depth + labels, readback included, best of ``--repeat``) from navigable
poses of the floor, yaw in 30 degree steps.

Usage::

    .venv/bin/python benchmarks/bench_semmap.py [--semmap ../shared/data/semexp-sample] [--frames 200]
                                                [--repeat 3] [--width 640 --height 480] [--no-render]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from semnav.datasets.semmap.build import build_floor, navigable_agreement
from semnav.datasets.semmap.source import SemMapHouses, resolve_semmap_path
from semnav.datatypes import CameraSpec, Pose2D
from semnav.sim.occupancy import OccupancyGrid, build_occupancy

DEFAULT = Path(__file__).resolve().parents[2] / "shared" / "data" / "semexp-sample"


def navigable_poses(grid: OccupancyGrid, count: int) -> list[Pose2D]:
    """``count`` deterministic poses on navigable cells (evenly spread over them), yaw in 30 degree steps."""
    cells = np.argwhere(grid.navigable)
    idx = np.linspace(0, len(cells) - 1, count).round().astype(int)
    xy = grid.to_world(cells[idx])
    return [Pose2D(float(x), float(y), math.radians(30.0 * (i * 7 % 12))) for i, (x, y) in enumerate(xy)]


def render_fps(house, grid: OccupancyGrid, camera: CameraSpec, frames: int) -> float:
    """Frames per second of :meth:`semnav.sim.render.Renderer.render` over navigable poses (after 5 warm-up frames)."""
    from semnav.sim.render import bench_render

    return bench_render(house, camera, frames, poses=navigable_poses(grid, frames))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--semmap", default=str(DEFAULT), help="a split's <split>_info.pbz2 or its folder")
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--no-render", action="store_true", help="skip the render measurement (no EGL needed)")
    args = ap.parse_args(argv)
    info, _ = resolve_semmap_path(args.semmap)
    houses = SemMapHouses(info)
    t0 = time.perf_counter()
    houses.maps()
    print(json.dumps({"file": str(info), "load_s": round(time.perf_counter() - t0, 4), "floors": len(houses.house_ids())}))
    camera = CameraSpec(width=args.width, height=args.height)
    for hid in houses.house_ids():
        fm = houses.floor_map(hid)
        builds = [build_floor(fm, houses.config) for _ in range(max(1, args.repeat))]
        house = builds[0].house
        t1 = time.perf_counter()
        grid = build_occupancy(house)
        occ_s = time.perf_counter() - t1
        a = navigable_agreement(fm, house, grid=grid)
        row = {"house": hid, "cells": list(fm.shape), "walls": len(house.walls), "objects": len(house.objects),
               "build_s": round(min(b.build_s for b in builds), 4), "occupancy_s": round(occ_s, 4),
               "iou": round(a.iou, 4), "precision": round(a.precision, 4), "recall": round(a.recall, 4)}
        if not args.no_render:
            runs = [render_fps(house, grid, camera, args.frames) for _ in range(max(1, args.repeat))]
            row.update(width=args.width, height=args.height, render_fps=round(max(runs), 1),
                       runs=[round(r, 1) for r in runs])
        print(json.dumps(row))
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
