"""``eval --semmap --episodes N`` draws N of the split's episodes with the run's seed, spread over scenes and
floors (issue 26, item 5), instead of the first N of the first scene's file."""

from __future__ import annotations

from collections import Counter

from semnav.datasets.semmap.episodes import draw_episodes
from semnav.sim.episodes import EpisodeSpec

SCENES = ("Allensville", "Beechwood", "Collierville", "Darden", "Elmira")


def split(per_floor: dict[str, int]) -> tuple[list[EpisodeSpec], dict[str, str]]:
    """Imported episodes in file order (scenes by name, each floor's in order) and house id -> scene."""
    eps: list[EpisodeSpec] = []
    per_scene: Counter[str] = Counter()
    for h, n in per_floor.items():
        scene = h.split("#")[0]
        for _ in range(n):
            eps.append(EpisodeSpec(f"{scene}-{per_scene[scene]:04d}", h, (1.0, 1.0), 0.0, "bed", 3.0))
            per_scene[scene] += 1
    return eps, {h: h.split("#")[0] for h in per_floor}


def five_scenes() -> tuple[list[EpisodeSpec], dict[str, str]]:
    """Five scenes of two floors, 30 episodes a floor (300 in all), like a Gibson val split."""
    return split({f"{s}#{f}": 30 for s in SCENES for f in (0, 1)})


def test_n_episodes_are_spread_over_every_scene_and_floor() -> None:
    eps, scene_of = five_scenes()
    draw = draw_episodes(eps, 60, 0, scene_of)
    assert len(draw.episodes) == 60 and len({e.episode_id for e in draw.episodes}) == 60
    assert set(Counter(scene_of[e.house_id] for e in draw.episodes).values()) == {12}  # not 60 of Allensville
    assert set(Counter(e.house_id for e in draw.episodes).values()) == {6}
    first = draw.episodes[:5]  # the first few already cover every scene (videos of the first K are spread too)
    assert {scene_of[e.house_id] for e in first} == set(SCENES)
    assert draw.per_house() == {f"{s}#{f}": 6 for s in SCENES for f in (0, 1)}
    assert "60 of the 300 imported episodes, drawn with seed 0" in draw.describe()


def test_the_draw_is_seeded_and_its_prefixes_are_the_smaller_draws() -> None:
    eps, scene_of = five_scenes()
    a, b = draw_episodes(eps, 60, 0, scene_of), draw_episodes(eps, 60, 0, scene_of)
    assert a.episodes == b.episodes
    assert draw_episodes(eps, 60, 1, scene_of).episodes != a.episodes
    assert draw_episodes(list(reversed(eps)), 60, 0, scene_of).episodes == a.episodes  # not the files' order
    assert draw_episodes(eps, 100, 0, scene_of).episodes[:60] == a.episodes  # a resume with more keeps these
    assert [e.episode_id for e in a.episodes[:10]] != [e.episode_id for e in eps[:10]]


def test_a_small_scene_runs_out_and_the_others_fill_in() -> None:
    eps, scene_of = split({"Small#0": 2, "Big#0": 40, "Big#1": 40})
    draw = draw_episodes(eps, 20, 3, scene_of)
    by_scene = Counter(scene_of[e.house_id] for e in draw.episodes)
    assert by_scene == {"Small": 2, "Big": 18}
    assert Counter(e.house_id for e in draw.episodes)["Big#0"] == 9
    everything = draw_episodes(eps, 500, 3, scene_of)  # more than the split has: all of them, drawn
    assert sorted(e.episode_id for e in everything.episodes) == sorted(e.episode_id for e in eps)
    assert "asks for more than the split has" in everything.describe()


def test_without_episodes_every_imported_episode_runs_in_file_order() -> None:
    eps, scene_of = five_scenes()
    draw = draw_episodes(eps, None, 0, scene_of)
    assert draw.episodes == tuple(eps) and draw.seed is None
    assert draw.describe() == "all 300 imported episodes, in file order"
