"""``OVON-v1``: HM3D-OVON's open-vocabulary episodes for habitat-lab (imports habitat; see ``_require``).

Registered in habitat-lab's registry when this module is imported (the ``Semnav-v0`` simulator imports it), unless
habitat-lab already has a dataset of that name. The episodes' goals are category strings (``"couch"``,
``"kitchen cabinet"``): :func:`~semnav.datasets.habitat.objectnav.ovon_as_objectnav` makes each file readable by
habitat's ObjectNav-v1 reader, and the strings are numbered (:func:`~semnav.datasets.habitat.objectnav.category_numbers`)
for habitat's ``objectgoal`` sensor; :class:`~semnav.envs.habitat.agent.HabitatAgent` maps the id back to the
string, which the agent is given as its target.
"""

from __future__ import annotations

import json
from typing import Any

from semnav.envs.habitat._require import require_habitat

habitat = require_habitat()

from habitat.core.registry import registry  # noqa: E402
from habitat.datasets.object_nav.object_nav_dataset import ObjectNavDatasetV1  # noqa: E402

from semnav.datasets.habitat.objectnav import category_numbers, ovon_as_objectnav  # noqa: E402

DATASET_NAME = "OVON-v1"


class OVONDatasetV1(ObjectNavDatasetV1):
    """HM3D-OVON episode files (and ``export-habitat-dataset --format ovon``) as habitat ObjectNav episodes."""

    def __init__(self, config: Any = None) -> None:
        self.category_to_task_category_id: dict[str, int] = {}
        self.category_to_scene_annotation_category_id: dict[str, int] = {}
        super().__init__(config)
        table = category_numbers([str(ep.object_category) for ep in self.episodes])
        self.category_to_task_category_id = table
        self.category_to_scene_annotation_category_id = dict(table)

    def from_json(self, json_str: str, scenes_dir: str | None = None) -> None:
        """Read one OVON file (or content shard) through ObjectNav-v1's reader."""
        super().from_json(json.dumps(ovon_as_objectnav(json.loads(json_str))), scenes_dir=scenes_dir)


if registry.get_dataset(DATASET_NAME) is None:
    registry.register_dataset(name=DATASET_NAME)(OVONDatasetV1)

__all__ = ["DATASET_NAME", "OVONDatasetV1"]
