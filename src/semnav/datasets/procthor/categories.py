"""ProcTHOR's room types and objectTypes as ours (every objectType of ProcTHOR's asset database)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

XYZ = tuple[float, float, float]
"""(x, y, z) metres in Unity's axes (y up)."""


# --------------------------------------------------------------------------------------- tables
ROOM_TYPE: Mapping[str, str] = MappingProxyType(
    {
        "Kitchen": "kitchen",
        "LivingRoom": "living_room",
        "Bedroom": "bedroom",
        "Bathroom": "bathroom",
        "DiningRoom": "dining_room",
        "Office": "office",
        "Hallway": "hallway",
        "Corridor": "hallway",
    }
)
"""ProcTHOR roomType -> our room type. Others fall back to ``living_room`` (with a note)."""

FALLBACK_ROOM_TYPE = "living_room"

PROCTHOR_CATEGORY: Mapping[str, str] = MappingProxyType(
    {
        # targets
        "Bed": "bed",
        "Sofa": "sofa",
        "Chair": "chair",
        "ArmChair": "chair",
        "Toilet": "toilet",
        "Television": "tv_monitor",
        "HousePlant": "plant",
        # our older distractor and structure categories
        "DiningTable": "table",
        "SideTable": "table",
        "CoffeeTable": "coffee_table",
        "CounterTop": "counter",
        "Fridge": "refrigerator",
        "Sink": "sink",
        "SinkBasin": "sink",
        "Shelf": "shelf",
        "ShelvingUnit": "shelf",
        "Desk": "desk",
        "Dresser": "dresser",
        "Bathtub": "bathtub",
        "BathtubBasin": "bathtub",
        "StoveBurner": "stove",
        "Cabinet": "cabinet",
        "FloorLamp": "lamp",
        "DeskLamp": "lamp",
        "TVStand": "tv_stand",
        "WashingMachine": "washing_machine",
        "Doorway": "door_frame",
        "Doorframe": "door_frame",
        "Window": "window",
        # categories of their own (appended to DISTRACTOR_CATEGORIES for ProcTHOR)
        "AlarmClock": "alarm_clock",
        "AluminumFoil": "aluminum_foil",
        "Apple": "apple",
        "BaseballBat": "baseball_bat",
        "BasketBall": "basketball",
        "Blinds": "blinds",
        "Book": "book",
        "Boots": "boots",
        "Bottle": "bottle",
        "Bowl": "bowl",
        "Box": "box",
        "Bread": "bread",
        "ButterKnife": "butter_knife",
        "CD": "cd",
        "Candle": "candle",
        "Cart": "cart",
        "CellPhone": "cell_phone",
        "Cloth": "cloth",
        "ClothesDryer": "clothes_dryer",
        "CoffeeMachine": "coffee_machine",
        "CreditCard": "credit_card",
        "Cup": "cup",
        "Desktop": "desktop",
        "DishSponge": "dish_sponge",
        "DogBed": "dog_bed",
        "Dumbbell": "dumbbell",
        "Egg": "egg",
        "Faucet": "faucet",
        "Footstool": "footstool",
        "Fork": "fork",
        "GarbageBag": "garbage_bag",
        "GarbageCan": "garbage_can",
        "HandTowel": "hand_towel",
        "HandTowelHolder": "hand_towel_holder",
        "Kettle": "kettle",
        "KeyChain": "key_chain",
        "Knife": "knife",
        "Ladle": "ladle",
        "Laptop": "laptop",
        "LaundryHamper": "laundry_hamper",
        "Lettuce": "lettuce",
        "LightSwitch": "light_switch",
        "Microwave": "microwave",
        "Mug": "mug",
        "Newspaper": "newspaper",
        "Ottoman": "ottoman",
        "Painting": "painting",
        "Pan": "pan",
        "PaperTowelRoll": "paper_towel_roll",
        "Pen": "pen",
        "Pencil": "pencil",
        "PepperShaker": "pepper_shaker",
        "Pillow": "pillow",
        "Plate": "plate",
        "Plunger": "plunger",
        "Pot": "pot",
        "Potato": "potato",
        "RemoteControl": "remote_control",
        "RoomDecor": "room_decor",
        "Safe": "safe",
        "SaltShaker": "salt_shaker",
        "ScrubBrush": "scrub_brush",
        "ShowerCurtain": "shower_curtain",
        "ShowerHead": "shower_head",
        "SoapBar": "soap_bar",
        "SoapBottle": "soap_bottle",
        "Spatula": "spatula",
        "Spoon": "spoon",
        "SprayBottle": "spray_bottle",
        "Statue": "statue",
        "Stool": "stool",
        "TableTopDecor": "table_top_decor",
        "TeddyBear": "teddy_bear",
        "TennisRacket": "tennis_racket",
        "TissueBox": "tissue_box",
        "Toaster": "toaster",
        "ToiletPaper": "toilet_paper",
        "ToiletPaperHanger": "toilet_paper_hanger",
        "Tomato": "tomato",
        "Towel": "towel",
        "TowelHolder": "towel_holder",
        "VacuumCleaner": "vacuum_cleaner",
        "Vase": "vase",
        "Watch": "watch",
        "WateringCan": "watering_can",
        "WineBottle": "wine_bottle",
    }
)
"""ProcTHOR objectType -> semnav category (every objectType of ProcTHOR's asset database)."""

FALLBACK_CATEGORY = "other"


def category_of(object_type: str) -> str:
    """Our category for a ProcTHOR objectType (``"other"`` when the type is unknown).

    >>> category_of("ArmChair"), category_of("Television"), category_of("Spaceship")
    ('chair', 'tv_monitor', 'other')
    """
    return PROCTHOR_CATEGORY.get(object_type, FALLBACK_CATEGORY)


