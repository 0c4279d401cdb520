"""Object categories, goal ids and semantic ids.

The six ObjectNav target categories carry Habitat HM3D's goal ids (``objectgoal``):
chair 0, bed 1, plant 2, toilet 3, tv_monitor 4, sofa 5. Semantic frames use the same
numbers for targets and continue with structure and distractor categories, so a target's
semantic id equals its goal id. ``-1`` in a semantic frame means "nothing was hit".
"""

from __future__ import annotations

TARGET_CATEGORIES: tuple[str, ...] = ("chair", "bed", "plant", "toilet", "tv_monitor", "sofa")
"""Target categories in HM3D goal-id order (index == objectgoal)."""

STRUCTURE_CATEGORIES: tuple[str, ...] = ("wall", "floor", "ceiling", "door_frame", "window")

DISTRACTOR_CATEGORIES: tuple[str, ...] = (
    "table",
    "cabinet",
    "sink",
    "shelf",
    "counter",
    "refrigerator",
    "stove",
    "bathtub",
    "desk",
    "dresser",
    "nightstand",
    "wardrobe",
    "bookshelf",
    "lamp",
    "tv_stand",
    "washing_machine",
    "coffee_table",
    "rug",
    "other",
    # ProcTHOR objectTypes with no category above (semnav.datasets.procthor.categories maps them; append-only).
    "alarm_clock",
    "aluminum_foil",
    "apple",
    "baseball_bat",
    "basketball",
    "blinds",
    "book",
    "boots",
    "bottle",
    "bowl",
    "box",
    "bread",
    "butter_knife",
    "cd",
    "candle",
    "cart",
    "cell_phone",
    "cloth",
    "clothes_dryer",
    "coffee_machine",
    "credit_card",
    "cup",
    "desktop",
    "dish_sponge",
    "dog_bed",
    "dumbbell",
    "egg",
    "faucet",
    "footstool",
    "fork",
    "garbage_bag",
    "garbage_can",
    "hand_towel",
    "hand_towel_holder",
    "kettle",
    "key_chain",
    "knife",
    "ladle",
    "laptop",
    "laundry_hamper",
    "lettuce",
    "light_switch",
    "microwave",
    "mug",
    "newspaper",
    "ottoman",
    "painting",
    "pan",
    "paper_towel_roll",
    "pen",
    "pencil",
    "pepper_shaker",
    "pillow",
    "plate",
    "plunger",
    "pot",
    "potato",
    "remote_control",
    "room_decor",
    "safe",
    "salt_shaker",
    "scrub_brush",
    "shower_curtain",
    "shower_head",
    "soap_bar",
    "soap_bottle",
    "spatula",
    "spoon",
    "spray_bottle",
    "statue",
    "stool",
    "table_top_decor",
    "teddy_bear",
    "tennis_racket",
    "tissue_box",
    "toaster",
    "toilet_paper",
    "toilet_paper_hanger",
    "tomato",
    "towel",
    "towel_holder",
    "vacuum_cleaner",
    "vase",
    "watch",
    "watering_can",
    "wine_bottle",
)

ALL_CATEGORIES: tuple[str, ...] = TARGET_CATEGORIES + STRUCTURE_CATEGORIES + DISTRACTOR_CATEGORIES
"""Every category; the index is the semantic id rendered into semantic frames."""

SEMANTIC_ID: dict[str, int] = {name: i for i, name in enumerate(ALL_CATEGORIES)}
GOAL_ID: dict[str, int] = {name: i for i, name in enumerate(TARGET_CATEGORIES)}

ROOM_TYPES: tuple[str, ...] = (
    "bedroom",
    "bathroom",
    "kitchen",
    "living_room",
    "dining_room",
    "office",
    "hallway",
)

NATURAL_NAMES: dict[str, str] = {
    "chair": "chair",
    "bed": "bed",
    "plant": "potted plant",
    "toilet": "toilet",
    "tv_monitor": "tv",
    "sofa": "couch",
}
"""Natural-language name of each target: the name VLM prompts use (tv_monitor -> "tv", sofa -> "couch")
and the class name of the COCO detectors (as in ultralytics' ``coco.yaml``)."""


def goal_id(category: str) -> int:
    """HM3D goal id of a target category.

    >>> goal_id("sofa")
    5
    """
    try:
        return GOAL_ID[category]
    except KeyError:
        raise ValueError(f"unknown target category {category!r}; expected one of {TARGET_CATEGORIES}") from None


def category_of_goal(goal: int) -> str:
    """Inverse of :func:`goal_id`.

    >>> category_of_goal(4)
    'tv_monitor'
    """
    if not 0 <= int(goal) < len(TARGET_CATEGORIES):
        raise ValueError(f"objectgoal {goal} out of range 0..{len(TARGET_CATEGORIES) - 1}")
    return TARGET_CATEGORIES[int(goal)]
