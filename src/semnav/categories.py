"""Object categories, goal ids and semantic ids.

The six ObjectNav target categories carry Habitat HM3D's goal ids (``objectgoal``):
chair 0, bed 1, plant 2, toilet 3, tv_monitor 4, sofa 5. Semantic frames use the same
numbers for targets and continue with structure and distractor categories, so a target's
semantic id equals its goal id. ``-1`` in a semantic frame means "nothing was hit".
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Sequence

from semnav.errors import UnknownCategory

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
and the class name of the COCO detectors (as in ultralytics' ``coco.yaml``). Every other category's
natural name is its own with spaces for ``_`` (:func:`natural_name`)."""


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


def natural_name(category: str) -> str:
    """The words a VLM is asked about and a detector's class is looked up by: :data:`NATURAL_NAMES`, else
    the name with spaces for ``_`` (a name that is no category, such as a robot owner's "red mug", as given).

    >>> natural_name("tv_monitor"), natural_name("coffee_table"), natural_name("red mug")
    ('tv', 'coffee table', 'red mug')
    """
    return NATURAL_NAMES.get(category, category.replace("_", " "))


def object_goal(category: str) -> int:
    """The ``objectgoal`` id of a world category: HM3D's goal id for the six targets, its semantic id
    (:data:`SEMANTIC_ID`, 6 and up) for any other (open-vocabulary episodes).

    >>> object_goal("sofa"), object_goal("laptop") == SEMANTIC_ID["laptop"]
    (5, True)
    """
    if category in GOAL_ID:
        return GOAL_ID[category]
    if category not in SEMANTIC_ID:
        raise ValueError(f"unknown category {category!r}: it has no objectgoal id")
    return SEMANTIC_ID[category]



# ----------------------------------------------------------------------------------- the vocabulary
OBJECT_CATEGORIES: tuple[str, ...] = tuple(c for c in TARGET_CATEGORIES + DISTRACTOR_CATEGORIES if c != "other")
"""The categories an episode may ask for (``--targets all``): every object category of the worlds, not
structure (walls, floors, ceilings, door frames, windows: no instances) and not ``other``."""

