"""Shared test fixtures: small hand-made houses and the shared ProcTHOR data folder."""

from __future__ import annotations

from pathlib import Path

import pytest
from tests.houses import two_room_house

from semnav.sim.house import House

REPO = Path(__file__).resolve().parents[1]
PROCTHOR_DIR = REPO.parent / "shared" / "data" / "procthor"

pytest_plugins = ("tests.marking",)  # the egl / subprocess / network / slow markers, applied and checked


@pytest.fixture
def house2() -> House:
    return two_room_house()


@pytest.fixture
def procthor_dir() -> Path:
    if not PROCTHOR_DIR.is_dir():
        pytest.skip(f"shared ProcTHOR data not found at {PROCTHOR_DIR}")
    return PROCTHOR_DIR
