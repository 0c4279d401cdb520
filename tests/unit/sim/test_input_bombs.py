"""Every compressed input is read within the limits (issue 26, item 2): decompression bombs are refused in one
line that names the limit and how to raise it, before they can fill the memory.

Before: each reader decompressed its file whole. A 2 MB ``--houses`` ``.jsonl.gz`` of 2 GiB of spaces and a
1.8 KB ``--semmap`` ``.pbz2`` declaring a 2 GiB array each took 4.3 GB and about 30 s before an unrelated
refusal ("no house loaded", "channel 0 is empty"). The readers here: ProcTHOR houses (``.jsonl.gz`` by line,
``.json.gz`` whole) and asset sizes, the semantic-map info file (pickle) and its ``content/*.json.gz``, our
episode sets, and habitat ObjectNav-v1 datasets (ours, and the check before habitat-lab's own reader).
Bombs are streamed into ``tmp_path`` (:mod:`tests.bombs`): a test never holds one.
"""

from __future__ import annotations

import bz2
import gzip
import io
import json
import pickle
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tests.bombs import gzip_bomb, map_bomb

from semnav.datasets.habitat.objectnav import check_dataset_size, read_dataset
from semnav.datasets.procthor.assets import load_asset_sizes
from semnav.datasets.procthor.load import load_houses
from semnav.datasets.semmap.episodes import read_episode_file
from semnav.datasets.semmap.maps import load_info, restricted_loads
from semnav.errors import LimitExceeded, SemMapFormatError
from semnav.limits import MIB, LimitsConfig
from semnav.sim.episodes import load_episodes

SMALL = LimitsConfig(input_mb=8, document_mb=2, line_mb=1, array_mb=1)


def refusal(e: pytest.ExceptionInfo[LimitExceeded], key: str, path: Path) -> str:
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg, msg
    assert f"limits.{key}=" in msg and f"--set limits.{key}=N" in msg, msg
    return msg


@pytest.fixture
def house_line(procthor_dir: Path) -> bytes:
    """The first house of the shared ProcTHOR sample, one JSON line."""
    with gzip.open(procthor_dir / "procthor-gen-houses27.jsonl.gz", "rb") as f:
        return f.readline().strip()


# ----------------------------------------------------------------------------- ProcTHOR
def test_the_issue_houses_bomb_is_refused_at_the_default_line_limit(tmp_path: Path, procthor_dir: Path) -> None:
    """The shape of the issue's bomb (a line of blank space), 1 MiB past the default limit: refused at the limit."""
    limit = LimitsConfig().line_mb
    p = gzip_bomb(tmp_path / "bomb.jsonl.gz", (limit + 1) * MIB)
    tracemalloc.start()
    try:
        with pytest.raises(LimitExceeded) as e:
            load_houses(p, procthor_dir / "asset_sizes.json")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "line 1 is longer than" in refusal(e, "line_mb", p)
    assert peak < 3 * limit * MIB  # one line at a time (before: the whole file, and then each line of it)


def test_a_genuine_long_house_line_loads_once_the_limit_is_raised(tmp_path: Path, procthor_dir: Path,
                                                                house_line: bytes) -> None:
    padded = house_line[:-1] + b" " * (2 * MIB) + b"}"  # the same house, 2 MiB long
    p = tmp_path / "houses.jsonl.gz"
    p.write_bytes(gzip.compress(padded + b"\n"))
    assets = load_asset_sizes(procthor_dir / "asset_sizes.json")
    with pytest.raises(LimitExceeded) as e:
        load_houses(p, assets, limits=SMALL)
    refusal(e, "line_mb", p)
    assert len(load_houses(p, assets, limits=LimitsConfig(line_mb=3)).houses) == 1


def test_a_json_house_file_is_read_whole_within_the_document_limit(tmp_path: Path, procthor_dir: Path) -> None:
    p = gzip_bomb(tmp_path / "house.json.gz", 4 * MIB, prefix=b'{"rooms": [], "x": "', suffix=b'"}')
    with pytest.raises(LimitExceeded) as e:
        load_houses(p, procthor_dir / "asset_sizes.json", limits=SMALL)
    refusal(e, "document_mb", p)


def test_an_asset_table_bomb_is_refused(tmp_path: Path) -> None:
    p = gzip_bomb(tmp_path / "asset_sizes.json.gz", 4 * MIB, prefix=b'{"a": "', suffix=b'"}')
    with pytest.raises(LimitExceeded) as e:
        load_asset_sizes(p, SMALL)
    refusal(e, "document_mb", p)


