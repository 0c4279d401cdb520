"""The parts to swap for an agent to run without simulator truth, derived from the registry (issue 26).

Before: the habitat adapter's refusal suggested ``overrides {'detector': {'name': 'yolo'}, ...}``, a literal in
the message; no detector is registered as ``yolo`` (it is ``ultralytics``), and the default agent's verifier
(``sim``) reads labels too, so a user who followed it got another error.
"""

from __future__ import annotations

import pytest

from semnav.agents import make_agent
from semnav.datatypes import Embodiment
from semnav.registry import PART_TABLES, label_free_overrides, lookup, names


@pytest.mark.parametrize("agent_name", ["semnav", "frontier", "semnav-greedy"])
def test_every_suggested_part_is_registered_and_reads_no_labels(agent_name: str) -> None:
    agent = make_agent(agent_name, Embodiment(), {})
    assert agent.privileged == frozenset({"labels"})  # the agent as built reads simulator truth
    swap = label_free_overrides(agent)
    reading = {k for k in PART_TABLES if getattr(getattr(agent, k, None), "needs_labels", False)}
    assert reading and set(swap) == reading  # every part that reads labels gets a replacement, and only those
    for kind, choice in swap.items():
        assert choice["name"] in names(kind), (kind, choice)  # never a name that is not registered ('yolo')
        assert lookup(kind, choice["name"]).needs_labels is False


def test_the_default_agent_swaps_its_detector_scorer_and_verifier() -> None:
    swap = label_free_overrides(make_agent("semnav", Embodiment(), {}))
    assert swap["detector"] == {"name": "ultralytics"}
    assert set(swap) == {"detector", "scorer", "verifier"}


def test_an_agent_that_reads_truth_itself_has_nothing_to_swap() -> None:
    oracle = make_agent("oracle", Embodiment(), {})
    assert oracle.privileged and label_free_overrides(oracle) == {}