SYNONYMS: dict[str, tuple[str, ...]] = {
    # the six HM3D targets
    "chair": ("armchair", "arm chair", "office chair", "dining chair", "desk chair", "seat"),
    "bed": ("double bed", "single bed", "bunk bed"),
    "plant": ("potted plant", "houseplant", "house plant", "pot plant", "indoor plant"),
    "toilet": ("wc", "loo", "toilet bowl", "commode", "lavatory"),
    "tv_monitor": ("tv", "television", "tv monitor", "telly", "tv set", "flat screen", "monitor"),
    "sofa": ("couch", "settee", "loveseat", "love seat"),
    # furniture and fittings
    "table": ("dining table", "side table", "kitchen table", "end table"),
    "cabinet": ("cupboard", "kitchen cabinet"),
    "sink": ("basin", "washbasin", "wash basin", "kitchen sink"),
    "shelf": ("shelving unit", "shelves", "shelving"),
    "counter": ("countertop", "counter top", "kitchen counter", "worktop"),
    "refrigerator": ("fridge", "icebox", "fridge freezer"),
    "stove": ("cooker", "stovetop", "hob", "range", "stove burner", "oven"),
    "bathtub": ("bath", "tub", "bath tub"),
    "desk": ("writing desk", "office desk", "computer desk"),
    "dresser": ("chest of drawers", "drawers", "bureau"),
    "nightstand": ("bedside table", "night table", "night stand", "bedside cabinet"),
    "wardrobe": ("closet", "armoire"),
    "bookshelf": ("bookcase", "book shelf"),
    "lamp": ("floor lamp", "desk lamp", "table lamp", "reading lamp"),
    "tv_stand": ("tv cabinet", "tv unit", "media console", "entertainment center", "tv table"),
    "washing_machine": ("washer", "clothes washer"),
    "coffee_table": ("cocktail table",),
    "rug": ("carpet", "floor mat"),
    "blinds": ("blind", "window blind", "window blinds"),
    "cart": ("trolley", "serving cart"),
    "clothes_dryer": ("dryer", "tumble dryer", "drying machine"),
    "dog_bed": ("pet bed", "dog basket"),
    "footstool": ("foot stool", "footrest", "foot rest"),
    "ottoman": ("pouf", "pouffe"),
    "stool": ("bar stool", "barstool", "step stool"),
    "safe": ("strongbox", "safe box"),
    "laundry_hamper": ("laundry basket", "hamper", "clothes hamper"),
    "garbage_can": ("trash can", "trashcan", "bin", "dustbin", "waste bin", "wastebasket", "waste basket",
                    "rubbish bin", "garbage bin", "trash bin"),
    "light_switch": ("switch", "wall switch"),
    "faucet": ("tap", "water tap"),
    "shower_head": ("showerhead", "shower"),
    "shower_curtain": ("bath curtain",),
    "towel_holder": ("towel rail", "towel rack", "towel bar"),
    "hand_towel_holder": ("hand towel ring", "towel ring"),
    "toilet_paper_hanger": ("toilet roll holder", "toilet paper holder"),
    "painting": ("picture", "artwork", "wall art", "framed picture"),
    "statue": ("sculpture", "figurine"),
    "room_decor": ("decoration", "decor", "room decoration"),
    "table_top_decor": ("tabletop decor", "ornament", "table decoration"),
    "vase": ("flower vase",),
    "candle": ("candlestick",),
    "pillow": ("cushion", "throw pillow"),
    # appliances and electronics
    "microwave": ("microwave oven",),
    "coffee_machine": ("coffee maker", "espresso machine", "coffeemaker"),
    "toaster": ("toaster oven",),
    "kettle": ("electric kettle", "tea kettle"),
    "vacuum_cleaner": ("vacuum", "hoover", "hoover vacuum"),
    "laptop": ("notebook computer", "laptop computer"),
    "desktop": ("desktop computer", "computer", "pc"),
    "cell_phone": ("phone", "mobile phone", "smartphone", "cellphone", "mobile"),
    "remote_control": ("remote", "tv remote", "clicker"),
    "alarm_clock": ("clock", "alarm"),
    "watch": ("wristwatch", "wrist watch"),
    "cd": ("compact disc", "disc"),
    # kitchen things and food
    "pot": ("cooking pot", "stockpot", "stock pot", "saucepan"),
    "pan": ("frying pan", "skillet", "fry pan"),
    "mug": ("coffee mug", "tea mug"),
    "cup": ("teacup", "tea cup"),
    "plate": ("dinner plate", "dish"),
    "bowl": ("cereal bowl", "soup bowl"),
    "knife": ("kitchen knife", "chef knife"),
    "butter_knife": ("table knife",),
    "ladle": ("soup ladle",),
    "spatula": ("turner",),
    "dish_sponge": ("sponge", "kitchen sponge"),
    "paper_towel_roll": ("paper towels", "paper towel", "kitchen roll"),
    "aluminum_foil": ("aluminium foil", "tin foil", "foil"),
    "salt_shaker": ("salt", "salt cellar"),
    "pepper_shaker": ("pepper", "pepper pot", "pepper grinder"),
    "wine_bottle": ("bottle of wine", "wine"),
    "bottle": ("water bottle",),
    "bread": ("loaf", "loaf of bread"),
    # bathroom and cleaning
    "toilet_paper": ("toilet roll", "loo roll", "bog roll"),
    "soap_bottle": ("hand soap", "soap dispenser", "liquid soap"),
    "soap_bar": ("soap", "bar of soap"),
    "towel": ("bath towel",),
    "tissue_box": ("tissues", "box of tissues", "kleenex"),
    "spray_bottle": ("sprayer", "spray"),
    "scrub_brush": ("brush", "scrubbing brush"),
    "plunger": ("toilet plunger",),
    "garbage_bag": ("trash bag", "bin bag", "bin liner", "rubbish bag"),
    "cloth": ("rag", "dust cloth"),
    # things people keep
    "book": ("paperback", "novel"),
    "box": ("carton", "cardboard box"),
    "key_chain": ("keys", "key ring", "keyring", "key"),
    "credit_card": ("bank card", "card", "debit card"),
    "newspaper": ("news paper", "paper"),
    "pen": ("ballpoint pen", "ballpoint", "biro"),
    "teddy_bear": ("teddy", "stuffed animal", "soft toy", "plush toy"),
    "baseball_bat": ("bat",),
    "basketball": ("ball",),
    "tennis_racket": ("racket", "racquet", "tennis racquet"),
    "dumbbell": ("dumbell", "weight", "hand weight"),
    "boots": ("boot", "wellingtons"),
    "watering_can": ("watering pot",),
}
"""Category -> other names people type for it, beside the category's own name and its natural name
(:func:`natural_name`); plurals, case, ``_``/``-``/CamelCase spellings and a leading "a", "the", "my"
are handled by :func:`lookup`. Each name names one category. This is the one table of names: the
detector adapters (class names), the VLM prompts (:func:`natural_name`), the episode sampler
(``--targets``) and the reports read it."""

