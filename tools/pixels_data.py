"""Render the pixels network's training or validation frames: RGB, per-pixel classes, depth, view scores.

    nice -n 10 .venv/bin/python tools/pixels_data.py --out data/pixels-train --procedural 120 \
        --procthor ../shared/data/procthor/procthor100k-tiny-train.jsonl.gz --seed 0
    # held-out houses, for the validation figures only (never for training or tuning):
    nice -n 10 .venv/bin/python tools/pixels_data.py --out data/pixels-val --procedural 0 \
        --procthor ../shared/data/procthor/procthor-gen-houses27.jsonl.gz \
        --procthor ../shared/data/procthor/procthor-gen-hallway10.jsonl.gz --seed 1 --frames 30

Procedural houses are ``proc-<PROC_OFFSET + i>``: far from the ids the standard episodes use
(``--seed s`` samples ``proc-<s * 100003 + i>``), so no evaluation house of seeds 0..9 is trained on.
Every house gets its own lighting (ambient, main and fill light, direction; seeded) and ``--frames``
poses on navigable cells: half look at a target instance from 0.6 to 5 m (yaw jittered by up to 25
degrees, so objects are cut by the image border too), half have a uniform yaw. Frames are rendered at
``--render-size`` and area-resized to 160 x 120 like the network's input at run time (labels: nearest).

The view score (the learned scorer's target) per target category present in the house: from the
camera's cell, walk ``LOOK_AHEAD_M`` along the view direction while the cells are navigable, to a
point q. With D(q) the simulator's geodesic distance from q to the category's nearest view point
(success region), the score is ``exp(-(D(q) - min over 12 directions of D(q')) / REGRET_SCALE_M)``:
1 for the best direction from here, lower the more metres this direction costs. NaN for a category
the house lacks or cannot reach. One ``.npz`` per house: ``rgb`` (N, 120, 160, 3) uint8, ``cls``
(N, 120, 160) uint8 (:data:`semnav.pixels.CLASSES`), ``depth`` (N, 120, 160) float16
metres, ``score`` (N, 6) float32, ``pose`` (N, 3).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from semnav.categories import TARGET_CATEGORIES
from semnav.datatypes import Pose2D
from semnav.errors import EpisodeSamplingError
from semnav.pixels import INPUT_SIZE, classes_of_semantic, resize_rgb
from semnav.sim.env import SimConfig
from semnav.sim.episodes import HouseTask
from semnav.sim.house import House
from semnav.sim.render import RenderConfig, Renderer

log = logging.getLogger("pixels_data")

PROC_OFFSET = 7_000_000
LOOK_AHEAD_M = 3.0
REGRET_SCALE_M = 1.5
DIRECTIONS = 12


def lighting(rng: np.random.Generator) -> RenderConfig:
    """A random lighting of the renderer (the simulator has no sensor-noise setting)."""
    el = rng.uniform(0.5, 1.3)
    az = rng.uniform(-math.pi, math.pi)
    light = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
    return RenderConfig(light_dir=light, ambient=float(rng.uniform(0.4, 0.75)), diffuse=float(rng.uniform(0.25, 0.6)),
                        fill=float(rng.uniform(0.05, 0.35)), distance_attenuation=float(rng.uniform(0.0, 0.07)))


def ahead_point(task: HouseTask, xy: NDArray[np.float64], yaw: float) -> NDArray[np.float64]:
    """The last navigable point up to :data:`LOOK_AHEAD_M` along ``yaw`` from ``xy`` (world metres)."""
    grid = task.grid
    step = grid.resolution / 2.0
    d = np.array([math.cos(yaw), math.sin(yaw)])
    last = xy
    for k in range(1, int(LOOK_AHEAD_M / step) + 1):
        p = xy + d * (k * step)
        cell = grid.to_cell(p)
        if not bool(grid.inside(cell)) or not grid.navigable[cell[0], cell[1]]:
            break
        last = p
    return last


def view_scores(task: HouseTask, pose: Pose2D, fields: dict[str, object]) -> NDArray[np.float32]:
    """(6,) the view score of each target (module docstring); NaN where the house has no reachable goal."""
    out = np.full(len(TARGET_CATEGORIES), np.nan, dtype=np.float32)
    xy = np.array([pose.x, pose.y])
    yaws = [pose.yaw + 2 * math.pi * k / DIRECTIONS for k in range(DIRECTIONS)]
    points = [ahead_point(task, xy, y) for y in yaws]
    for i, cat in enumerate(TARGET_CATEGORIES):
        g = fields.get(cat)
        if g is None:
            continue
        ds = np.array([g.distance_at(p) for p in points])  # type: ignore[attr-defined]
        if not np.isfinite(ds).any() or not math.isfinite(ds[0]):
            continue
        out[i] = math.exp(-(ds[0] - np.nanmin(ds[np.isfinite(ds)])) / REGRET_SCALE_M)
    return out


def poses(task: HouseTask, rng: np.random.Generator, count: int,
          focus: Sequence[str] = ()) -> Iterator[Pose2D]:
    """``count`` camera poses on navigable cells: half aimed at a target instance, half at random.

    With ``focus`` (category names) the aimed half looks at instances of those categories only, when the
    house has any (more views of rare or confused targets); without it, at any target instance.
    """
    grid = task.grid
    free = np.argwhere(grid.navigable)
    world = grid.to_world(free)
    targets = [o for o in task.house.objects if o.category in TARGET_CATEGORIES]
    focused = [o for o in targets if o.category in focus]
    if focused:
        targets = focused
    for k in range(count):
        if targets and k % 2 == 0:
            ob = targets[int(rng.integers(len(targets)))]
            c = np.array(ob.center[:2])
            dist = np.linalg.norm(world - c, axis=1)
            near = np.flatnonzero((dist > 0.6) & (dist < rng.uniform(1.5, 5.0)))
            if near.size:
                x, y = world[int(rng.choice(near))]
                yaw = math.atan2(c[1] - y, c[0] - x) + math.radians(rng.uniform(-25, 25))
                yield Pose2D(float(x), float(y), yaw)
                continue
        x, y = world[int(rng.integers(len(world)))]
        yield Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))


def render_house(house: House, sim: SimConfig, rng: np.random.Generator, count: int,
                 focus: Sequence[str] = ()) -> dict[str, NDArray[np.generic]]:
    """The frames of one house (module docstring's arrays)."""
    task = HouseTask(house, sim.occupancy, sim.camera_height, sim.success_distance, sim.visibility)
    fields: dict[str, object] = {}
    for cat in TARGET_CATEGORIES:
        try:
            fields[cat] = task.goal(cat)
        except EpisodeSamplingError:
            pass
    rgbs, clss, depths, scores, ps = [], [], [], [], []
    w, h = INPUT_SIZE
    with Renderer(house, sim.camera, lighting(rng)) as r:
        for pose in poses(task, rng, count, focus):
            f = r.render(pose)
            sy = np.linspace(0, f.rgb.shape[0] - 1, h).round().astype(int)
            sx = np.linspace(0, f.rgb.shape[1] - 1, w).round().astype(int)
            rgbs.append(resize_rgb(f.rgb))
            clss.append(classes_of_semantic(f.semantic[np.ix_(sy, sx)]))
            depths.append(np.minimum(f.depth[np.ix_(sy, sx)], 60000).astype(np.float16))
            scores.append(view_scores(task, pose, fields))
            ps.append((pose.x, pose.y, pose.yaw))
    return {"rgb": np.stack(rgbs), "cls": np.stack(clss), "depth": np.stack(depths),
            "score": np.stack(scores), "pose": np.array(ps, dtype=np.float32)}


def houses_of(args: argparse.Namespace, sim: SimConfig) -> Iterator[House]:
    """The procedural houses, then every house of each ``--procthor`` file."""
    from semnav.datasets.procthor.load import load_houses
    from semnav.sim.houses import ProceduralHouses

    proc = ProceduralHouses.for_agent(sim.agent_radius)
    for i in range(args.procedural):
        yield proc.get(f"proc-{PROC_OFFSET + args.seed * 10_000 + i}")
    for path in args.procthor:
        yield from load_houses(path, args.asset_sizes).houses


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--procedural", type=int, default=120, help="procedural houses")
    p.add_argument("--procthor", action="append", default=[], help="a ProcTHOR .jsonl.gz (repeatable)")
    p.add_argument("--asset-sizes", default=str(Path(__file__).resolve().parents[1].parent
                                              / "shared" / "data" / "procthor" / "asset_sizes.json"))
    p.add_argument("--frames", type=int, default=40, help="frames per procedural house (x2 per ProcTHOR house)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--render-size", default="320x240")
    p.add_argument("--focus", action="append", default=[], choices=TARGET_CATEGORIES,
                   help="aim the aimed half of the poses at this category's instances (repeatable)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    rw, rh = (int(v) for v in args.render_size.split("x"))
    sim = SimConfig(width=rw, height=rh)
    args.out.mkdir(parents=True, exist_ok=True)
    index = []
    for k, house in enumerate(houses_of(args, sim)):
        path = args.out / f"{k:04d}.npz"
        count = args.frames if house.id.startswith("proc-") else 2 * args.frames
        hrng = np.random.default_rng([args.seed, k])
        if not path.exists():
            np.savez_compressed(path, **render_house(house, sim, hrng, count, args.focus))
        index.append({"file": path.name, "house": house.id, "frames": count})
        log.info("%s: %s, %d frames", path.name, house.id, count)
        (args.out / "index.json").write_text(json.dumps({"seed": args.seed, "argv": list(argv or sys.argv[1:]),
                                                         "houses": index}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
