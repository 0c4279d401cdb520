"""``semnav bench sim``: renderer and full env-step throughput on this machine."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from semnav.datatypes import Action
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.houses import ProceduralHouses
from semnav.sim.render import bench_render


def bench_sim(frames: int = 200, sizes: tuple[tuple[int, int], ...] = ((640, 480), (256, 256)), seed: int = 0) -> list[dict[str, Any]]:
    """Measure render_fps (RGB + depth + labels, readback included) and step_fps (full env step).

    Returns one dict per resolution with ``width``, ``height``, ``render_fps``, ``step_fps``.
    """
    rows = []
    houses = ProceduralHouses()
    for w, h in sizes:
        cfg = replace(SimConfig(), width=w, height=h)
        with ObjectNavEnv(houses, cfg) as env:
            _, info = env.reset(seed=seed)
            render_fps = bench_render(info["house"], cfg.camera, frames)
            rng = np.random.default_rng(seed)
            acts = rng.choice([Action.MOVE_FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT], size=frames, p=[0.6, 0.2, 0.2])
            t0 = time.perf_counter()
            for a in acts:
                _, _, term, trunc, _ = env.step(a)
                if term or trunc:
                    env.reset(seed=seed)
            step_fps = frames / (time.perf_counter() - t0)
        rows.append({"width": w, "height": h, "render_fps": round(render_fps, 1), "step_fps": round(step_fps, 1),
                     "frames": frames})
    return rows
