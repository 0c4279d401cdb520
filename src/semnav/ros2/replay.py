"""``semnav ros2 replay BAG``: the node open-loop on a bag; a video of its maps and what it would have sent.

Writes into ``--out``: ``replay.mp4`` (one frame per decision: the obstacle map, the value map, the
frontiers coloured by P_S, the planned path and the commanded waypoints, in the odom frame),
``decisions.jsonl`` (one line per decision: image stamp, action, agent mode, reason) and ``commands.jsonl``
(every goal pose / velocity / action the node would have published).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.errors import SemNavError
from semnav.robot.frames import MapView
from semnav.ros2.bag import PARAMS_FILE, replay
from semnav.ros2.core import NodeCore
from semnav.ros2.kit import RosbagsKit
from semnav.ros2.settings import load_settings

log = logging.getLogger("semnav.ros2")

PANEL_PX = 360
"""Height in pixels of each panel of the replay video."""


def _panel(layer: NDArray[np.uint8], view: MapView, goals: list[tuple[float, float]]) -> NDArray[np.uint8]:
    """A (PANEL_PX, W, 3) picture of a map layer (rows along +y, drawn upward) with frontiers, path, goals."""
    rows, cols = layer.shape[:2]
    scale = PANEL_PX / max(rows, 1)
    img = cv2.resize(layer, (max(1, int(round(cols * scale))), PANEL_PX), interpolation=cv2.INTER_NEAREST)
    o, res = view.origin, view.resolution
    c, s = math.cos(o.yaw), math.sin(o.yaw)

    def px(x: float, y: float) -> tuple[int, int]:
        dx, dy = x - o.x, y - o.y
        col, row = (c * dx + s * dy) / res, (-s * dx + c * dy) / res
        return int(round(col * scale)), int(round((rows - row) * scale))

    if len(view.path) >= 2:
        cv2.polylines(img, [np.array([px(*p) for p in view.path], dtype=np.int32)], False, (60, 110, 255), 2)
    for f in view.frontiers:
        q = min(1.0, max(0.0, f.p))
        colour = (int(255 * min(1.0, 2 * (1 - q))), int(255 * min(1.0, 2 * q)), 0)
        cv2.circle(img, px(f.x, f.y), 7 if f.chosen else 4, colour, -1)
    for g in goals[-20:]:
        cv2.drawMarker(img, px(*g), (255, 0, 255), cv2.MARKER_CROSS, 10, 2)
    if view.found is not None:
        cv2.circle(img, px(view.found.x, view.found.y), 9, (0, 200, 255), 2)
    return np.asarray(img, dtype=np.uint8)


def draw_view(view: MapView, goals: list[tuple[float, float]]) -> NDArray[np.uint8]:
    """The video frame of one decision: obstacle map | value map, side by side (RGB uint8)."""
    occ = np.full(view.explored.shape + (3,), 90, dtype=np.uint8)
    occ[view.explored] = 235
    occ[view.obstacles] = 20
    value = view.value if view.value is not None else np.zeros(view.explored.shape, np.float32)
    v = np.clip(value * 255.0, 0, 255).astype(np.uint8)
    val = cv2.cvtColor(cv2.applyColorMap(v, cv2.COLORMAP_VIRIDIS), cv2.COLOR_BGR2RGB)
    val[~view.explored] = 40
    def flip(a):
        return (np.ascontiguousarray(a[::-1]))  # rows along +y: draw them upward
    out: NDArray[np.uint8] = np.concatenate([_panel(flip(occ), view, goals), _panel(flip(val), view, goals)], axis=1)
    return out


def replay_command(args: argparse.Namespace) -> int:
    """``semnav ros2 replay`` (see the module docstring)."""
    bag = Path(args.bag)
    if not bag.exists():
        raise SemNavError(f"{bag}: no such bag")
    params = args.params if args.params is not None else (bag / PARAMS_FILE if (bag / PARAMS_FILE).is_file() else None)
    settings = load_settings(params, args.set, args.target, args.agent)
    topics = {k: getattr(settings.node.topics, k) for k in ("rgb", "depth", "rgb_info", "depth_info", "odom", "target",
                                                           "labels", "room_types")}
    for key in ("rgb", "depth", "rgb_info", "depth_info", "odom"):
        if getattr(args, key) is not None:
            topics[key] = getattr(args, key)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    node = NodeCore(settings, RosbagsKit())
    goals: list[tuple[float, float]] = []

    def frame(core: NodeCore, t: float) -> Any:
        view = core.runner.map_view()
        return None if view is None else draw_view(view, goals)

    try:
        res = replay(bag, node, topics, frame, use_bag_target=args.target is None)
    finally:
        node.close()
    goals += [(c["x"], c["y"]) for c in res.commands if c["topic"] == "goal_pose"]
    frames = [f for f in res.frames if f is not None]
    with open(out / "decisions.jsonl", "w", encoding="utf-8") as f:
        f.writelines(json.dumps(d) + "\n" for d in res.decisions)
    with open(out / "commands.jsonl", "w", encoding="utf-8") as f:
        f.writelines(json.dumps(c) + "\n" for c in res.commands)
    if frames:
        import imageio.v2 as imageio

        h = max(fr.shape[0] for fr in frames)
        w = max(fr.shape[1] for fr in frames)
        w += w % 2
        writer: Any = imageio.get_writer(out / "replay.mp4", fps=5, macro_block_size=1)
        with writer:
            for fr in frames:
                canvas = np.zeros((h + h % 2, w, 3), dtype=np.uint8)
                canvas[: fr.shape[0], : fr.shape[1]] = fr
                writer.append_data(canvas)
    print(json.dumps({"decisions": len(res.decisions), "commands": len(res.commands), "messages": res.messages,
                      "out": str(out.resolve())}))
    if not res.decisions:
        log.warning("no decision on %s: %s", bag, "no target (give --target)" if not node.target else
                    "the node waited all along (see the warnings above)")
    return 0


__all__ = ["draw_view", "replay_command"]