COCO_CLASSES: tuple[str, ...] = (
    "person", "bicycle", "car", "motorcycle", "airplane", "bus", "train", "truck", "boat", "traffic light",
    "fire hydrant", "stop sign", "parking meter", "bench", "bird", "cat", "dog", "horse", "sheep", "cow",
    "elephant", "bear", "zebra", "giraffe", "backpack", "umbrella", "handbag", "tie", "suitcase", "frisbee",
    "skis", "snowboard", "sports ball", "kite", "baseball bat", "baseball glove", "skateboard", "surfboard",
    "tennis racket", "bottle", "wine glass", "cup", "fork", "knife", "spoon", "bowl", "banana", "apple",
    "sandwich", "orange", "broccoli", "carrot", "hot dog", "pizza", "donut", "cake", "chair", "couch",
    "potted plant", "bed", "dining table", "toilet", "tv", "laptop", "mouse", "remote", "keyboard",
    "cell phone", "microwave", "oven", "toaster", "sink", "refrigerator", "book", "clock", "vase",
    "scissors", "teddy bear", "hair drier", "toothbrush",
)
"""The 80 COCO class names in the standard order (index = class id), as ultralytics' ``coco.yaml`` names
them; a detector's class of a category is looked up among them by :func:`names_of`."""


_ARTICLES = frozenset({"a", "an", "the", "my", "our", "your", "his", "her", "their", "some", "any", "this", "that"})
_CAMEL = re.compile(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])")
_SEPARATORS = re.compile(r"[\s_\-/.,']+")


def words(name: str) -> str:
    """The lower-case words of a name as typed: CamelCase split, ``_ - / .`` as spaces, a leading article
    or possessive dropped. This is the key :func:`lookup` matches on.

    >>> words("TVStand"), words("my  Office_Chair"), words("HousePlant"), words("the TV")
    ('tv stand', 'office chair', 'house plant', 'tv')
    """
    parts = _SEPARATORS.sub(" ", _CAMEL.sub(" ", name.strip())).lower().split()
    while len(parts) > 1 and parts[0] in _ARTICLES:
        parts.pop(0)
    return " ".join(parts)


def _singulars(word: str) -> list[str]:
    """Singular forms an English plural ``word`` may have (most likely first; none for a short word)."""
    if len(word) < 3 or not word.endswith("s") or word.endswith("ss"):
        return []
    out = []
    if word.endswith("ies"):
        out.append(word[:-3] + "y")
    if word.endswith("ves"):
        out += [word[:-3] + "fe", word[:-3] + "f"]
    if word.endswith(("ses", "xes", "zes", "ches", "shes", "oes")):
        out.append(word[:-2])
    out.append(word[:-1])
    return out


def _name_table() -> dict[str, str]:
    """:func:`words` of every name -> its category (category names, natural names, synonyms), checked."""
    table: dict[str, str] = {}
    for c in OBJECT_CATEGORIES:
        for name in (c, natural_name(c), *SYNONYMS.get(c, ())):
            key = words(name)
            if table.setdefault(key, c) != c:
                raise ValueError(f"categories.SYNONYMS: {name!r} names both {table[key]!r} and {c!r}")
    unknown = set(SYNONYMS) - set(OBJECT_CATEGORIES)
    if unknown:
        raise ValueError(f"categories.SYNONYMS: {sorted(unknown)} are not object categories")
    return table