# ----------------------------------------------------------------------------- semantic maps
def test_the_issue_map_bomb_is_refused_from_its_declaration(tmp_path: Path) -> None:
    """1.8 KB declaring a 2 GiB array (its data cut short here: a reader that trusts the declaration needs
    none of it to allocate 2 GiB): refused at the default limit from the size alone."""
    p = map_bomb(tmp_path / "val_info.pbz2", data_bytes=1024)
    assert p.stat().st_size < 4096
    tracemalloc.start()
    try:
        with pytest.raises(LimitExceeded) as e:
            load_info(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "declares an object of 2048 MiB" in refusal(e, "array_mb", p)
    assert peak < 64 * MIB


def test_a_whole_map_bomb_is_refused_and_a_genuine_map_loads_once_raised(tmp_path: Path) -> None:
    """A real bomb (4 MiB of map data in a few hundred bytes) past a 1 MiB limit; the same map under a 8 MiB one."""
    p = map_bomb(tmp_path / "val_info.pbz2", shape=(16, 512, 512), fill=b"\x01")
    with pytest.raises(LimitExceeded) as e:
        load_info(p, limits=SMALL)
    refusal(e, "array_mb", p)
    maps = load_info(p, limits=LimitsConfig(array_mb=8))
    assert maps["Bomb#0"].shape == (512, 512)


def test_the_whole_info_file_is_capped(tmp_path: Path) -> None:
    """Many arrays, each within the array limit, that add up beyond the file's."""
    floors = {i: {"floor_height": 0.0, "sem_map": np.ones((16, 256, 256), bool), "origin": np.array([0, 0])}
              for i in range(4)}  # 1 MiB each
    p = tmp_path / "val_info.pbz2"
    p.write_bytes(bz2.compress(pickle.dumps({"S": floors}, protocol=4)))
    with pytest.raises(LimitExceeded) as e:
        load_info(p, limits=LimitsConfig(input_mb=3, array_mb=1))
    assert "holds more than 3 MiB once decompressed" in refusal(e, "input_mb", p)
    assert len(load_info(p, limits=LimitsConfig(input_mb=5, array_mb=1))) == 4


class _Call:
    """A pickle that makes the unpickler call ``func(*args)``."""

    def __init__(self, func: Any, *args: Any) -> None:
        self.func, self.args = func, args

    def __reduce__(self) -> Any:
        return self.func, self.args


def _reconstruct() -> Any:
    return np.zeros(1).__reduce__()[0]


@pytest.mark.parametrize(("payload", "match"), [
    (_Call(_reconstruct(), np.ndarray, (16, 100000, 100000), np.dtype("f8")), "declares an array of"),
    (_Call(np.ndarray, (16, 100000, 100000), "f8"), "refused a call of numpy.ndarray"),
    (_Call(bytearray, 1 << 40), "bytearray is only allowed from bytes"),
], ids=["reconstruct-shape", "ndarray-call", "bytearray-count"])
def test_a_few_bytes_of_pickle_cannot_ask_for_a_huge_allocation(payload: Any, match: str) -> None:
    """The globals a map pickle may name would otherwise make any array out of a shape: refused before numpy
    allocates (the first two would map terabytes, the third zero-fill one)."""
    data = pickle.dumps({"S": {0: {"sem_map": payload}}}, protocol=2)
    assert len(data) < 400
    with pytest.raises((SemMapFormatError, LimitExceeded), match=match):
        restricted_loads(data, "x.pbz2")


def test_genuine_arrays_and_bytearrays_still_load() -> None:
    value = {"m": np.arange(24.0).reshape(2, 3, 4), "b": bytearray(b"abc"), "e": bytearray()}
    for protocol in (2, 3, 4, 5):
        back = restricted_loads(pickle.dumps(value, protocol=protocol))
        assert np.array_equal(back["m"], value["m"]) and back["b"] == value["b"] and back["e"] == bytearray()


def test_a_content_episode_file_bomb_is_refused(tmp_path: Path) -> None:
    p = gzip_bomb(tmp_path / "Scene_episodes.json.gz", 4 * MIB, prefix=b'{"episodes": [], "x": "', suffix=b'"}')
    with pytest.raises(LimitExceeded) as e:
        read_episode_file(p, SMALL)
    refusal(e, "document_mb", p)


# ----------------------------------------------------------------------------- episode sets, habitat
def test_an_episode_set_bomb_is_refused(tmp_path: Path) -> None:
    p = gzip_bomb(tmp_path / "episodes.json.gz", 4 * MIB, prefix=b'{"version": 1, "episodes": [], "x": "', suffix=b'"}')
    with pytest.raises(LimitExceeded) as e:
        load_episodes(p, SMALL)
    refusal(e, "document_mb", p)


def test_a_habitat_dataset_bomb_is_refused_by_our_reader_and_before_habitats(tmp_path: Path) -> None:
    split = tmp_path / "objectnav" / "val"
    (split / "content").mkdir(parents=True)
    top = split / "val.json.gz"
    top.write_bytes(gzip.compress(json.dumps({"episodes": []}).encode()))
    check_dataset_size(top, SMALL)  # small files pass
    scene = gzip_bomb(split / "content" / "scene.json.gz", 4 * MIB, prefix=b'{"episodes": [], "x": "', suffix=b'"}')
    with pytest.raises(LimitExceeded) as e:
        check_dataset_size(top, SMALL)  # what habitat-lab would read whole next
    refusal(e, "document_mb", scene)
    with pytest.raises(LimitExceeded) as e:
        read_dataset(scene, SMALL)
    refusal(e, "document_mb", scene)


def test_plain_json_inputs_are_read_as_before(tmp_path: Path) -> None:
    p = tmp_path / "Scene_episodes.json"
    p.write_text(json.dumps({"episodes": [{"episode_id": 1}]}))
    assert read_episode_file(p) == [{"episode_id": 1}]
    buf = io.BytesIO()
    with gzip.GzipFile(fileobj=buf, mode="wb") as f:
        f.write(json.dumps({"episodes": [{"episode_id": 2}]}).encode())
    (tmp_path / "S2_episodes.json.gz").write_bytes(buf.getvalue())
    assert read_episode_file(tmp_path / "S2_episodes.json.gz") == [{"episode_id": 2}]
