"""The run page's pictures: palette PNGs, scaled down alike to fit the page's byte budget."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from semnav.eval.run_page import _shrink


def noisy_pngs(folder: Path, n: int) -> list[Path]:
    rng = np.random.default_rng(0)
    paths = []
    for i in range(n):
        img = np.full((300, 400, 3), 255, np.uint8)
        img[rng.random((300, 400)) < 0.3] = (30, 90, 200)  # busy: compresses badly, like a map with many marks
        paths.append(folder / f"p{i}.png")
        Image.fromarray(img).save(paths[-1])
    return paths


def test_pictures_within_budget_keep_their_size(tmp_path: Path) -> None:
    pngs = noisy_pngs(tmp_path, 2)
    total = _shrink(pngs, budget=10_000_000)
    assert total == sum(p.stat().st_size for p in pngs)
    for p in pngs:
        with Image.open(p) as im:
            assert im.size == (400, 300) and im.mode == "P"  # palette PNG, full size


def test_pictures_over_budget_are_scaled_down_alike(tmp_path: Path) -> None:
    pngs = noisy_pngs(tmp_path, 6)
    budget = 60_000
    total = _shrink(pngs, budget=budget)
    assert total <= budget and total == sum(p.stat().st_size for p in pngs)
    sizes = set()
    for p in pngs:
        with Image.open(p) as im:
            sizes.add(im.size)
    assert len(sizes) == 1 and next(iter(sizes))[0] < 400
