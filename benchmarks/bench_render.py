"""Renderer throughput: prints one JSON line per resolution with width, height, render_fps.

Usage::

    .venv/bin/python benchmarks/bench_render.py [--frames 200] [--repeat 3] [--house example|proc-SEED]
                                                [--save-example /tmp/render_example.png [--example-pose X,Y,YAW]]

``render_fps`` counts full frames: RGB + metric depth + semantic/instance/room labels, readback
and label lookup included. With ``--repeat`` the best run is reported (the machine is shared)
and every run is listed in ``runs``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from semnav.datatypes import CameraSpec, Pose2D
from semnav.sim.house import House, HouseObject, Opening, Room, Wall
from semnav.sim.render import Renderer, bench_render


def example_house() -> House:
    """A hand-made furnished four-room house (living room, kitchen, bedroom, bathroom), 10 m x 9 m."""
    rooms = (
        Room("living", "living_room", ((0, 0), (6, 0), (6, 5), (0, 5))),
        Room("kitchen", "kitchen", ((6, 0), (10, 0), (10, 5), (6, 5))),
        Room("bedroom", "bedroom", ((0, 5), (5, 5), (5, 9), (0, 9))),
        Room("bath", "bathroom", ((5, 5), (10, 5), (10, 9), (5, 9))),
    )
    win = 0.9
    walls = (
        Wall("south", (0, 0), (10, 0), openings=(Opening("w1", "window", 1.5, 3.0, win, 2.1),
                                                  Opening("w2", "window", 7.2, 8.6, win, 2.1))),
        Wall("east", (10, 0), (10, 9), openings=(Opening("w3", "window", 6.2, 7.2, 1.2, 2.0),)),
        Wall("north", (10, 9), (0, 9), openings=(Opening("w4", "window", 6.5, 8.0, win, 2.1),)),
        Wall("west", (0, 9), (0, 0), openings=(Opening("w5", "window", 5.8, 7.4, win, 2.1),)),
        Wall("living_kitchen", (6, 0), (6, 5), rooms=("living", "kitchen"),
             openings=(Opening("d1", "door", 1.5, 2.4, 0.0, 2.05, ("living", "kitchen")),)),
        Wall("middle", (0, 5), (10, 5),
             openings=(Opening("d2", "door", 2.0, 2.9, 0.0, 2.05, ("living", "bedroom")),
                       Opening("d3", "door", 7.0, 7.8, 0.0, 2.05, ("kitchen", "bath")))),
        Wall("bed_bath", (5, 5), (5, 9), rooms=("bedroom", "bath")),
    )
    half = math.pi / 2
    objs = [
        # living room: sofa against the west wall facing east (+x), tv on a stand against x=6
        HouseObject(1, "sofa", (0.5, 2.6, 0.42), (0.9, 2.1, 0.84), 0.0, "living"),
        HouseObject(2, "rug", (2.4, 2.6, 0.006), (2.0, 2.6, 0.012), 0.0, "living"),
        HouseObject(3, "coffee_table", (2.2, 2.6, 0.22), (0.6, 1.1, 0.44), 0.0, "living"),
        HouseObject(4, "tv_stand", (5.72, 3.3, 0.25), (0.45, 1.6, 0.5), math.pi, "living"),
        HouseObject(5, "tv_monitor", (5.75, 3.3, 0.86), (0.12, 1.2, 0.72), math.pi, "living"),
        HouseObject(6, "plant", (0.45, 0.45, 0.55), (0.6, 0.6, 1.1), 0.0, "living"),
        HouseObject(7, "bookshelf", (3.8, 4.78, 0.9), (0.35, 1.2, 1.8), -half, "living"),
        HouseObject(8, "lamp", (0.45, 4.4, 0.8), (0.4, 0.4, 1.6), 0.0, "living"),
        HouseObject(9, "chair", (3.4, 1.0, 0.45), (0.55, 0.55, 0.9), 2.2, "living"),
        # kitchen: counter along the east wall, fridge, stove, sink, table and chairs
        HouseObject(20, "counter", (9.7, 1.6, 0.45), (0.6, 1.8, 0.9), math.pi, "kitchen"),
        HouseObject(21, "stove", (9.7, 3.0, 0.45), (0.6, 0.7, 0.9), math.pi, "kitchen"),
        HouseObject(22, "refrigerator", (9.6, 4.35, 0.9), (0.75, 0.8, 1.8), math.pi, "kitchen"),
        HouseObject(23, "sink", (9.7, 0.5, 0.5), (0.6, 0.8, 1.0), math.pi, "kitchen"),
        HouseObject(24, "table", (7.6, 2.6, 0.38), (1.4, 0.9, 0.76), 0.0, "kitchen"),
        HouseObject(25, "chair", (6.65, 2.6, 0.45), (0.5, 0.5, 0.9), 0.0, "kitchen"),
        HouseObject(26, "chair", (8.55, 2.6, 0.45), (0.5, 0.5, 0.9), math.pi, "kitchen"),
        HouseObject(27, "chair", (7.6, 1.75, 0.45), (0.5, 0.5, 0.9), half, "kitchen"),
        HouseObject(28, "plant", (6.4, 4.6, 0.35), (0.5, 0.5, 0.7), 0.0, "kitchen"),
        # bedroom: bed against the north wall facing south
        HouseObject(40, "bed", (2.5, 7.95, 0.5), (2.0, 1.6, 1.0), -half, "bedroom"),
        HouseObject(41, "nightstand", (1.35, 8.7, 0.28), (0.45, 0.45, 0.56), -half, "bedroom"),
        HouseObject(42, "nightstand", (3.65, 8.7, 0.28), (0.45, 0.45, 0.56), -half, "bedroom"),
        HouseObject(43, "wardrobe", (0.32, 6.3, 1.0), (0.6, 1.4, 2.0), 0.0, "bedroom"),
        HouseObject(44, "dresser", (4.7, 6.6, 0.45), (0.5, 1.2, 0.9), math.pi, "bedroom"),
        HouseObject(45, "plant", (4.6, 8.6, 0.5), (0.5, 0.5, 1.0), 0.0, "bedroom"),
        # bathroom
        HouseObject(60, "toilet", (9.62, 7.0, 0.38), (0.7, 0.42, 0.76), math.pi, "bath"),
        HouseObject(61, "bathtub", (6.0, 8.2, 0.28), (1.7, 1.4, 0.56), 0.0, "bath"),
        HouseObject(62, "sink", (8.2, 8.7, 0.5), (0.55, 0.6, 1.0), -half, "bath"),
        HouseObject(63, "cabinet", (9.75, 5.7, 0.5), (0.45, 0.8, 1.0), math.pi, "bath"),
    ]
    return House("example", rooms, walls, tuple(objs), Pose2D(3.0, 2.5, 0.0), "hand-made").validate()


def _house(name: str) -> House:
    if name == "example":
        return example_house()
    from semnav.sim.houses import ProceduralHouses

    return ProceduralHouses().get(name)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--house", default="example", help="'example' or a procedural id such as proc-0")
    ap.add_argument("--save-example", default=None, help="write one RGB | depth | semantic example PNG here")
    ap.add_argument("--example-pose", default="5.5,0.5,2.4", help="world-frame x,y,yaw (m, m, rad) of the example")
    args = ap.parse_args(argv)
    house = _house(args.house)
    for w, h in ((640, 480), (256, 256)):
        cam = CameraSpec(width=w, height=h)
        runs = [bench_render(house, cam, args.frames) for _ in range(max(1, args.repeat))]
        print(json.dumps({"width": w, "height": h, "render_fps": round(max(runs), 1),
                          "runs": [round(r, 1) for r in runs], "house": house.id}))
        sys.stdout.flush()
    if args.save_example:
        x, y, yaw = (float(v) for v in args.example_pose.split(","))
        save_example(house, args.save_example, Pose2D(x, y, yaw))
    return 0


def save_example(house: House, path: str, pose: Pose2D | None = None) -> None:
    """Write a side-by-side RGB | depth | semantic PNG of one 640x480 view."""
    import imageio.v3 as iio
    import numpy as np

    with Renderer(house, CameraSpec()) as r:
        f = r.render(pose or house.agent_start or Pose2D(1.0, 1.0, 0.0))
    d = np.where(np.isfinite(f.depth), np.clip(f.depth / 8.0, 0, 1), 1.0)
    depth_img = (np.stack([d] * 3, axis=-1) * 255).astype(np.uint8)
    rng = np.random.default_rng(0)
    lut = rng.integers(40, 255, size=(64, 3), dtype=np.uint8)
    sem_img = np.where(f.semantic[..., None] >= 0, lut[np.clip(f.semantic, 0, 63)], 0).astype(np.uint8)
    iio.imwrite(path, np.concatenate([f.rgb, depth_img, sem_img], axis=1))


if __name__ == "__main__":
    raise SystemExit(main())
