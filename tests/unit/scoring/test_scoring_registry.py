"""The scorer table of the registry, make("scorer", ...), ConstantScorer, usage snapshots and import hygiene."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from tests.unit.scoring.chat_server import TEST_KEY, ChatServer, Reply
from tests.waiting import HANG_GUARD_S

from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.interfaces import FrontierScorer
from semnav.registry import SCORERS, lookup, make
from semnav.scoring.constant import ConstantConfig, ConstantScorer
from semnav.scoring.openai_vlm import OpenAIVLMScorer
from semnav.scoring.sim_semantic import SimSemanticConfig, SimSemanticScorer
from semnav.vlm.client import OpenAIVLMConfig
from semnav.vlm.usage import UsageCounter, VLMUsage

RGB = np.zeros((8, 8, 3), np.uint8)


def test_registry_table_names_module_attrs() -> None:
    assert SCORERS["sim"] == "semnav.scoring.sim_semantic:SimSemanticScorer"
    assert SCORERS["openai"] == "semnav.scoring.openai_vlm:OpenAIVLMScorer"
    assert SCORERS["blip2"] == "semnav.scoring.blip2_itm:Blip2ITMScorer"
    assert lookup("scorer", "constant") is ConstantScorer
    assert lookup("scorer", "sim").config_cls is SimSemanticConfig
    assert lookup("scorer", "openai").config_cls is OpenAIVLMConfig


def test_make_a_scorer_builds_from_a_mapping() -> None:
    s = make("scorer", "sim", {"noise_sigma": "0.05", "seed": 3, "invert": "true"})
    assert isinstance(s, SimSemanticScorer) and isinstance(s, FrontierScorer)
    assert s.config == SimSemanticConfig(noise_sigma=0.05, seed=3, invert=True)
    c = make("scorer", "constant", {"value": 0.2})
    assert c.score(RGB, "bed") == 0.2
    assert isinstance(make("scorer", "sim"), SimSemanticScorer)


def test_make_a_scorer_rejects_unknown_names_keys_and_values() -> None:
    with pytest.raises(ConfigError, match="did you mean 'sim'"):
        make("scorer", "simm")
    with pytest.raises(ConfigError, match="noise_sigma"):
        make("scorer", "sim", {"noise_sigm": 0.1})
    with pytest.raises(ConfigError):
        make("scorer", "sim", {"temperature": 0})
    with pytest.raises(ConfigError, match="api_key"):  # keys are never config values
        make("scorer", "openai", {"api_key": TEST_KEY})


def test_make_openai_scorer_reads_the_key_from_the_environment(
    chat_server: ChatServer, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", TEST_KEY)
    chat_server.default = Reply(content="0.35")
    s = make("scorer", "openai", {"model": "m", "base_url": chat_server.url, "max_image_side": 64, "image_detail": "low"}
    )
    assert isinstance(s, OpenAIVLMScorer) and isinstance(s, FrontierScorer)
    assert s.score(RGB, "bed") == pytest.approx(0.35)
    assert chat_server.requests[0].headers["authorization"] == f"Bearer {TEST_KEY}"
    with pytest.raises(ConfigError):
        make("scorer", "openai", {"image_detail": "medium"})


def test_blip2_without_its_extra_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "transformers", None)
    with pytest.raises(DependencyNotInstalled, match=r"semnav\[blip2\]"):
        make("scorer", "blip2")


def test_constant_scorer_counts_calls_and_validates() -> None:
    s = ConstantScorer(ConstantConfig(0.7))
    assert s.score(RGB, "bed") == 0.7 and s.score(RGB, "sofa") == 0.7
    assert s.usage() == VLMUsage(calls=2)
    with pytest.raises(ConfigError):
        ConstantConfig(1.2)
    with pytest.raises(ValueError):
        s.score(np.zeros((8, 8), np.uint8), "bed")  # type: ignore[arg-type]


def test_usage_snapshots_add_subtract_and_reject_typos() -> None:
    u = UsageCounter()
    u.add(calls=2, requests=3, retries=1)
    a = u.snapshot()
    u.add(calls=1, cache_hits=1, parse_failures=1, failures=1)
    b = u.snapshot()
    assert a == VLMUsage(calls=2, requests=3, retries=1)  # snapshots are frozen copies
    assert b - a == VLMUsage(calls=1, cache_hits=1, parse_failures=1, failures=1)
    assert (a + b).calls == 5 and b.fallbacks == 2
    assert b.as_dict()["requests"] == 3
    with pytest.raises(KeyError):
        u.add(cals=1)


@pytest.mark.subprocess
def test_importing_scoring_pulls_in_no_optional_dependency() -> None:
    code = (
        "import sys, semnav, semnav.scoring, semnav.scoring.openai_vlm, semnav.scoring.blip2_itm, "
        "semnav.scoring.sim_semantic, semnav.registry, semnav.cli\n"
        "bad = [m for m in ('openai', 'transformers', 'torch', 'httpx2') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=HANG_GUARD_S)
