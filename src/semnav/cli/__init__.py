"""Command line: ``semnav demo | eval | sweep | report | compare | show-house | export-habitat-dataset | bench | ros2``.

Every error a user can cause (bad option, bad setting, bad file, an output folder that is read-only,
full, a file or another run's, a missing optional package, no EGL) ends in one clear line on stderr
and exit status 2, not a traceback (``--verbose`` adds the traceback), and is found before anything is
written. Exit statuses:

* 0: done;
* 1 (:data:`~semnav.cli.common.EXIT_ALL_ERRORED`): ``eval`` finished but every episode of an agent ended
  in an error record (nothing was measured); a line on stderr says so, and one warns when more than half did;
* 2 (:data:`~semnav.cli.common.EXIT_USAGE`): a user-facing error, one line;
* 3: the frontier scorer stopped the run (:class:`~semnav.errors.VLMFatalError`: the endpoint refused
  it, or too many of its calls failed), one line;
* 128 + N: stopped by signal N (SIGINT 130, SIGHUP 129, SIGTERM 143); worker processes are stopped
  first, the records written so far are kept and re-running the same command resumes.

The commands live in :mod:`semnav.cli.run` (``eval``, ``sweep``, ``demo``, ``export-habitat-dataset``)
and :mod:`semnav.cli.report` (``report``, ``compare``, ``show-house``, ``bench``), :mod:`semnav.cli.ros2` (``ros2 run | sim |
bench | record | replay``); what they share in
:mod:`semnav.cli.common`.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from typing import Any

from semnav.agents import DEFAULT_AGENT
from semnav.cli.common import (
    EXIT_USAGE,
    Parser,
    add_target_options,
    log,
    one_line,
    seed_value,
    termination_as_interrupt,
    termination_signal,
)
from semnav.cli.report import cmd_bench, cmd_compare, cmd_report, cmd_show_house
from semnav.cli.ros2 import add_ros2
from semnav.cli.run import (
    add_run_options,
    add_view_options,
    cmd_demo,
    cmd_eval,
    cmd_export_habitat,
    cmd_sweep,
)
from semnav.errors import SemNavError


def build_parser() -> argparse.ArgumentParser:
    """The ``semnav`` parser: one subcommand per job, each with its ``func``."""
    p = Parser(prog="semnav", description="Zero-shot object-goal navigation (SemNav) on an embedded simulator.")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    _add_runs(sub)
    _add_tools(sub)
    add_ros2(sub)
    return p


def _add_runs(sub: Any) -> None:
    """``eval``, ``sweep``, ``report``, ``compare`` and ``demo``."""
    e = sub.add_parser("eval", help="run agents on sampled episodes; write episodes.jsonl, summary.json/.md, plots")
    add_run_options(e, "eval")
    e.add_argument("--env", choices=["embedded", "habitat"], default="embedded",
                   help="embedded simulator (default) or habitat-lab's habitat.Env (needs semnav[habitat])")
    e.add_argument("--habitat-config", default=None, metavar="CONFIG",
                   help="habitat-lab config YAML (with --env habitat), e.g. one written by export-habitat-dataset")
    e.add_argument("--habitat-set", action="append", default=[], metavar="KEY=VALUE",
                   help="habitat config override, e.g. habitat.dataset.split=val (repeatable)")
    e.add_argument("--semmap", default=None, metavar="PATH",
                   help="SemExp / PONI semantic maps (Gibson): a split's <split>_info.pbz2, or the folder holding it and "
                        "content/<scene>_episodes.json.gz; runs the split's own episodes (instead of --houses; see "
                        "docs/semmap.md)")
    add_view_options(e)
    e.set_defaults(func=cmd_eval)

    w = sub.add_parser("sweep", help="run agents over a grid of agent.* settings on the same episodes; writes an "
                       "eval folder plus sweep.json, sweep.md (SR, SPL per agent x setting) and sweep.png")
    w.add_argument("--grid", action="append", required=True, metavar="KEY=V1,V2,...",
                   help="agent.* setting and its values, e.g. agent.scorer.noise_sigma=0,0.1,0.2 (repeatable: the "
                        "cartesian product; values parsed like --set values)")
    add_run_options(w, "sweep")
    w.set_defaults(func=cmd_sweep)

    r = sub.add_parser("report", help="rebuild summary.json, summary.md and plots of a run folder from episodes.jsonl")
    r.add_argument("dir", help="run folder (written by semnav eval)")
    r.add_argument("--prices", default=None, metavar="FILE",
                   help="price table (JSON or YAML) for the cost estimate; replaces the folder's prices.json")
    r.add_argument("--topdown", type=int, default=0, metavar="N",
                   help="also draw top-down PNGs of the first N episodes of each outcome per agent")
    r.add_argument("--html", action="store_true",
                   help="also write the run page DIR/report/index.html (offline: summary, plots, a sortable table of "
                        "every episode, each failure's top-down picture and video)")
    r.set_defaults(func=cmd_report)

    c = sub.add_parser("compare", help="paired comparison of run folders on the same episodes (e.g. one eval per "
                       "sim.* value): SR, SPL and paired differences against the base, a curve, or one merged folder")
    c.add_argument("base", metavar="[LABEL=]BASE", help="the base run folder (label 'base' unless given)")
    c.add_argument("runs", nargs="+", metavar="LABEL=DIR", help="a run folder compared with the base, and its label")
    c.add_argument("--agent", default=None, help="the agent label in every folder (default: each folder's first)")
    c.add_argument("--common", action="store_true", help="every row on the episodes that every folder has")
    c.add_argument("--md", default=None, metavar="FILE", help="write the table here (default: stdout)")
    c.add_argument("--plot", default=None, metavar="PNG", help="draw SR and SPL against the --x value of each label")
    c.add_argument("--x", action="append", default=[], metavar="LABEL=NUMBER", help="a label's x in --plot (repeatable)")
    c.add_argument("--xlabel", default="noise multiplier", help="--plot's x axis label")
    c.add_argument("--title", default="", help="--plot's title")
    c.add_argument("--merge", default=None, metavar="OUT_DIR",
                   help="also write the folders into one run folder, agent A of label L as A@L, for `semnav report "
                        "OUT_DIR` (the folders must hold the same episodes.json.gz)")
    c.set_defaults(func=cmd_compare)

    d = sub.add_parser("demo", help="one episode in a procedural house; writes a video, a top-down PNG and a summary")
    d.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    d.add_argument("--seed", type=seed_value, default=0, help="episode sampling seed, an integer >= 0 (default 0)")
    d.add_argument("--agent", default=None, metavar="SPEC",
                   help=f"VARIANT[@LABEL][:KEY=VALUE,...] (default {DEFAULT_AGENT})")
    d.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override, e.g. sim.width=160")
    d.add_argument("--force", action="store_true",
                   help="replace a folder that holds another run's records (an eval's); a demo folder is always replaced")
    add_view_options(d)
    d.set_defaults(func=cmd_demo)


def _add_tools(sub: Any) -> None:
    """``export-habitat-dataset``, ``show-house`` and ``bench``."""
    x = sub.add_parser("export-habitat-dataset",
                       help="write sampled episodes as a habitat ObjectNav-v1 dataset + config for the Semnav-v0 simulator")
    x.add_argument("--out", required=True, help="dataset folder (scenes/, objectnav/SPLIT/SPLIT.json.gz, a config)")
    x.add_argument("--episodes", type=int, default=10, help="number of episodes (default 10)")
    x.add_argument("--seed", type=seed_value, default=0, help="episode sampling seed, an integer >= 0 (default 0)")
    x.add_argument("--houses", default="procedural", help="'procedural' or a ProcTHOR .jsonl.gz / .json file or folder")
    x.add_argument("--asset-sizes", default=None, help="ProcTHOR asset sizes JSON (with --houses PATH)")
    x.add_argument("--dataset-split", default=None, metavar="NAME",
                   help="the dataset's split name (habitat's {split}; default: --split's name, else val)")
    x.add_argument("--format", choices=["objectnav", "ovon"], default="objectnav",
                   help="objectnav: habitat's ObjectNav-v1 (default); ovon: HM3D-OVON's OVON-v1 (goals are category "
                        "strings; read back with --env habitat)")
    x.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="sim.* / sampler.* override, e.g. sim.width=160 (the config written carries them)")
    add_target_options(x)
    x.set_defaults(func=cmd_export_habitat)

    s = sub.add_parser("show-house", help="top-down PNGs of houses to check a conversion by eye: each floor of "
                       "--semmap maps beside the built world, or the houses of --houses")
    s.add_argument("--semmap", default=None, metavar="PATH",
                   help="a split's <split>_info.pbz2 or its folder (one PNG per floor, <scene>_floor<id>.png)")
    s.add_argument("--scene", action="append", default=None, metavar="SCENE", help="only this scene (repeatable)")
    s.add_argument("--houses", default=None, help="'procedural' or a ProcTHOR .jsonl.gz / .json file or folder")
    s.add_argument("--asset-sizes", default=None, help="ProcTHOR asset sizes JSON (with --houses PATH)")
    s.add_argument("--limit", type=int, default=10, help="with --houses: at most this many houses (default 10)")
    s.add_argument("--seed", type=seed_value, default=0, help="with --houses: which houses the source proposes (default 0)")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="sim.* override, e.g. sim.agent_radius=0.18 (the navigable cells drawn depend on it)")
    s.add_argument("--out", required=True, help="output folder for the PNGs")
    s.set_defaults(func=cmd_show_house)

    b = sub.add_parser("bench", help="print benchmark figures as JSON lines")
    b.add_argument("what", choices=["sim", "planner", "mapping", "scoring", "habitat", "semmap", "economy", "view", "robot", "pixels"], help="what to benchmark")
    b.add_argument("--frames", type=int, default=200, help="frames per measurement (sim)")
    b.add_argument("options", nargs=argparse.REMAINDER, metavar="OPTIONS",
                   help="options of the benchmark script, e.g. `semnav bench mapping --source synthetic` "
                        "(`semnav bench WHAT --help` lists them)")
    b.set_defaults(func=cmd_bench)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, or a usage error already printed in one line
        return int(e.code or 0)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        with termination_as_interrupt():
            return int(args.func(args))
    except (SemNavError, OSError) as e:  # OSError: the file system (a read-only or full disk, a missing file)
        log.debug("the error's traceback:", exc_info=True)
        print(f"semnav: error: {one_line(e)}", file=sys.stderr)
        return e.exit_code if isinstance(e, SemNavError) else EXIT_USAGE  # VLMFatalError: 3, the scorer stopped the run
    except KeyboardInterrupt as e:  # SIGINT, or SIGTERM / SIGHUP as Terminated (or re-raised plain by a library)
        signum = termination_signal(e)
        if signum is None:
            print("semnav: interrupted", file=sys.stderr)
            return 130
        name = signal.Signals(signum).name
        print(f"semnav: terminated by {name}; re-run the same command to resume", file=sys.stderr)
        return 128 + signum


if __name__ == "__main__":
    sys.exit(main())
