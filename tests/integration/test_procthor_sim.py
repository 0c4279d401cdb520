"""ProcTHOR houses in the simulator: connectivity, rendering from metadata.agent, the oracle.

Skipped when ../shared/data/procthor is absent.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from matplotlib.path import Path as MplPath

from semnav.categories import SEMANTIC_ID
from semnav.datasets.procthor.assets import load_asset_sizes
from semnav.datasets.procthor.load import load_houses
from semnav.sim.occupancy import build_occupancy

FILES = ("procthor100k-tiny-train.jsonl.gz", "procthor-gen-houses27.jsonl.gz", "procthor-gen-hallway10.jsonl.gz")


@pytest.fixture(scope="module")
def houses():
    from tests.conftest import PROCTHOR_DIR

    if not PROCTHOR_DIR.is_dir():
        pytest.skip(f"shared ProcTHOR data not found at {PROCTHOR_DIR}")
    assets = load_asset_sizes(PROCTHOR_DIR / "asset_sizes.json")
    out = []
    for f in FILES:
        out += list(load_houses(PROCTHOR_DIR / f, assets).houses)
    return out


def test_every_room_is_reachable_through_doors(houses) -> None:
    unreachable = []
    for h in houses:
        g = build_occupancy(h)
        comp = g.largest_component()
        cells = np.argwhere(g.navigable)
        xy = g.to_world(cells)
        for r in h.rooms:
            inside = MplPath(np.array(r.polygon)).contains_points(xy)
            if not inside.any() or not comp[cells[inside, 0], cells[inside, 1]].any():
                unreachable.append((h.id, r.id, r.room_type))
    assert unreachable == []


def test_frame_from_metadata_agent_has_valid_depth_and_walls(houses) -> None:
    pytest.importorskip("moderngl")
    from semnav.datatypes import CameraSpec
    from semnav.errors import RendererUnavailable
    from semnav.sim.render import Renderer

    cam = CameraSpec(width=160, height=120)
    with_start = [h for h in houses if h.agent_start is not None][:12]
    assert len(with_start) >= 10
    try:
        r = Renderer(with_start[0], cam)
    except RendererUnavailable as e:
        pytest.skip(str(e))
    hit_fracs = []
    with r:
        for h in with_start:
            r.load_house(h)
            x0, y0, x1, y1 = h.bounds()
            diag = math.hypot(x1 - x0, y1 - y0)
            f = r.render(h.agent_start)
            hit = np.isfinite(f.depth)
            # inside a closed house most rays hit something (windows show the sky: one start in the
            # shared files stands 0.65 m from a window that fills half the view)
            assert hit.mean() > 0.3, h.id
            hit_fracs.append(hit.mean())
            assert f.depth[hit].min() > 0.05, h.id
            walls = f.semantic == SEMANTIC_ID["wall"]
            assert walls.any(), h.id
            assert 0.3 < float(np.median(f.depth[walls])) < diag, h.id
            # the agent stands on a floor of the house: the bottom image row sees floor or furniture
            assert (f.room[-1] >= 0).mean() > 0.9, h.id
    assert float(np.mean(hit_fracs)) > 0.85


def test_oracle_succeeds_on_procthor_episodes(houses) -> None:
    pytest.importorskip("moderngl")
    from semnav.agents.oracle import OracleAgent
    from semnav.eval.runner import run_episode
    from semnav.sim.env import ObjectNavEnv, SimConfig
    from semnav.sim.episodes import SamplerConfig, sample_episodes
    from semnav.sim.houses import HouseList

    src = HouseList(houses)
    eps = sample_episodes(src, 12, seed=7, config=SamplerConfig(episodes_per_house=2))
    assert len({e.house_id for e in eps}) == 6
    with ObjectNavEnv(src, replace(SimConfig(), width=32, height=24)) as env:
        recs = [run_episode(env, OracleAgent(), e, "oracle") for e in eps]
    assert sum(r.success for r in recs) >= 11
    for r in recs:
        if r.success:
            assert r.path_length <= 1.1 * r.geodesic_distance + 0.5
