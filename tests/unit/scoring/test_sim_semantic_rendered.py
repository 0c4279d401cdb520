"""SimSemanticScorer on label frames rendered by the embedded simulator (skips without EGL)."""

from __future__ import annotations

import math

import pytest
from tests.houses import two_room_house

from semnav.datatypes import CameraSpec, Pose2D
from semnav.scoring.sim_semantic import SimSemanticScorer


@pytest.fixture(scope="module")
def views():  # type: ignore[no-untyped-def]
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable
    from semnav.sim.render import Renderer

    house = two_room_house()
    room_types = tuple(r.room_type for r in house.rooms)  # ("living_room", "bedroom")
    try:
        renderer = Renderer(house, CameraSpec(width=80, height=60))
    except RendererUnavailable as err:
        pytest.skip(str(err))
    with renderer:
        # from the west (living) room: east through the door into the bedroom, west at a bare wall
        east = renderer.render(Pose2D(1.5, 2.0, 0.0))
        west = renderer.render(Pose2D(1.5, 2.0, math.pi))
    return {k: (f.rgb, f.label_frames(room_types)) for k, f in (("east", east), ("west", west))}


def test_door_into_the_bedroom_beats_the_wall_for_bed(views) -> None:  # type: ignore[no-untyped-def]
    scorer = SimSemanticScorer()
    rgb_e, lab_e = views["east"]
    rgb_w, lab_w = views["west"]
    ev = scorer.explain(lab_e, "bed")
    assert "bedroom" in [r[0] for r in ev.rooms]  # the bedroom is seen through the door
    assert [r[0] for r in scorer.explain(lab_w, "bed").rooms] == ["living_room"]
    assert scorer.score(rgb_e, "bed", lab_e) > scorer.score(rgb_w, "bed", lab_w) + 0.3
