"""Count object–room co-occurrence in ProcTHOR houses: the table of :mod:`semnav.house_stats`.

    .venv/bin/python tools/house_stats.py --out src/semnav/data/house_stats.json
    .venv/bin/python tools/house_stats.py --houses ../shared/data/procthor/procthor-gen-houses27.jsonl.gz \
        --out /tmp/stats.json

Each house is loaded as ``semnav eval --houses`` loads it (the same conversion: an object's room is the room
its centre stands in, objects on other objects count); for every room the categories of the objects in it
are counted (:func:`semnav.house_stats.count_rooms`), and the OVON-style splits are made from the counts. The
default houses are the 20 ProcTHOR *train* houses of ``../shared/data/procthor/procthor100k-tiny-train.jsonl.gz``,
so that the other shared houses (``procthor-gen-houses27``, ``procthor-gen-hallway10``) stay unseen by the
priors and the splits. The same houses give the same file, byte for byte.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

from semnav.datasets.procthor.load import load_houses
from semnav.house_stats import HouseStats, RoomContents, count_rooms
from semnav.sim.house import House

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "procthor"
DEFAULT_HOUSES = (SHARED / "procthor100k-tiny-train.jsonl.gz",)
DEFAULT_ASSETS = SHARED / "asset_sizes.json"


def rooms_of(house: House) -> Iterator[RoomContents]:
    """Each room of ``house`` with the categories of the objects whose ``room_id`` is that room."""
    inside: dict[str, set[str]] = {r.id: set() for r in house.rooms}
    for ob in house.objects:
        if ob.room_id in inside:
            inside[ob.room_id].add(ob.category)
    for r in house.rooms:
        yield RoomContents(house.id, r.room_type, frozenset(inside[r.id]))


def stats_of(files: Sequence[Path], asset_sizes: Path) -> HouseStats:
    """The :class:`HouseStats` of every house in ``files`` (ProcTHOR ``.jsonl.gz``), in file order."""
    rooms: list[RoomContents] = []
    for f in files:
        for house in load_houses(f, asset_sizes).houses:
            rooms.extend(rooms_of(house))
    return count_rooms(rooms, [Path(f).name for f in files])


def render(stats: HouseStats) -> str:
    """The file's text: JSON, one indent, keys in a fixed order (the same counts give the same bytes)."""
    return json.dumps(stats.to_json(), indent=1) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--houses", nargs="+", type=Path, default=list(DEFAULT_HOUSES),
                   help="ProcTHOR .jsonl.gz files (default: the shared train houses)")
    p.add_argument("--asset-sizes", type=Path, default=DEFAULT_ASSETS, help="ProcTHOR asset sizes JSON")
    p.add_argument("--out", type=Path, required=True, help="where to write the table")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    stats = stats_of(args.houses, args.asset_sizes)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(render(stats), encoding="utf-8")
    splits = ", ".join(f"{k}: {len(v)}" for k, v in stats.splits.items())
    print(f"{stats.houses} houses, {stats.total_rooms} rooms, {len(stats.houses_with)} categories ({splits}) -> "
          f"{args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
