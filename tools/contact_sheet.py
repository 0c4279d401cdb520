"""A contact sheet of what the embedded simulator shows a model: one frame per target category and world.

    .venv/bin/python tools/contact_sheet.py --out docs/images/contact-sheet.png
    .venv/bin/python tools/contact_sheet.py --out /tmp/sheet.png --procthor ../shared/data/procthor \
        --asset-sizes ../shared/data/procthor/asset_sizes.json --seed 3

Two rows (procedural houses, ProcTHOR houses) by six columns (the ObjectNav targets). For each world
and category the episodes of ``semnav eval --seed SEED`` are drawn (the same sampler), and the first
episode of that category whose target instance the camera can be made to see is used: navigable
poses around each instance of the category in the episode's house (its success view points, within
``sim.success_distance`` of the object, and cells a little farther back) are rendered at the
simulator's 640 x 480 looking at the object's centre, and the best-framed view is kept (the instance
covering about 15% of the image, cut by the image border as little as possible). The frame is the
simulator's own RGB, what the frontier scorer and the detector receive; tiles are downscaled
(``--tile``) and labelled. Everything is seeded: the same command gives the same picture.

Needs headless OpenGL (moderngl over EGL, as ``semnav eval``).
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav._compat import strict_zip
from semnav.categories import NATURAL_NAMES, TARGET_CATEGORIES
from semnav.datasets.sources import house_source
from semnav.datatypes import Pose2D
from semnav.errors import SemNavError
from semnav.sim.env import SimConfig
from semnav.sim.episodes import EpisodeSpec, HouseTask, SamplerConfig, sample_episodes
from semnav.sim.geodesic import candidate_cells, success_region
from semnav.sim.house import HouseObject
from semnav.sim.houses import HouseSource
from semnav.sim.render import Renderer
from semnav.viz.text import draw_label

log = logging.getLogger("contact_sheet")

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_PROCTHOR = ROOT.parent / "shared" / "data" / "procthor" / "procthor-gen-houses27.jsonl.gz"
DEFAULT_ASSET_SIZES = ROOT.parent / "shared" / "data" / "procthor" / "asset_sizes.json"

IDEAL_AREA_FRAC = 0.10
"""The image fraction a well-framed target covers."""
NEAR_M = 1.2
"""Views from nearer than this (metres to the object's centre) lose ``NEAR_M - d`` of score."""
EXTRA_REACH_M = 2.5
"""Poses are tried up to this many metres beyond the view points (``success_distance``)."""
CANDIDATES = 32
"""Poses tried per instance (view points and cells farther back, drawn with the seed)."""
GOOD_ENOUGH = -1.0
"""A shot scoring at least this ends the search for its category; else up to ``EPISODES_TRIED`` episodes
of the category (in the sampler's order) are tried and the best shot is kept."""
EPISODES_TRIED = 4
MIN_AREA_FRAC = 0.004
"""A view in which the instance covers less than this is not a view of it."""


@dataclass(frozen=True)
class Shot:
    """The chosen view of one category in one world.

    Attributes:
        category: target category.
        episode: the episode whose house and target it shows.
        instance_id: the target instance in view.
        pose: camera pose (world frame; x, y metres, yaw radians).
        distance_m: metres from the camera to the object's centre, in the floor plane.
        area_frac: fraction of the image the instance covers.
        view_point: whether the pose is one of the instance's success view points (else a cell farther back).
        rgb: (H, W, 3) uint8 frame at the simulator's resolution.
    """

    category: str
    episode: EpisodeSpec
    instance_id: int
    pose: Pose2D
    distance_m: float
    area_frac: float
    view_point: bool
    rgb: NDArray[np.uint8]


def framing_score(mask: NDArray[np.bool_], distance_m: float) -> float:
    """How well ``mask`` (the target's pixels) is framed from ``distance_m`` metres: 0 is best.

    Penalises an area far from :data:`IDEAL_AREA_FRAC` (log ratio), a mask cut by the image's left or
    right border (1.0 each), top (0.7) or bottom (0.3), and a view nearer than :data:`NEAR_M`;
    ``-inf`` below :data:`MIN_AREA_FRAC`.
    """
    frac = float(mask.mean())
    if frac < MIN_AREA_FRAC:
        return -math.inf
    cut = 1.0 * (mask[:, 0].any() + mask[:, -1].any()) + 0.7 * mask[0].any() + 0.3 * mask[-1].any()
    return -abs(math.log(frac / IDEAL_AREA_FRAC)) - float(cut) - max(0.0, NEAR_M - distance_m)


def candidate_poses(task: HouseTask, obj: HouseObject, rng: np.random.Generator,
                    count: int) -> list[tuple[Pose2D, bool]]:
    """Up to ``count`` navigable poses looking at ``obj``'s centre, each with whether it is a view point:
    half drawn from its success view points, half from the navigable cells within
    ``success_distance + EXTRA_REACH_M`` metres of its box."""
    grid = task.grid
    region = success_region(grid, obj, task.success_distance, task.scene)
    views = np.argwhere(region)
    near = candidate_cells(grid, obj, task.success_distance + EXTRA_REACH_M)
    picks: list[NDArray[np.int64]] = []
    for cells, n in ((views, count // 2), (near, count - count // 2)):
        if len(cells):
            picks.append(cells[rng.choice(len(cells), size=min(n, len(cells)), replace=False)])
    if not picks:
        return []
    cells = np.concatenate(picks)
    xy = grid.to_world(cells)
    cx, cy = obj.center[0], obj.center[1]
    return [(Pose2D(float(x), float(y), math.atan2(cy - y, cx - x)), bool(region[r, c]))
            for (x, y), (r, c) in strict_zip(xy, cells)]


def best_shot(renderer: Renderer, task: HouseTask, spec: EpisodeSpec, seed: int) -> tuple[float, Shot] | None:
    """The best-framed view of any instance of ``spec``'s target in its house and its
    :func:`framing_score` (None: no instance is seen from any pose tried)."""
    best: tuple[float, Shot] | None = None
    renderer.load_house(task.house)
    for obj in sorted(task.house.targets(spec.object_category), key=lambda o: o.instance_id):
        rng = np.random.default_rng([seed & 0xFFFFFFFF, obj.instance_id, zlib.crc32(spec.episode_id.encode())])
        for pose, view_point in candidate_poses(task, obj, rng, CANDIDATES):
            frame = renderer.render(pose)
            mask = frame.instance == obj.instance_id
            d = math.hypot(obj.center[0] - pose.x, obj.center[1] - pose.y)
            score = framing_score(mask, d)
            if not math.isfinite(score) or (best is not None and score <= best[0]):
                continue
            best = (score, Shot(spec.object_category, spec, obj.instance_id, pose, d, float(mask.mean()), view_point,
                                frame.rgb))
    return best


def world_shots(houses: HouseSource, categories: Sequence[str], sim: SimConfig, seed: int,
                max_episodes: int = 240) -> dict[str, Shot]:
    """Category -> its shot in this world, from the episodes ``semnav eval --seed SEED`` would draw.

    The episode count doubles from 30 until every category is done (a shot scoring :data:`GOOD_ENOUGH`,
    or :data:`EPISODES_TRIED` of its episodes tried) or ``max_episodes`` is reached.
    """
    best: dict[str, tuple[float, Shot]] = {}
    done: set[str] = set()
    tried: set[str] = set()
    per_category: dict[str, int] = {}
    tasks: dict[str, HouseTask] = {}
    renderer: Renderer | None = None
    count = 30
    try:
        while True:
            episodes = sample_episodes(houses, count, seed, SamplerConfig(), sim.occupancy, sim.camera_height,
                                       sim.success_distance, sim.visibility)
            for spec in episodes:
                c = spec.object_category
                if c not in categories or c in done or spec.episode_id in tried:
                    continue
                tried.add(spec.episode_id)
                per_category[c] = per_category.get(c, 0) + 1
                if spec.house_id not in tasks:
                    tasks[spec.house_id] = HouseTask(houses.get(spec.house_id), sim.occupancy, sim.camera_height,
                                                     sim.success_distance, sim.visibility)
                task = tasks[spec.house_id]
                if renderer is None:
                    renderer = Renderer(task.house, sim.camera)
                got = best_shot(renderer, task, spec, seed)
                if got is not None and (c not in best or got[0] > best[c][0]):
                    best[c] = got
                    log.info("%s: episode %s, house %s, instance %d, %.1f m, %.0f%% of the image, score %.2f", c,
                             spec.episode_id, spec.house_id, got[1].instance_id, got[1].distance_m,
                             100 * got[1].area_frac, got[0])
                if (c in best and best[c][0] >= GOOD_ENOUGH) or per_category[c] >= EPISODES_TRIED:
                    done.add(c)
            if len(done) == len(categories) or count >= max_episodes:
                break
            count *= 2
    finally:
        if renderer is not None:
            renderer.close()
    for c in categories:
        if c not in best:
            log.warning("no view of a %s in the first %d episodes", c, count)
    return {c: b[1] for c, b in best.items()}


def _label_strip(text: str, width: int, height: int, scale: float, bg: int = 32) -> NDArray[np.uint8]:
    strip = np.full((height, width, 3), bg, np.uint8)
    (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    draw_label(strip, text, (max(2, (width - tw) // 2), (height + th) // 2), scale, outline_px=0)
    return strip


def strip_sizes(tile_width: int) -> tuple[int, int, int]:
    """Pixels of the label strips for tiles ``tile_width`` wide: (header height, caption height, side width)."""
    scale = max(0.3, tile_width / 640.0)
    return max(12, int(44 * scale)), max(10, int(36 * scale)), max(12, int(48 * scale))


def compose(rows: Sequence[tuple[str, dict[str, Shot]]], categories: Sequence[str],
            tile: tuple[int, int]) -> NDArray[np.uint8]:
    """The sheet: a header of category names, then per world a row of tiles, each with a caption strip.

    Args:
        rows: (world name, category -> shot) per row.
        categories: the columns.
        tile: (width, height) pixels of a tile.
    """
    tw, th = tile
    scale = max(0.3, tw / 640.0)
    head_h, cap_h, side_w = strip_sizes(tw)
    header = [_label_strip(f"{NATURAL_NAMES.get(c, c)} ({c})" if NATURAL_NAMES.get(c, c) != c else c,
                           tw, head_h, 1.1 * scale) for c in categories]
    out_rows = [np.concatenate([np.full((head_h, side_w, 3), 32, np.uint8), *header], axis=1)]
    for name, shots in rows:
        tiles = []
        for c in categories:
            shot = shots.get(c)
            img: NDArray[np.uint8]
            if shot is None:
                img = np.full((th, tw, 3), 90, np.uint8)
                cap = "none found"
            else:
                img = np.asarray(cv2.resize(shot.rgb, (tw, th), interpolation=cv2.INTER_AREA), np.uint8)
                cap = f"{shot.episode.house_id}  {shot.distance_m:.1f} m{'  view point' if shot.view_point else ''}"
            tiles.append(np.concatenate([img, _label_strip(cap, tw, cap_h, 0.8 * scale, bg=48)], axis=0))
        side = _label_strip(name, th + cap_h, side_w, 1.1 * scale)  # drawn flat, turned to read bottom-up
        out_rows.append(np.concatenate([np.ascontiguousarray(np.rot90(side)), *tiles], axis=1))
    return np.concatenate(out_rows, axis=0)


def write_png(path: Path, img: NDArray[np.uint8], colours: int = 0) -> None:
    """Write an RGB image as PNG; ``colours`` > 0 quantises it to that many colours first (smaller file)."""
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    im = Image.fromarray(img, "RGB")
    if colours > 0:
        im = im.quantize(colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    im.save(path, optimize=True)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if w < 8 or h < 8:
        raise argparse.ArgumentTypeError(f"sizes start at 8x8, got {text!r}")
    return w, h


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, required=True, help="PNG to write")
    p.add_argument("--procthor", default=str(DEFAULT_PROCTHOR),
                   help="ProcTHOR houses (a .jsonl.gz or a folder, as semnav eval --houses); 'none': procedural only")
    p.add_argument("--asset-sizes", default=str(DEFAULT_ASSET_SIZES), help="as semnav eval --asset-sizes")
    p.add_argument("--seed", type=int, default=0, help="episode seed (as semnav eval --seed)")
    p.add_argument("--categories", default=",".join(TARGET_CATEGORIES), help="comma-separated target categories")
    p.add_argument("--render", type=_size, default=(640, 480), help="simulator frame size, WIDTHxHEIGHT")
    p.add_argument("--tile", type=_size, default=(320, 240), help="tile size on the sheet, WIDTHxHEIGHT")
    p.add_argument("--colours", type=int, default=0, help="quantise the PNG to this many colours (0: full colour)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    cats = [c.strip() for c in args.categories.split(",") if c.strip()]
    bad = [c for c in cats if c not in TARGET_CATEGORIES]
    if bad or not cats:
        log.error("--categories: %s is not among %s", ", ".join(bad) or "(none)", ", ".join(TARGET_CATEGORIES))
        return 2
    sim = SimConfig(width=args.render[0], height=args.render[1])
    worlds = [("procedural", "procedural")]
    if args.procthor != "none":
        worlds.append(("ProcTHOR", args.procthor))
    rows = []
    try:
        for name, spec in worlds:
            houses, _ = house_source(spec, args.asset_sizes)
            rows.append((name, world_shots(houses, cats, sim, args.seed)))
    except SemNavError as e:
        log.error("%s", e)
        return 2
    write_png(args.out, compose(rows, cats, args.tile), args.colours)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
