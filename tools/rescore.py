"""Re-score an eval folder's records under this checkout's success regions.

    python tools/rescore.py RUN_DIR OUT.jsonl [--houses procedural|PATH --asset-sizes FILE]

The agents' actions do not depend on the success test (an episode ends at STOP or at the step limit), so a
record re-scored here is what the run would have measured with today's regions: success = stopped inside
today's region at the last position of the recorded trajectory; ``distance_to_goal`` and
``geodesic_distance`` are recomputed. The episodes are sampled again from the run's own ``config.json``
(seed, count, sampler); records whose episode is no longer drawn the same way are dropped with a warning.
The records are read as ``semnav report`` reads them (:func:`semnav.eval.folder.run_records`): a bad line
is refused in one line (exit 2), and records that are not of the run are set aside with a warning.
Not for the oracle, whose actions do aim at the regions of its day. Used for the paired comparisons in
docs/results.md.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import numpy as np

from semnav.datasets.sources import house_source
from semnav.errors import SemNavError
from semnav.eval.folder import run_records
from semnav.eval.records import is_error
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import SamplerConfig, sample_episodes

log = logging.getLogger("rescore")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("--houses", default="procedural")
    p.add_argument("--asset-sizes", default=None)
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    cfg_json = json.loads((args.run_dir / "config.json").read_text())
    src = cfg_json.get("source", {})
    seed = int(src.get("seed", 0))
    try:
        recs = run_records(args.run_dir)
    except SemNavError as e:
        log.error("%s", e)
        return 2
    recs.warn(args.run_dir)
    ids = {d["episode_id"] for d in recs.rows}
    houses, _ = house_source(args.houses, args.asset_sizes)
    sim = SimConfig()
    episodes = {e.episode_id: e for e in sample_episodes(houses, len(ids), seed, SamplerConfig(), sim.occupancy,
                                                                 sim.camera_height, sim.success_distance,
                                                                 sim.visibility)}
    env = ObjectNavEnv(houses, sim)
    changed = dropped = 0
    with args.out.open("w") as f:
        for d in recs.rows:
            e = episodes.get(d["episode_id"])
            if is_error(d) or e is None:
                dropped += e is None
                continue
            old_start = d["extra"]["trajectory"][0][:2]
            if np.hypot(old_start[0] - e.start_position[0], old_start[1] - e.start_position[1]) > 1e-3:
                log.warning("%s: the start moved since the run; dropped", d["episode_id"])
                dropped += 1
                continue
            goal = env.task_for(e).goal(e.object_category)
            xy = np.array(d["extra"]["trajectory"][-1][:2])
            success = bool(d["stopped"] and goal.is_success(xy))
            changed += success != d["success"]
            d.update(success=success, distance_to_goal=float(goal.distance_at(xy)), geodesic_distance=float(e.geodesic_distance))
            f.write(json.dumps(d) + "\n")
    env.close()
    log.info("success changed in %d records; %d dropped", changed, dropped)
    return 0


if __name__ == "__main__":
    sys.exit(main())
