"""The commands that run episodes: ``eval``, ``sweep``, ``demo`` and ``export-habitat-dataset``."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Any

from semnav.agents import DEFAULT_AGENT
from semnav.cli.common import (
    add_target_options,
    check_counts,
    check_run_options,
    config_errors,
    eval_plan,
    finish,
    run_config,
    sampled,
    seed_value,
    sets_section,
    with_agents,
)
from semnav.errors import SemNavError
from semnav.eval.run_config import RunConfig
from semnav.viz.view_rows import BATCH_STEPS

log = logging.getLogger("semnav")

def cmd_eval(args: argparse.Namespace) -> int:
    from semnav.eval.evaluate import check_out_dir, run_eval
    from semnav.eval.report import SUMMARY_MD

    out = Path(args.out)
    check_out_dir(out)
    check_run_options(args)
    env_factory = None
    extra: dict[str, Any] = {}
    draw = ""
    if args.env == "habitat":
        cfg, agents, houses, ident, episodes, env_factory = _habitat_plan(args)
    else:
        if args.habitat_config or args.habitat_set:
            raise SemNavError("--habitat-config and --habitat-set go with --env habitat")
        cfg, agents = with_agents(run_config(args.set), args.agent, args.agents, DEFAULT_AGENT)
        if args.semmap:
            houses, ident, episodes, imported = _semmap_plan(args, cfg)
            extra[SEMMAP_IMPORT_JSON] = imported
            draw = imported["draw"]["describe"]
        else:
            houses, ident, episodes, files = sampled(args, cfg, args.episodes or 10)
            extra.update(files)
    plan = eval_plan(args, agents, episodes, cfg, houses, ident, env_factory=env_factory, extra_files=extra,
                     view=_view_target(args), episode_draw=draw)
    summary = run_eval(plan)
    return finish(summary, agents, out / SUMMARY_MD, f"results in {out.resolve()}")


def _view_target(args: argparse.Namespace) -> Any:
    """The live view of ``--view`` / ``--view-save`` (a :class:`~semnav.viz.live_view.ViewTarget`), or None;
    refused here, before anything runs, when it cannot work (no rerun-sdk, no display, two targets)."""
    if not args.view and args.view_save is None:
        if args.view_batch is not None:
            raise SemNavError("--view-batch goes with --view or --view-save")
        return None
    if args.view and args.view_save is not None:
        raise SemNavError("--view and --view-save: choose one (a viewer window, or a file)")
    from semnav.viz.live_view import ViewTarget, check_view_target

    batch = BATCH_STEPS if args.view_batch is None else args.view_batch
    target = ViewTarget(save=None if args.view else Path(args.view_save), batch_steps=batch)
    check_view_target(target)
    return target


def cmd_sweep(args: argparse.Namespace) -> int:
    """``semnav sweep``: the agents over a grid of ``agent.*`` settings in one evaluation (:mod:`semnav.eval.sweep`)."""
    from semnav.eval.evaluate import check_out_dir
    from semnav.eval.sweep import SWEEP_MD, expand, parse_grids, run_sweep, sweep_size

    out = Path(args.out)
    check_out_dir(out)
    check_run_options(args)
    with config_errors():
        axes = parse_grids(args.grid)
    cfg, agents = with_agents(run_config(args.set), args.agent, args.agents, DEFAULT_AGENT)
    size, shape = sweep_size(len(agents), axes)
    cfg.limits.check_sweep(size, shape)  # before the labels are made
    count = args.episodes or 10
    cfg.limits.check_episodes(count)
    with config_errors():
        cfg, sweep = expand(cfg, agents, axes)
    labels = list(sweep.labels)
    houses, ident, episodes, files = sampled(args, cfg, count)

    def starting() -> None:  # everything checked: the size, before the first episode
        print(f"sweep: {shape} = {size} labels, {len(episodes)} episodes each: {size * len(episodes)} episode runs",
              file=sys.stderr)

    summary = run_sweep(eval_plan(args, labels, episodes, cfg, houses, ident, command="sweep", extra_files=files), sweep,
                        starting)
    return finish(summary, labels, out / SWEEP_MD,
                   f"results in {out.resolve()} (sweep.md, sweep.png; summary.md has every label's details)")


SEMMAP_IMPORT_JSON = "import.json"
"""What ``eval --semmap`` writes beside ``config.json``: ``total``, ``imported``, ``skipped`` (each with its
scene, floor, episode id and reason), ``run`` (how many episodes this invocation runs) and ``draw`` (how they
were chosen: :meth:`~semnav.datasets.semmap.episodes.EpisodeDraw.to_json`)."""


def _semmap_plan(args: argparse.Namespace, cfg: RunConfig) -> tuple[Any, dict[str, Any], list[Any], dict[str, Any]]:
    """Houses, source identity, episodes and ``import.json`` of ``eval --semmap PATH`` (:mod:`semnav.datasets.semmap`).

    The walls are placed for the run's ``sim.agent_radius``; every episode of the split's files is imported
    (the skipped ones with their reason); all of them run, or ``--episodes N`` of them drawn with ``--seed`` and
    spread over scenes and floors (:func:`~semnav.datasets.semmap.episodes.draw_episodes`).
    """
    if args.houses is not None or args.asset_sizes:
        raise SemNavError("--semmap and --houses are two house sources: give one of them")
    if sets_section(args.set, "sampler"):
        raise SemNavError("with --semmap the episodes come from the split's episode files: sampler.* settings do not apply")
    if args.targets is not None or args.split is not None:
        raise SemNavError("with --semmap the episodes (and their targets) come from the split's episode files, not "
                          "--targets or --split")
    from semnav.datasets.semmap.episodes import draw_episodes, import_episodes
    from semnav.datasets.semmap.source import semmap_source

    sim = cfg.sim
    houses, ident, content = semmap_source(args.semmap, cfg.semmap, limits=cfg.limits)
    result = import_episodes(houses, content, sim.occupancy, sim.camera_height, sim.success_distance, sim.visibility)
    if not result.episodes:
        first = f" (first: {result.skipped[0].reason})" if result.skipped else ""
        raise SemNavError(f"--semmap {args.semmap}: none of its {result.total} episodes could be imported{first}")
    draw = draw_episodes(result.episodes, args.episodes, args.seed, {h: m.scene for h, m in houses.maps().items()})
    episodes = list(draw.episodes)
    report = {"semmap": ident["semmap"], "episodes_dir": ident["semmap_episodes"], **result.to_json(), "run": len(episodes),
              "draw": draw.to_json()}
    print(f"semmap: imported {len(result.episodes)} of {result.total} episodes ({len(result.skipped)} skipped, reasons "
          f"in {SEMMAP_IMPORT_JSON}); running {draw.describe()}", file=sys.stderr)
    return houses, ident, episodes, report


def _habitat_plan(args: argparse.Namespace) -> tuple[Any, list[str], Any, dict[str, Any], list[Any], Any]:
    """Run config, agents, houses, source identity, episodes and env factory of ``eval --env habitat``."""
    from dataclasses import replace

    if not args.habitat_config:
        raise SemNavError("--env habitat needs --habitat-config CONFIG (a habitat-lab YAML; see docs/habitat.md)")
    if sets_section(args.set, "sim"):
        raise SemNavError("with --env habitat the robot and camera come from the habitat config: change them with "
                          "--habitat-set habitat.simulator...=VALUE, not --set sim.*")
    if args.houses not in (None, "procedural") or args.asset_sizes or args.semmap:
        raise SemNavError("with --env habitat the scenes come from the habitat dataset, not --houses or --semmap")
    if args.targets is not None or args.split is not None:
        raise SemNavError("with --env habitat the episodes (and their targets) come from the habitat dataset, not "
                          "--targets or --split")
    from semnav.envs.habitat.embodiment import sim_config_from_habitat
    from semnav.envs.habitat.env import HabitatEnvFactory, habitat_config, load_episodes

    hcfg = habitat_config(args.habitat_config, args.habitat_set)
    sim = sim_config_from_habitat(hcfg)
    cfg, agents = with_agents(run_config(args.set), args.agent, args.agents, DEFAULT_AGENT)
    cfg = replace(cfg, sim=sim)
    _, episodes = load_episodes(hcfg, cfg.limits)
    if args.episodes:
        episodes = episodes[: args.episodes]
    path = Path(args.habitat_config)
    where = str(path.resolve()) if path.exists() else str(args.habitat_config)
    ident = {"env": "habitat", "habitat_config": where, "habitat_set": list(args.habitat_set)}
    factory = HabitatEnvFactory(where, tuple(args.habitat_set))
    return cfg, agents, None, ident, episodes, factory


def cmd_export_habitat(args: argparse.Namespace) -> int:
    from semnav.datasets.habitat.objectnav import export_dataset

    check_counts(args.episodes)
    cfg = run_config(args.set)
    if cfg.agent:
        raise SemNavError("export-habitat-dataset takes sim.* and sampler.* settings, not agent.*")
    houses, ident, episodes, _ = sampled(args, cfg, args.episodes)
    path = export_dataset(houses, ident, episodes, args.out, cfg.sim, args.dataset_split or args.split or "val",
                          args.format)
    print(path)
    print(f"{len(episodes)} episodes; run them with: semnav eval --env habitat --habitat-config {path} --out DIR",
          file=sys.stderr)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    import shutil

    from semnav.eval.agents import build_agent
    from semnav.eval.evaluate import (
        EPISODES_FILENAME,
        VIDEOS_DIR,
        EvalPlan,
        check_out_dir,
        folder_command,
        folder_errors,
        lock_folder,
        owner_text,
        run_eval,
    )
    from semnav.eval.records import RECORDS_FILENAME, RecordFile
    from semnav.eval.report import CONFIG_JSON, PLOTS_DIR, SUMMARY_JSON, SUMMARY_MD
    from semnav.sim.episodes import sample_episodes
    from semnav.sim.houses import ProceduralHouses

    out = Path(args.out)
    check_out_dir(out)
    cfg, labels = with_agents(run_config(args.set), [args.agent] if args.agent else None, None, DEFAULT_AGENT)
    agent = labels[0]
    houses = ProceduralHouses(cfg.procedural)
    spec = sample_episodes(houses, 1, args.seed, cfg.sampler, cfg.sim.occupancy, cfg.sim.camera_height,
                           cfg.sim.success_distance, cfg.sim.visibility)[0]
    plan = EvalPlan(agents=(agent,), episodes=(spec,), out_dir=out, run_config=cfg, houses=houses,
                    source={"houses": "procedural", "asset_sizes": None}, seed=args.seed, workers=1, save_videos=1,
                    progress=False, agent_factory=build_agent, command="demo", view=_view_target(args))
    build_agent(agent, cfg)  # a bad agent or override: refused before the folder is touched
    with lock_folder(out):  # before anything in the folder is read, deleted or written
        owner = folder_command(out)
        if owner not in (None, "demo"):
            what = owner_text(owner)
            if not args.force:
                raise SemNavError(f"{out} holds {what}; a demo would replace them: use another --out, or --force")
            log.warning("%s holds %s; replacing them with the demo's (--force)", out, what)
        with folder_errors(out):
            for name in (RECORDS_FILENAME, CONFIG_JSON, EPISODES_FILENAME, SUMMARY_JSON, SUMMARY_MD, "episode.mp4",
                         "episode.gif", "topdown.png", "episode.json"):
                (out / name).unlink(missing_ok=True)  # a demo always starts afresh
            for folder in (VIDEOS_DIR, PLOTS_DIR, "topdown"):
                if (out / folder).is_dir():
                    shutil.rmtree(out / folder)
        run_eval(plan)
        row = RecordFile(out / RECORDS_FILENAME).load().rows[0]
        if "error" in row:
            raise SemNavError(f"the demo episode crashed: {row['error']} (traceback in {out / RECORDS_FILENAME})")
        media = out / VIDEOS_DIR / agent
        written = []
        with folder_errors(out):
            for src in sorted(media.glob(f"{spec.episode_id}.*")):
                dst = out / ("topdown.png" if src.suffix == ".png" else f"episode{src.suffix}")
                src.replace(dst)
                written.append(dst)
            shutil.rmtree(out / VIDEOS_DIR, ignore_errors=True)
            _write_demo_episode(out, row, written)
    return 0


def _write_demo_episode(out: Path, row: dict[str, Any], written: list[Path]) -> None:
    """Write ``episode.json`` of the demo's record and print it and the demo's outputs."""
    from semnav.eval.records import RECORDS_FILENAME
    from semnav.eval.report import CONFIG_JSON, PLOTS_DIR, SUMMARY_JSON, SUMMARY_MD, write_json
    from semnav.outcomes.failures import classify
    from semnav.outcomes.metrics import EpisodeRecord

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


def add_run_options(p: argparse.ArgumentParser, command: str) -> None:
    """The options ``eval`` and ``sweep`` share: agents, episodes and their houses, workers, the folder."""
    sweep = command == "sweep"
    p.add_argument("--agent", action="append", default=None, metavar="SPEC",
                   help="VARIANT[@LABEL][:KEY=VALUE,...], e.g. semnav or semnav@noisy:scorer.noise_sigma=0.2 "
                        f"(repeatable: all run on the same episodes{', each at every setting' if sweep else ''}); "
                        f"default {DEFAULT_AGENT}")
    p.add_argument("--agents", default=None, metavar="FILE",
                   help="YAML file of agents: label -> {variant, set: {key: value}} (with or instead of --agent)")
    p.add_argument("--episodes", type=int, default=None,
                   help="number of episodes (default 10" + ("" if sweep else "; with --env habitat or --semmap: all of "
                                                            "the dataset's, else its first N") + ")")
    p.add_argument("--seed", type=seed_value, default=0, help="episode sampling seed, an integer >= 0 (default 0)")
    p.add_argument("--houses", default=None if not sweep else "procedural",
                   help="'procedural' (default), a ProcTHOR .jsonl.gz / .json file or folder, or prior:procthor-10k/SPLIT "
                        "(needs AI2's prior package)")
    p.add_argument("--asset-sizes", default=None,
                   help="ProcTHOR asset sizes JSON (with --houses PATH; default: the procthor package's asset database "
                        "when semnav[procthor] is installed)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default 1); with --backend ray the number of Ray actors (default: as many "
                        "as the cluster's CPUs and GPUs fit at --ray-*-per-episode); results do not depend on it")
    p.add_argument("--backend", choices=["process", "ray"], default="process",
                   help="where episodes run: this machine's processes (default), or the actors of a Ray cluster "
                        "(needs semnav[ray]; see docs/cluster.md); results do not depend on it")
    p.add_argument("--ray-address", default=None, metavar="ADDRESS",
                   help="with --backend ray: 'auto' (the cluster `ray start --head` started on this machine), "
                        "HOST:PORT or ray://HOST:PORT (default: a new local Ray instance for this run)")
    p.add_argument("--ray-cpus-per-episode", type=float, default=None, metavar="N",
                   help="with --backend ray: CPUs each actor reserves (default 1; below 1, e.g. 0.25, when the VLM "
                        "is remote and episodes mostly wait)")
    p.add_argument("--ray-gpus-per-episode", type=float, default=None, metavar="G",
                   help="with --backend ray: GPUs each actor reserves (default 0; e.g. 1 or 0.5 for a local "
                        "detector or VLM)")
    p.add_argument("--out", required=True, help="output folder; re-running the same command resumes it")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="config override" + (" for every setting" if sweep else "") + ", e.g. sim.width=160")
    p.add_argument("--save-videos", type=int, default=0, metavar="K",
                   help="video + top-down PNG of the first K episodes of each agent" + (" x setting" if sweep else "")
                        + " (default 0)")
    p.add_argument("--force", action="store_true",
                   help="resume into a folder whose config" + (" or grid" if sweep else "") + " differs")
    p.add_argument("--retry-errors", action="store_true",
                   help="run episodes with error records again (by default errors are final)")
    p.add_argument("--prices", default=None, metavar="FILE",
                   help="price table (JSON or YAML: model -> prompt_per_mtok, completion_per_mtok, per_call) for "
                        "the summary's cost estimate; kept in the folder as prices.json (default: tokens only)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_target_options(p)


def add_view_options(p: argparse.ArgumentParser) -> None:
    """``--view`` / ``--view-save`` of ``eval`` and ``demo`` (:mod:`semnav.viz.live_view`)."""
    p.add_argument("--view", action="store_true",
                   help="stream every step to a Rerun viewer window (needs semnav[view] and a display; one worker)")
    p.add_argument("--view-save", default=None, metavar="FILE.rrd",
                   help="write the same stream to a Rerun file instead (headless; open it with `rerun FILE.rrd`)")
    p.add_argument("--view-batch", type=int, default=None, metavar="STEPS",
                   help=f"steps sent to Rerun together (default {BATCH_STEPS}): larger costs the run less CPU, and a live "
                        "viewer shows each step up to that many steps late (docs/viewing.md)")
