"""``semnav bench robot``: SR / SPL of the robot interface's modes in-process vs ``semnav eval``, same episodes.

Each mode (``eval``: the discrete env as ``semnav eval`` runs it; ``discrete``, ``cmd_vel``, ``goal_pose``:
:class:`~semnav.robot.runner.RobotRunner` on :class:`~semnav.sim.continuous.ContinuousSim`) runs the
same episodes with eval's per-episode seeds; one JSON line per episode and one summary line per mode.
``--set`` takes eval's keys (``sim.*``, ``agent.*``, ...) and the bench's own ``robot.*``,
``kinematics.*`` and ``max_time_s`` (:class:`~semnav.eval.robot_loop.RobotBenchConfig`). CPU time is
``time.process_time`` of this process (rendering included).

    semnav bench robot --episodes 20 --set sim.width=320 --set sim.height=240
    semnav bench robot --houses ../shared/data/procthor/procthor-gen-houses27.jsonl.gz --mode cmd_vel
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence

from semnav.config import parse_overrides
from semnav.datasets.sources import house_source
from semnav.eval.robot_loop import BENCH_MODES, RobotBenchConfig, bench_robot
from semnav.eval.run_config import RunConfig
from semnav.sim.episodes import sample_episodes

BENCH_SECTIONS = ("robot", "kinematics", "max_time_s")


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the options, run, print JSON lines (and write them to ``--out``)."""
    p = argparse.ArgumentParser(prog="semnav bench robot", description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=20, help="episodes (default 20)")
    p.add_argument("--seed", type=int, default=0, help="episode sampling seed (default 0)")
    p.add_argument("--houses", default="procedural", help="as `semnav eval --houses` (default procedural)")
    p.add_argument("--asset-sizes", default=None, help="as `semnav eval --asset-sizes`")
    p.add_argument("--agent", default="semnav", help="agent name (default semnav)")
    p.add_argument("--mode", action="append", choices=BENCH_MODES, help=f"repeatable; default all: {', '.join(BENCH_MODES)}")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="eval's keys, robot.*, kinematics.*")
    p.add_argument("--out", default=None, help="also write the JSON lines to this file")
    args = p.parse_args(list(argv) if argv is not None else None)
    over = parse_overrides(args.set)
    bench = RobotBenchConfig.from_overrides({k: over.pop(k) for k in BENCH_SECTIONS if k in over})
    cfg = RunConfig.from_overrides(over)
    houses, _ = house_source(args.houses, args.asset_sizes, cfg.procedural, cfg.procthor)
    sim = cfg.sim
    specs = sample_episodes(houses, args.episodes, args.seed, cfg.sampler, sim.occupancy, sim.camera_height,
                            sim.success_distance, sim.visibility)
    out = open(args.out, "w", encoding="utf-8") if args.out else None  # noqa: SIM115 - closed below
    try:
        for row in bench_robot(houses, specs, cfg, bench, args.agent, args.mode or BENCH_MODES, args.seed):
            line = json.dumps(row)
            print(line, flush=True)
            if out is not None:
                out.write(line + "\n")
                out.flush()
    finally:
        if out is not None:
            out.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
