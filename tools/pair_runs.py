"""Put two eval folders of the same episodes into one, so that ``semnav report`` pairs them.

    python tools/pair_runs.py BEFORE_DIR AFTER_DIR OUT_DIR [--labels before,after]

Each agent ``A`` of BEFORE becomes ``A@before`` and of AFTER ``A@after`` (labels by ``--labels``); the
folder gets AFTER's ``config.json`` (its agents replaced by the relabelled ones, BEFORE's first) and its
``episodes.json.gz``, and both runs' records. The two runs must hold the same episodes (the same
``episodes.json.gz`` bytes): that is what makes the report's intervals paired (docs/results.md). Then
``semnav report OUT_DIR`` gives per-agent SR and SPL and, for every pair of agents, the paired differences
(``A@after - A@before`` among them). Records are read as ``semnav report`` reads them
(:func:`semnav.eval.folder.run_records`).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from semnav.atomic import write_atomic
from semnav.errors import SemNavError
from semnav.eval.folder import run_records


def _relabel(rows: list[dict], label: str) -> list[dict]:
    out = []
    for d in rows:
        d = dict(d)
        d["agent"] = f"{d['agent']}@{label}"
        out.append(d)
    return out


def pair(before: Path, after: Path, out: Path, labels: tuple[str, str] = ("before", "after")) -> Path:
    """Write the paired folder ``out`` (see the module docstring); return it."""
    for p in (before, after):
        if not (p / "config.json").is_file() or not (p / "episodes.json.gz").is_file():
            raise SemNavError(f"{p}: not an eval folder (no config.json / episodes.json.gz)")
    if (before / "episodes.json.gz").read_bytes() != (after / "episodes.json.gz").read_bytes():
        raise SemNavError(f"{before} and {after} do not hold the same episodes: their pairing would mean nothing")
    cfg_b = json.loads((before / "config.json").read_text())
    cfg = json.loads((after / "config.json").read_text())
    specs: dict = {}
    agents: list[str] = []
    for c, label in ((cfg_b, labels[0]), (cfg, labels[1])):
        for a in c["agents"]:
            agents.append(f"{a}@{label}")
            specs[f"{a}@{label}"] = c.get("agent_specs", {}).get(a, {"variant": a, "set": {}})
    rows = _relabel(run_records(before).rows, labels[0]) + _relabel(run_records(after).rows, labels[1])
    out.mkdir(parents=True, exist_ok=True)
    cfg["agents"], cfg["agent_specs"] = agents, specs
    write_atomic(out / "config.json", json.dumps(cfg, indent=2))
    shutil.copyfile(after / "episodes.json.gz", out / "episodes.json.gz")
    write_atomic(out / "episodes.jsonl", "".join(json.dumps(d) + "\n" for d in rows))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--labels", default="before,after", help="the two labels, comma-separated")
    args = ap.parse_args(argv)
    labels = tuple(args.labels.split(","))
    if len(labels) != 2:
        ap.error("--labels takes two labels")
    try:
        print(pair(args.before, args.after, args.out, (labels[0], labels[1])))
    except SemNavError as e:
        print(f"pair_runs: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
