"""The commands that look at results and houses: ``report``, ``compare``, ``show-house`` and ``bench``."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NoReturn

from semnav.cli.common import EXIT_USAGE, Parser, run_config, sets_section
from semnav.errors import SemNavError


def cmd_report(args: argparse.Namespace) -> int:
    from semnav.eval.evaluate import FolderLocked, lock_folder
    from semnav.eval.records import RECORDS_FILENAME
    from semnav.eval.report import PLOTS_DIR, SUMMARY_JSON, SUMMARY_MD, write_report

    run_dir = Path(args.dir)
    if not run_dir.is_dir():
        raise SemNavError(f"{args.dir}: no such folder")
    if args.topdown < 0:
        raise SemNavError(f"--topdown must be >= 0, got {args.topdown}")
    if not (run_dir / RECORDS_FILENAME).is_file():
        raise SemNavError(f"{run_dir}: no {RECORDS_FILENAME} (not a run folder?)")
    prices = None
    if args.prices:
        from semnav.eval.cost import load_prices

        prices = load_prices(args.prices)
    try:
        with lock_folder(run_dir):
            if prices is not None:
                from semnav.eval.cost import PRICES_JSON
                from semnav.eval.report import write_json

                write_json(run_dir / PRICES_JSON, prices.as_dict())
            summary = write_report(run_dir)
            written = [run_dir / SUMMARY_JSON, run_dir / SUMMARY_MD, run_dir / PLOTS_DIR]
            from semnav.eval.sweep import SWEEP_JSON, write_sweep_report

            if (run_dir / SWEEP_JSON).is_file():  # a sweep folder: its table and plot too
                written += write_sweep_report(run_dir, summary)
            if args.topdown:
                from semnav.eval.pictures import draw_topdowns

                written += draw_topdowns(run_dir, args.topdown)
            if args.html:
                from semnav.eval.run_page import write_run_page

                written.append(write_run_page(run_dir, summary))
    except FolderLocked:
        if args.topdown or args.html:
            asked = " and ".join(flag for flag, on in (("--topdown", args.topdown), ("--html", args.html)) if on)
            raise SemNavError(f"{run_dir}: another semnav run is writing to this folder; draw {asked} "
                              "when it has finished") from None
        return _report_running(run_dir)
    print((run_dir / SUMMARY_MD).read_text(encoding="utf-8"))
    for p in written:
        print(f"wrote {p.resolve()}", file=sys.stderr)
    return 0


def _report_running(run_dir: Path) -> int:
    """``semnav report`` on a folder an evaluation is writing: print the summary so far, write nothing."""
    from semnav.eval.folder import run_records
    from semnav.eval.report import summary_markdown, summary_of

    recs = run_records(run_dir)
    recs.warn(run_dir)
    print(summary_markdown(summary_of(run_dir, recs)))
    print(f"an evaluation is writing to {run_dir}: this is its summary so far; nothing was written "
          "(it writes its summary when it ends)", file=sys.stderr)
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """``semnav compare BASE LABEL=DIR ...``: the paired table (stdout or ``--md``), ``--plot``, ``--merge``."""
    from semnav.eval.compare import BASE_LABEL, labelled, markdown, merge, plot
    from semnav.eval.compare import compare as compare_runs

    base = labelled(args.base, BASE_LABEL)
    runs = [labelled(item) for item in args.runs]
    for _, d in [base, *runs]:
        if not d.is_dir():
            raise SemNavError(f"{d}: no such folder")
    xs: dict[str, float] = {}
    for item in args.x:
        label, _, v = item.partition("=")
        try:
            xs[label] = float(v)
        except ValueError:
            raise SemNavError(f"--x {item!r}: expected LABEL=NUMBER") from None
    if args.x and not args.plot:
        raise SemNavError("--x is for --plot")
    rows = compare_runs(base, runs, args.agent, args.common)
    text = markdown(rows)
    if args.md:
        md = Path(args.md)
        md.parent.mkdir(parents=True, exist_ok=True)
        md.write_text(text, encoding="utf-8")
        print(f"wrote {md.resolve()}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    if args.plot:
        print(f"wrote {plot(rows, xs, Path(args.plot), args.xlabel, args.title).resolve()}", file=sys.stderr)
    if args.merge:
        out = merge([base, *runs], Path(args.merge))
        print(f"wrote {out.resolve()} (`semnav report {args.merge}` pairs its agents)", file=sys.stderr)
    return 0


def cmd_show_house(args: argparse.Namespace) -> int:
    """``semnav show-house``: a top-down PNG per house, so a conversion can be checked by eye.

    With ``--semmap`` one PNG per floor (``<scene>_floor<id>.png``): the map's channels beside the built
    world, our navigable cells, the episode starts and the navigable IoU (:mod:`semnav.viz.semmap_plot`);
    with ``--houses`` the first ``--limit`` houses the source proposes for ``--seed``
    (:func:`~semnav.viz.house_plot.save_house_topdown`).
    """
    from semnav.eval.evaluate import check_out_dir, folder_errors
    from semnav.sim.occupancy import build_occupancy

    out = Path(args.out)
    check_out_dir(out)
    cfg = run_config(args.set)
    if cfg.agent or sets_section(args.set, "sampler"):
        raise SemNavError("show-house takes sim.* settings only")
    if args.limit < 1:
        raise SemNavError(f"--limit must be >= 1, got {args.limit}")
    if bool(args.semmap) == bool(args.houses):
        raise SemNavError("show-house needs one house source: --semmap PATH or --houses SOURCE")
    if args.scene and not args.semmap:
        raise SemNavError("--scene goes with --semmap")
    written: list[Path] = []
    if args.semmap:
        from semnav.datasets.semmap.build import navigable_agreement
        from semnav.datasets.semmap.episodes import floor_starts
        from semnav.datasets.semmap.source import semmap_source
        from semnav.viz.semmap_plot import save_semmap_floor

        houses, _, content = semmap_source(args.semmap, cfg.semmap, args.scene, cfg.limits)
        for hid in houses.house_ids():
            build, fm = houses.build(hid), houses.floor_map(hid)
            grid = build_occupancy(build.house, cfg.sim.occupancy, cfg.sim.camera_height)
            agreement = navigable_agreement(fm, build.house, closing_cells=houses.config.closing_cells, grid=grid)
            starts = floor_starts(content, fm, cfg.limits) if content.is_dir() else []
            with folder_errors(out):
                written.append(save_semmap_floor(out / f"{fm.scene}_floor{fm.floor}.png", fm, build, grid, agreement,
                                                 starts, snap_radius=houses.config.snap_radius))
            print(f"{hid}: {len(build.house.walls)} wall boxes, {len(build.house.objects)} objects, built in "
                  f"{build.build_s:.2f} s; navigable IoU {agreement.iou:.3f}; {len(starts)} episode starts",
                  file=sys.stderr)
    else:
        from semnav.datasets.sources import house_source
        from semnav.viz.house_plot import save_house_topdown

        source, _ = house_source(args.houses, args.asset_sizes, cfg.procedural, cfg.procthor, cfg.limits)
        for hid in dict.fromkeys(source.sample_ids(args.limit, args.seed)):
            name = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in hid)
            with folder_errors(out):
                written.append(save_house_topdown(source.get(hid), out / f"{name}.png"))
    for p in written:
        print(p.resolve())
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """``semnav bench WHAT [OPTIONS]``: ``sim`` is built in; the others run ``benchmarks/bench_WHAT.py``'s
    ``main(OPTIONS)``, so every option of the script passes through (``semnav bench mapping --help``)."""
    if args.what == "sim":
        from semnav.sim.bench import bench_sim

        sp = Parser(prog="semnav bench sim", description="renderer and env-step throughput")
        sp.add_argument("--frames", type=int, default=args.frames, help="frames per measurement")
        try:
            opts = sp.parse_args(args.options)
        except SystemExit as e:
            return int(e.code or 0)
        for row in bench_sim(frames=opts.frames):
            print(json.dumps(row))
        return 0
    mod = _benchmark_module(args.what)
    try:
        with _as_subcommand(f"semnav bench {args.what}"):
            return int(mod.main(list(args.options)) or 0)
    except SystemExit as e:  # the script's own argparse: --help, or a usage error it printed
        return e.code if isinstance(e.code, int) else (0 if e.code is None else EXIT_USAGE)


@contextlib.contextmanager
def _as_subcommand(prog: str) -> Iterator[None]:
    """While a benchmark script parses its options: its usage says ``prog`` and its errors are one line, exit 2."""
    old_argv0, old_error = sys.argv[0] if sys.argv else "", argparse.ArgumentParser.error

    def error(self: argparse.ArgumentParser, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"semnav: error: {message} (see `{prog} --help`)\n")

    if sys.argv:
        sys.argv[0] = prog
    setattr(argparse.ArgumentParser, "error", error)  # noqa: B010 - a method, patched for this call only
    try:
        yield
    finally:
        setattr(argparse.ArgumentParser, "error", old_error)  # noqa: B010
        if sys.argv:
            sys.argv[0] = old_argv0


def _benchmark_module(what: str) -> Any:
    """Load ``benchmarks/bench_<what>.py`` from the source checkout (benchmarks are not installed)."""
    import importlib.util

    path = Path(__file__).resolve().parents[3] / "benchmarks" / f"bench_{what}.py"
    if not path.is_file():
        raise SemNavError(f"benchmark script {path} not found: `semnav bench {what}` runs from a source checkout")
    spec = importlib.util.spec_from_file_location(f"semnav_bench_{what}", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
