"""Command line: ``semnav demo | eval | report | bench``.

Every error a user can cause (bad option, bad file, missing optional package, no EGL) ends in one
clear line on stderr and exit status 2, not a traceback.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

from semnav.config import from_mapping, parse_overrides
from semnav.errors import SemNavError
from semnav.sim.env import SimConfig
from semnav.sim.episodes import SamplerConfig

log = logging.getLogger("semnav")


@dataclass(frozen=True)
class RunConfig:
    """Everything ``--set`` can change: ``sim.*``, ``sampler.*`` and ``agent.*``, plus the run's agents.

    ``agent.*`` are overrides of the agents' own configs (e.g. ``agent.planner.name=greedy``,
    ``agent.planner.success_cost=2``, ``agent.detector.false_positive_rate=0.1``), applied to every
    agent that has the key and checked against its config class when it is built (unknown keys are
    an error naming the nearest). ``agents`` holds each label's variant and own overrides
    (``--agent VARIANT@LABEL:KEY=VALUE`` or ``--agents FILE``; see :mod:`semnav.eval.agents`).
    """

    sim: SimConfig = field(default_factory=SimConfig)
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    agent: dict[str, Any] = field(default_factory=dict)
    agents: dict[str, Any] = field(default_factory=dict)


def _run_config(sets: list[str]) -> RunConfig:
    over = parse_overrides(sets)
    if "agents" in over:
        raise SemNavError("--set agents.* is not a setting: give agents with --agent or --agents FILE")
    return from_mapping(RunConfig, over)


def _with_agents(cfg: RunConfig, agent_args: list[str] | None, agents_file: str | None,
                 default: str) -> tuple[RunConfig, list[str]]:
    """The run config with its ``agents`` section from ``--agent`` specs and ``--agents FILE``; the labels."""
    from dataclasses import replace

    from semnav.eval.agents import AgentSpec, load_agents_file, resolve_specs

    specs = [AgentSpec.parse(a) for a in (agent_args or [])]
    if agents_file:
        specs += load_agents_file(agents_file)
    if not specs:
        specs = [AgentSpec(default, default)]
    seen: dict[str, AgentSpec] = {}
    for s in specs:
        if s.label in seen and seen[s.label] == s:
            continue  # the same --agent twice: once
        if s.label in seen:
            raise SemNavError(f"agent label {s.label!r} is given twice with different settings")
        seen[s.label] = s
    resolved = resolve_specs(list(seen.values()), cfg.agent)
    return replace(cfg, agents=resolved), list(seen)


from semnav.agents import DEFAULT_AGENT  # noqa: E402  (agent used by demo and by eval without --agent)


def _check_counts(args: argparse.Namespace) -> None:
    for name in ("episodes", "workers", "save_videos"):
        v = getattr(args, name, None)
        low = 0 if name == "save_videos" else 1
        if v is not None and v < low:
            raise SemNavError(f"--{name.replace('_', '-')} must be >= {low}, got {v}")


def cmd_eval(args: argparse.Namespace) -> int:
    from semnav.eval.evaluate import EvalPlan, run_eval
    from semnav.eval.report import SUMMARY_MD
    from semnav.eval.sources import house_source
    from semnav.sim.episodes import sample_episodes

    cfg, agents = _with_agents(_run_config(args.set), args.agent, args.agents, DEFAULT_AGENT)
    _check_counts(args)
    houses, ident = house_source(args.houses, args.asset_sizes)
    episodes = sample_episodes(houses, args.episodes, args.seed, cfg.sampler, cfg.sim.occupancy, cfg.sim.camera_height)
    out = Path(args.out)
    plan = EvalPlan(agents=tuple(agents), episodes=tuple(episodes), out_dir=out, run_config=cfg, houses=houses,
                    source=ident, seed=args.seed, workers=args.workers, save_videos=args.save_videos,
                    force=args.force, retry_errors=args.retry_errors, progress=not args.quiet)
    run_eval(plan)
    print((out / SUMMARY_MD).read_text(encoding="utf-8"))
    print(f"results in {out.resolve()}", file=sys.stderr)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from semnav.eval.report import PLOTS_DIR, SUMMARY_JSON, SUMMARY_MD, write_report

    run_dir = Path(args.dir)
    if not run_dir.is_dir():
        raise SemNavError(f"{args.dir}: no such folder")
    if args.topdown < 0:
        raise SemNavError(f"--topdown must be >= 0, got {args.topdown}")
    write_report(run_dir)
    written = [run_dir / SUMMARY_JSON, run_dir / SUMMARY_MD, run_dir / PLOTS_DIR]
    if args.topdown:
        from semnav.eval.pictures import draw_topdowns

        written += draw_topdowns(run_dir, args.topdown)
    print((run_dir / SUMMARY_MD).read_text(encoding="utf-8"))
    for p in written:
        print(f"wrote {p.resolve()}", file=sys.stderr)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    import shutil

    from semnav.eval.evaluate import EPISODES_FILENAME, VIDEOS_DIR, EvalPlan, run_eval
    from semnav.eval.failures import classify
    from semnav.eval.metrics import EpisodeRecord
    from semnav.eval.records import RECORDS_FILENAME, RecordFile
    from semnav.eval.report import CONFIG_JSON, PLOTS_DIR, SUMMARY_JSON, SUMMARY_MD, write_json
    from semnav.sim.episodes import sample_episodes
    from semnav.sim.houses import ProceduralHouses

    cfg, labels = _with_agents(_run_config(args.set), [args.agent] if args.agent else None, None, DEFAULT_AGENT)
    agent = labels[0]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in (RECORDS_FILENAME, CONFIG_JSON, EPISODES_FILENAME, SUMMARY_JSON, SUMMARY_MD, "episode.mp4",
                 "episode.gif", "topdown.png", "episode.json"):
        (out / name).unlink(missing_ok=True)  # a demo always starts afresh
    shutil.rmtree(out / VIDEOS_DIR, ignore_errors=True)
    houses = ProceduralHouses()
    spec = sample_episodes(houses, 1, args.seed, cfg.sampler, cfg.sim.occupancy, cfg.sim.camera_height)[0]
    plan = EvalPlan(agents=(agent,), episodes=(spec,), out_dir=out, run_config=cfg, houses=houses,
                    source={"houses": "procedural", "asset_sizes": None}, seed=args.seed, workers=1, save_videos=1,
                    progress=False)
    run_eval(plan)
    row = RecordFile(out / RECORDS_FILENAME).load().rows[0]
    if "error" in row:
        raise SemNavError(f"the demo episode crashed: {row['error']} (traceback in {out / RECORDS_FILENAME})")
    media = out / VIDEOS_DIR / agent
    written = []
    for src in sorted(media.glob(f"{spec.episode_id}.*")):
        dst = out / ("topdown.png" if src.suffix == ".png" else f"episode{src.suffix}")
        src.replace(dst)
        written.append(dst)
    shutil.rmtree(out / VIDEOS_DIR, ignore_errors=True)
    rec = EpisodeRecord.from_json(row)
    extra = rec.extra or {}
    episode = {"episode_id": rec.episode_id, "house_id": rec.house_id, "target": rec.object_category,
               "agent": rec.agent, "success": rec.success, "outcome": classify(rec), "spl": row["spl"],
               "soft_spl": row["soft_spl"], "steps": rec.steps, "path_length_m": rec.path_length,
               "geodesic_distance_m": rec.geodesic_distance, "distance_to_goal_m": row["distance_to_goal"],
               "wall_time_s": extra.get("wall_s")}
    write_json(out / "episode.json", episode)
    written += [out / "episode.json", out / SUMMARY_JSON, out / SUMMARY_MD, out / CONFIG_JSON,
                out / RECORDS_FILENAME, out / PLOTS_DIR]
    print(json.dumps(episode, indent=2))
    print("demo outputs:")
    for p in written:
        print(f"  {p.resolve()}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    if args.what == "sim":
        from semnav.sim.bench import bench_sim

        for row in bench_sim(frames=args.frames):
            print(json.dumps(row))
        return 0
    mod = _benchmark_module(args.what)
    if hasattr(mod, "main"):
        return int(mod.main([]) or 0)
    print(json.dumps(getattr(mod, f"bench_{args.what}")(), indent=2))
    return 0


def _benchmark_module(what: str) -> Any:
    """Load ``benchmarks/bench_<what>.py`` from the source checkout (benchmarks are not installed)."""
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "benchmarks" / f"bench_{what}.py"
    if not path.is_file():
        raise SemNavError(f"benchmark script {path} not found: `semnav bench {what}` runs from a source checkout")
    spec = importlib.util.spec_from_file_location(f"semnav_bench_{what}", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``semnav: error: ...``, exit status 2), like every other error."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"semnav: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="semnav", description="Zero-shot object-goal navigation (SemNav) on an embedded simulator.")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    e = sub.add_parser("eval", help="run agents on sampled episodes; write episodes.jsonl, summary.json/.md, plots")
    e.add_argument("--agent", action="append", default=None, metavar="SPEC",
                   help="VARIANT[@LABEL][:KEY=VALUE,...], e.g. semnav or semnav@noisy:scorer.noise_sigma=0.2 "
                        f"(repeatable: all run on the same episodes); default {DEFAULT_AGENT}")
    e.add_argument("--agents", default=None, metavar="FILE",
                   help="YAML file of agents: label -> {variant, set: {key: value}} (with or instead of --agent)")
    e.add_argument("--episodes", type=int, default=10, help="number of episodes (default 10)")
    e.add_argument("--seed", type=int, default=0, help="episode sampling seed (default 0)")
    e.add_argument("--houses", default="procedural", help="'procedural' or a ProcTHOR .jsonl.gz / .json file")
    e.add_argument("--asset-sizes", default=None, help="ProcTHOR asset sizes JSON (with --houses PATH)")
    e.add_argument("--workers", type=int, default=1, help="worker processes (default 1); results do not depend on it")
    e.add_argument("--out", required=True, help="output folder; re-running the same command resumes it")
    e.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override, e.g. sim.width=160")
    e.add_argument("--save-videos", type=int, default=0, metavar="K",
                   help="video + top-down PNG of the first K episodes of each agent (default 0)")
    e.add_argument("--force", action="store_true", help="resume into a folder whose config differs")
    e.add_argument("--retry-errors", action="store_true",
                   help="run episodes with error records again (by default errors are final)")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    e.set_defaults(func=cmd_eval)

    r = sub.add_parser("report", help="rebuild summary.json, summary.md and plots of a run folder from episodes.jsonl")
    r.add_argument("dir", help="run folder (written by semnav eval)")
    r.add_argument("--topdown", type=int, default=0, metavar="N",
                   help="also draw top-down PNGs of the first N episodes of each outcome per agent")
    r.set_defaults(func=cmd_report)

    d = sub.add_parser("demo", help="one episode in a procedural house; writes a video, a top-down PNG and a summary")
    d.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    d.add_argument("--seed", type=int, default=0, help="episode sampling seed (default 0)")
    d.add_argument("--agent", default=None, metavar="SPEC",
                   help=f"VARIANT[@LABEL][:KEY=VALUE,...] (default {DEFAULT_AGENT})")
    d.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override, e.g. sim.width=160")
    d.set_defaults(func=cmd_demo)

    b = sub.add_parser("bench", help="print benchmark figures as JSON lines")
    b.add_argument("what", choices=["sim", "planner", "mapping", "scoring"], help="what to benchmark")
    b.add_argument("--frames", type=int, default=200, help="frames per measurement (sim)")
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, or a usage error already printed in one line
        return int(e.code or 0)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args))
    except SemNavError as e:
        print(f"semnav: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("semnav: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
