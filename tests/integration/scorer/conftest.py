"""What the scorer-against-a-real-server tests share: a clean environment, one short episode and its env.

The tests of this folder run a SemNav episode whose frontier scorer talks to a chat server on 127.0.0.1
(:class:`tests.unit.scoring.chat_server.ChatServer`): no proxy, no base URL or log setting from the
caller's environment, and the server's test key.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import pytest
from tests.integration.eval_helpers import SMALL, six_episodes
from tests.unit.scoring.chat_server import TEST_KEY

from semnav.sim.env import ObjectNavEnv
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import ProceduralHouses

SIM = replace(SMALL.sim, max_steps=60)
"""The small test frames, episodes cut at 60 steps."""


@pytest.fixture(autouse=True)
def _isolated_env(monkeypatch: pytest.MonkeyPatch) -> None:
    for var in ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "http_proxy", "https_proxy", "all_proxy",
                "OPENAI_BASE_URL", "OPENAI_LOG"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    monkeypatch.setenv("OPENAI_API_KEY", TEST_KEY)


@pytest.fixture(scope="module")
def episode() -> EpisodeSpec:
    """The first of the six small test episodes (a procedural house)."""
    return six_episodes()[0]


@pytest.fixture
def env() -> Iterator[ObjectNavEnv]:
    """The embedded env on procedural houses with :data:`SIM`."""
    e = ObjectNavEnv(ProceduralHouses(), SIM)
    yield e
    e.close()
