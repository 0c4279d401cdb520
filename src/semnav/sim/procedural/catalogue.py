"""The furniture catalogue of the procedural generator: item name -> category and size ranges.

Sizes are ``(length, width, height)`` ranges in metres; length runs along the item's local x, its
front-back axis (local +x is the FRONT, the side a person uses), width along local y.
"""

from __future__ import annotations

# name -> (category, length range, width range, height range); length along local x (front-back).
CATALOGUE: dict[str, tuple[str, tuple[float, float], tuple[float, float], tuple[float, float]]] = {
    "double_bed": ("bed", (1.95, 2.1), (1.4, 1.8), (0.5, 0.65)),
    "single_bed": ("bed", (1.9, 2.05), (0.9, 1.0), (0.5, 0.6)),
    "nightstand": ("nightstand", (0.38, 0.45), (0.4, 0.5), (0.5, 0.6)),
    "table_lamp": ("lamp", (0.25, 0.3), (0.25, 0.3), (0.35, 0.5)),
    "floor_lamp": ("lamp", (0.3, 0.4), (0.3, 0.4), (1.4, 1.7)),
    "wardrobe": ("wardrobe", (0.55, 0.65), (0.9, 1.6), (1.9, 2.1)),
    "dresser": ("dresser", (0.45, 0.55), (0.9, 1.4), (0.75, 0.9)),
    "desk": ("desk", (0.6, 0.75), (1.1, 1.5), (0.72, 0.76)),
    "desk_chair": ("chair", (0.5, 0.55), (0.5, 0.55), (0.85, 1.0)),
    "dining_chair": ("chair", (0.45, 0.5), (0.45, 0.5), (0.85, 0.95)),
    "armchair": ("chair", (0.75, 0.9), (0.75, 0.9), (0.8, 0.95)),
    "tv": ("tv_monitor", (0.08, 0.12), (0.9, 1.3), (0.55, 0.75)),
    "small_tv": ("tv_monitor", (0.08, 0.1), (0.6, 0.8), (0.4, 0.5)),
    "monitor": ("tv_monitor", (0.15, 0.2), (0.5, 0.6), (0.35, 0.45)),
    "tv_stand": ("tv_stand", (0.4, 0.5), (1.3, 1.8), (0.45, 0.55)),
    "sofa": ("sofa", (0.85, 0.95), (1.8, 2.4), (0.8, 0.9)),
    "loveseat": ("sofa", (0.8, 0.9), (1.4, 1.6), (0.8, 0.9)),
    "coffee_table": ("coffee_table", (0.55, 0.65), (0.9, 1.2), (0.4, 0.48)),
    "bookshelf": ("bookshelf", (0.3, 0.38), (0.8, 1.0), (1.8, 2.0)),
    "shelf": ("shelf", (0.28, 0.35), (0.8, 1.2), (0.9, 1.2)),
    "cabinet": ("cabinet", (0.4, 0.5), (0.8, 1.2), (0.8, 0.95)),
    "sideboard": ("cabinet", (0.45, 0.5), (1.2, 1.8), (0.8, 0.9)),
    "dining_table": ("table", (0.85, 1.0), (1.4, 1.9), (0.74, 0.77)),
    "kitchen_table": ("table", (0.7, 0.8), (0.8, 1.2), (0.74, 0.77)),
    "counter": ("counter", (0.6, 0.6), (0.6, 1.2), (0.9, 0.92)),
    "kitchen_sink": ("sink", (0.6, 0.6), (0.8, 0.9), (0.9, 0.92)),
    "stove": ("stove", (0.6, 0.62), (0.6, 0.6), (0.9, 0.92)),
    "refrigerator": ("refrigerator", (0.65, 0.75), (0.6, 0.8), (1.75, 1.9)),
    "vanity": ("sink", (0.45, 0.55), (0.55, 0.8), (0.82, 0.88)),
    "bathtub": ("bathtub", (0.7, 0.8), (1.6, 1.75), (0.5, 0.6)),
    "toilet": ("toilet", (0.65, 0.72), (0.38, 0.42), (0.72, 0.8)),
    "washing_machine": ("washing_machine", (0.58, 0.62), (0.58, 0.62), (0.84, 0.86)),
    "plant": ("plant", (0.35, 0.5), (0.35, 0.5), (0.6, 1.3)),
    "small_plant": ("plant", (0.2, 0.28), (0.2, 0.28), (0.25, 0.4)),
    "storage_box": ("other", (0.35, 0.5), (0.35, 0.6), (0.3, 0.5)),
}
ROUND_ITEMS = ("plant", "small_plant", "floor_lamp", "table_lamp")
"""Items with a round footprint: their width is drawn equal to their length."""
