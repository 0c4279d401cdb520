"""``semnav ros2 run | sim | bench | record | replay`` (extra ``semnav[ros2]``, or a sourced system ROS 2).

See ``docs/robot.md``. Every command imports rclpy / rosbags only when it runs, so ``semnav --help`` works
without them; a missing package is one line naming the extra.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from semnav.agents import DEFAULT_AGENT
from semnav.cli.common import add_target_options, check_counts, run_config, sampled, with_agents
from semnav.errors import SemNavError

MODES = ("goal_pose", "cmd_vel", "discrete")


def add_ros2(sub: Any) -> None:
    """The ``ros2`` command group."""
    r = sub.add_parser("ros2", help="semnav on ROS 2: the node, the simulator as a ROS 2 robot, the closed-loop "
                       "bench, bags (semnav[ros2]; see docs/robot.md)")
    rs = r.add_subparsers(dest="ros2_command", required=True, parser_class=type(r))
    run = rs.add_parser("run", help="the node: cameras + odometry in, goal poses / velocities / actions out")
    run.add_argument("--target", default=None, help="the first search's category (later ones: /semnav/target)")
    run.add_argument("--agent", default=None, metavar="VARIANT", help=f"agent variant (default {DEFAULT_AGENT})")
    run.add_argument("--params", default=None, metavar="FILE.yaml", help="settings file (topics, mounts, robot.*, agent.*)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="a setting, e.g. robot.mode=goal_pose, node.topics.rgb=/cam/image, agent.planner.name=greedy")
    run.add_argument("--mode", choices=MODES, default=None, help="command mode (robot.mode)")
    run.add_argument("--sim-time", action="store_true", help="take the time from /clock (semnav ros2 sim)")
    run.add_argument("--namespace", default=None, help="the node's namespace (relative topics resolve in it)")
    run.set_defaults(func=cmd_run)
    for name, text in (("sim", "the embedded simulator as a ROS 2 robot (driven by a node on the same topics)"),
                       ("bench", "the sim and the node as two processes over the middleware; writes a run folder"),
                       ("record", "the sim's topics and the node's decisions of N episodes into a rosbag2 bag (no ROS)")):
        p = rs.add_parser(name, help=text)
        _episode_options(p, name)
        p.set_defaults(func={"sim": cmd_sim, "bench": cmd_bench, "record": cmd_record}[name])
    rp = rs.add_parser("replay", help="run the node open-loop on a bag (any robot's); a video of its maps and the "
                       "commands it would have sent")
    rp.add_argument("bag", help="a rosbag2 folder (or a ROS 1 .bag)")
    rp.add_argument("--target", default=None, help="the category (default: the bag's /semnav/target messages)")
    rp.add_argument("--agent", default=None, metavar="VARIANT", help="agent variant")
    rp.add_argument("--params", default=None, metavar="FILE.yaml",
                    help="the node's settings (default: the bag's semnav_params.yaml when it has one)")
    rp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a setting, as for `ros2 run`")
    for key in ("rgb", "depth", "rgb-info", "depth-info", "odom"):
        rp.add_argument(f"--{key}", default=None, metavar="TOPIC", help=f"the bag's {key} topic")
    rp.add_argument("--out", required=True, help="output folder: replay.mp4, decisions.jsonl, commands.jsonl")
    rp.set_defaults(func=cmd_replay)


def _episode_options(p: argparse.ArgumentParser, name: str) -> None:
    p.add_argument("--episodes", type=int, default=None, help="number of episodes (default 10)")
    p.add_argument("--seed", type=int, default=0, help="episode sampling seed (default 0)")
    p.add_argument("--houses", default=None, help="'procedural' (default), a ProcTHOR .jsonl.gz / .json file or folder")
    p.add_argument("--asset-sizes", default=None, help="ProcTHOR asset sizes JSON (with --houses PATH)")
    p.add_argument("--semmap", default=None, metavar="PATH", help="SemExp semantic maps (instead of --houses)")
    p.add_argument("--agent", default=None, metavar="SPEC", help=f"VARIANT[@LABEL][:KEY=VALUE,...] (default {DEFAULT_AGENT})")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override, e.g. sim.width=320")
    p.add_argument("--mode", choices=MODES, default="discrete", help="command mode (default discrete)")
    p.add_argument("--camera-hz", type=float, default=5.0, help="images per sim second in goal_pose / cmd_vel (default 5)")
    add_target_options(p)
    if name == "record":
        p.add_argument("--out", required=True, help="the bag folder (must not exist)")
        return
    p.add_argument("--out", required=name == "bench", default=None, help="run folder (records, summary)")
    p.add_argument("--namespace", default=None, help="ROS namespace of the topics" +
                   (" (default: one of its own per bench)" if name == "bench" else ""))
    p.add_argument("--dds-profile", default=None, metavar="FILE",
                   help="Fast DDS profile for the ROS 2 processes (default: semnav's shared-memory-only profile; "
                        "'' for the environment's own)")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: random in 0-101)")


def _plan(args: argparse.Namespace) -> Any:
    """The :class:`~semnav.ros2.bench.Ros2Plan` of the episode options."""
    from semnav.eval.agents import label_overrides
    from semnav.ros2.bench import Ros2Plan
    from semnav.ros2.simcore import SimBridgeConfig

    check_counts(args.episodes)
    cfg, labels = with_agents(run_config(args.set), [args.agent] if args.agent else None, None, DEFAULT_AGENT)
    if args.semmap:
        from semnav.cli.run import _semmap_plan

        houses, ident, episodes, _ = _semmap_plan(args, cfg)
    else:
        houses, ident, episodes, _ = sampled(args, cfg, args.episodes or 10)
    variant, overrides = label_overrides(labels[0], cfg)
    if not args.camera_hz > 0:
        raise SemNavError(f"--camera-hz must be > 0, got {args.camera_hz}")
    return Ros2Plan(cfg, labels[0], variant, overrides, houses, dict(ident, seed=args.seed), tuple(episodes), args.mode,
                    bridge=SimBridgeConfig(mode=args.mode, camera_hz=args.camera_hz))


def cmd_run(args: argparse.Namespace) -> int:
    from semnav.ros2.node import run_node
    from semnav.ros2.settings import load_settings

    sets = list(args.set) + ([f"robot.mode={args.mode}"] if args.mode else [])
    settings = load_settings(args.params, sets, args.target, args.agent)
    return run_node(settings, namespace=args.namespace, use_sim_time=args.sim_time)


def cmd_sim(args: argparse.Namespace) -> int:
    from semnav.ros2.bench import dds_env, default_profile, run_over_ros

    plan = _plan(args)
    folder = _folder(args, plan, "ros2-sim") if args.out else None
    env = dds_env(default_profile(args.dds_profile), args.domain_id)
    print(f"semnav ros2 sim: ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}; drive it with: semnav ros2 run --sim-time "
          f"--mode {args.mode}" + (f" --namespace {args.namespace}" if args.namespace else ""), file=sys.stderr)
    records = run_over_ros(plan, folder, env, args.namespace, spawn=False)
    return _finish(folder, records)


def cmd_bench(args: argparse.Namespace) -> int:
    from semnav.ros2.bench import bench_namespace, dds_env, default_profile, run_over_ros

    plan = _plan(args)
    folder = _folder(args, plan, "ros2-bench")
    env = dds_env(default_profile(args.dds_profile), args.domain_id)
    records = run_over_ros(plan, folder, env, args.namespace or bench_namespace(), spawn=True, out_dir=Path(args.out))
    return _finish(folder, records)


def _folder(args: argparse.Namespace, plan: Any, command: str) -> Any:
    from semnav.eval.evaluate import check_out_dir
    from semnav.ros2.runs import RunFolder

    out = Path(args.out)
    check_out_dir(out)
    return RunFolder(out, command, plan.cfg, plan.label, plan.episodes, plan.source,
                     {"ros2": {"mode": plan.mode, "camera_hz": plan.bridge.camera_hz}})


def _finish(folder: Any, records: list[Any]) -> int:
    from semnav.outcomes.metrics import spl as spl_of

    if folder is not None:
        records = folder.all_records(records)
    n = len(records)
    sr = sum(r.success for r in records) / n if n else 0.0
    spl = sum(spl_of(r) for r in records) / n if n else 0.0
    if folder is not None:
        figures = folder.finish()
        print(json.dumps({"episodes": n, "sr": round(sr, 4), "spl": round(spl, 4), **figures}, indent=1))
        print(f"results in {folder.out.resolve()}", file=sys.stderr)
    else:
        print(json.dumps({"episodes": n, "sr": round(sr, 4), "spl": round(spl, 4)}))
    return 0


def cmd_record(args: argparse.Namespace) -> int:
    from semnav.ros2._require import require_rosbags
    from semnav.ros2.bag import record_episodes

    require_rosbags()
    plan = _plan(args)
    if Path(args.out).exists():
        raise SemNavError(f"{args.out} exists: a bag is written into a new folder")
    records = record_episodes(plan, Path(args.out))
    print(f"bag in {Path(args.out).resolve()}; replay it with: semnav ros2 replay {args.out} --out DIR", file=sys.stderr)
    return _finish(None, records)


def cmd_replay(args: argparse.Namespace) -> int:
    from semnav.ros2.replay import replay_command

    return replay_command(args)


__all__ = ["MODES", "add_ros2"]
