"""Two spawned processes share one cache directory; a later replay is served from it alone."""

from __future__ import annotations

import multiprocessing
from pathlib import Path

import pytest
from tests.unit.scoring.chat_server import TEST_KEY, ChatServer, hashed_reply, hashed_value
from tests.unit.scoring.mp_worker import image, score_images
from tests.waiting import HANG_GUARD_S

from semnav.scoring.openai_vlm import OpenAIVLMScorer
from semnav.vlm.cache import AnswerCache
from semnav.vlm.image import encode_jpeg, jpeg_data_url


@pytest.mark.subprocess
def test_two_processes_share_one_cache(chat_server_factory, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    srv: ChatServer = chat_server_factory()
    srv.default = hashed_reply
    cache_dir = str(tmp_path / "shared-cache")
    seeds_a, seeds_b = list(range(0, 8)), list(range(4, 12))  # 4 images in common
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        ra = pool.apply_async(score_images, (srv.url, cache_dir, seeds_a, TEST_KEY))
        rb = pool.apply_async(score_images, (srv.url, cache_dir, seeds_b, TEST_KEY))
        (scores_a, usage_a), (scores_b, usage_b) = ra.get(timeout=HANG_GUARD_S), rb.get(timeout=HANG_GUARD_S)

    expected = {s: round(hashed_value(jpeg_data_url(encode_jpeg(image(s), 512, 90))), 2) for s in range(12)}
    assert scores_a == pytest.approx([expected[s] for s in seeds_a])
    assert scores_b == pytest.approx([expected[s] for s in seeds_b])
    assert usage_a["failures"] == usage_b["failures"] == 0
    # every image was asked at most once per process, and each process wrote what it learnt
    assert 12 <= srv.count <= 16
    assert usage_a["requests"] + usage_b["requests"] == srv.count
    assert usage_a["cache_hits"] + usage_b["cache_hits"] == 16 - srv.count
    cache = AnswerCache(cache_dir)
    assert len(cache) == 12
    cache.close()

    url = srv.url
    srv.stop()  # no network for the replay
    replay = OpenAIVLMScorer(
        model="test-vlm", base_url=url, api_key=TEST_KEY, cache_dir=cache_dir, timeout=0.3
    )
    scores = [replay.score(image(s), "bed") for s in range(12)]
    assert scores == [expected[s] for s in range(12)]
    assert scores[:8] == scores_a and scores[4:] == scores_b
    u = replay.usage()
    assert (u.cache_hits, u.requests, u.failures) == (12, 0, 0)