NAMES: dict[str, str] = _name_table()
"""Every name the vocabulary knows (as :func:`words` gives it) -> its category."""

_SQUASHED: dict[str, str] = {k.replace(" ", ""): c for k, c in NAMES.items()}


def names_of(category: str) -> tuple[str, ...]:
    """Every name of ``category`` (its own with spaces, its natural name, its synonyms), natural name first.

    >>> names_of("sofa")[:3]
    ('couch', 'sofa', 'settee')
    """
    return tuple(dict.fromkeys([natural_name(category), words(category)] + [words(s) for s in SYNONYMS.get(category, ())]))


def lookup(name: str) -> str | None:
    """The world category a name denotes, or None: its words, then the last word made singular, each
    also with the spaces left out ("lap top", "tvstand").

    >>> lookup("Couches"), lookup("TELEVISION"), lookup("potted plants"), lookup("knives"), lookup("spaceship")
    ('sofa', 'tv_monitor', 'plant', 'knife', None)
    """
    key = words(name)
    head, _, last = key.rpartition(" ")
    for candidate in [key] + [f"{head} {single}".strip() for single in _singulars(last)]:
        found = NAMES.get(candidate) or _SQUASHED.get(candidate.replace(" ", ""))
        if found is not None:
            return found
    return None


def close_names(name: str, n: int = 3) -> tuple[str, ...]:
    """Up to ``n`` categories whose names are closest to ``name`` (difflib's ratio over :data:`NAMES`).

    >>> close_names("tabel")[0], close_names("refridgerator")
    ('table', ('refrigerator',))
    """
    key = words(name)
    found: list[str] = []
    for match in difflib.get_close_matches(key, list(NAMES), n=4 * n, cutoff=0.6):
        if NAMES[match] not in found:
            found.append(NAMES[match])
    return tuple(found[:n])


def resolve(name: str, strict: bool = True) -> str:
    """The world category of a target name as a user typed it (:func:`lookup`).

    Args:
        name: what was typed ("Couch", "tv", "potted plants", "my laptop").
        strict: refuse a name no category matches; False returns it as typed (stripped) instead, for
            VLM-only runs (a robot's target need not be a category of our worlds).

    Raises:
        UnknownCategory: (``strict``) no category matches; one line with the closest names.

    >>> resolve("Couch"), resolve("red mug", strict=False)
    ('sofa', 'red mug')
    """
    found = lookup(name)
    if found is not None:
        return found
    if not strict:
        return name.strip()
    close = close_names(name)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    raise UnknownCategory(f"unknown target {name!r}: no category of the worlds is called that{hint} (--targets all "
                          "takes every category; --no-strict passes any name through to a VLM)", name, close)


TARGET_SETS: dict[str, tuple[str, ...]] = {"hm3d": TARGET_CATEGORIES, "all": OBJECT_CATEGORIES}
"""Named target selections of ``--targets``: ``hm3d`` (the six ObjectNav targets), ``all`` (every object category)."""


def resolve_targets(spec: str | Sequence[str], strict: bool = True) -> tuple[str, ...]:
    """The categories of a ``--targets`` value: ``hm3d``, ``all``, or names separated by commas.

    Names go through :func:`resolve` (synonyms, plurals and case give the canonical category); duplicates
    are dropped, order kept.

    Raises:
        UnknownCategory: (``strict``) a name no category matches; ValueError for an empty selection.

    >>> resolve_targets("Couch, tv,sofa")
    ('sofa', 'tv_monitor')
    """
    items = [spec] if isinstance(spec, str) else list(spec)
    out: list[str] = []
    for item in items:
        for part in item.split(","):
            if not part.strip():
                continue
            named = TARGET_SETS.get(part.strip().lower())
            out += list(named) if named is not None else [resolve(part, strict)]
    if not out:
        raise ValueError(f"--targets {spec!r} names no category")
    return tuple(dict.fromkeys(out))
