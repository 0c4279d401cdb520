"""Validation figures of the shipped pixels network on frames of ``tools/pixels_data.py`` (onnxruntime, no torch).

    nice -n 10 .venv/bin/python tools/pixels_eval.py --data data/pixels-val --card src/semnav/data/pixels/pixels.json

Everything goes through the parts the agent uses (:class:`~semnav.perception.learned.LearnedDetector`,
:class:`~semnav.scoring.learned.LearnedScorer`, default settings), on frames at the network's input size:

* per target category, frame level: a frame *shows* the category when its pixels cover at least the
  detector's ``min_area_frac`` and their median depth is at most 5 m (the ground-truth detector's
  rule); it is *detected* when the learned detector reports at least one instance. Precision =
  detected and shown / detected, recall = detected and shown / shown.
* mask IoU: the union of the detector's masks against the category's pixels, summed over all frames
  (|pred & true| / |pred | true|).
* the pixel confusion matrix of the network's argmax (rows: true class, columns: predicted; counts).
* the scorer: Spearman rank correlation of its score with the view-score target, over every (frame,
  category) with a defined target, and per category.

Prints a markdown table and, with ``--card``, stores the figures under ``validation`` in the card.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from semnav.categories import TARGET_CATEGORIES
from semnav.perception.learned import LearnedDetector, LearnedDetectorConfig
from semnav.pixels import CLASSES, PixelsNet
from semnav.scoring.learned import LearnedScorer

MAX_RANGE_M = 5.0


def evaluate(files: Sequence[Path], net: PixelsNet, config: LearnedDetectorConfig | None = None) -> dict[str, Any]:
    """The figures of the module docstring over the frames of ``files`` (the detector with ``config``,
    default: the agent's default settings)."""
    from scipy.stats import spearmanr

    det = LearnedDetector(config or LearnedDetectorConfig(), net=net)
    scorer = LearnedScorer(net=net)
    k = len(CLASSES)
    conf = np.zeros((k, k), dtype=np.int64)
    n_cat = len(TARGET_CATEGORIES)
    tp, fp, fn = np.zeros(n_cat, int), np.zeros(n_cat, int), np.zeros(n_cat, int)
    inter, union = np.zeros(n_cat), np.zeros(n_cat)
    pred_s: list[list[float]] = [[] for _ in range(n_cat)]
    true_s: list[list[float]] = [[] for _ in range(n_cat)]
    frames = 0
    for f in files:
        with np.load(f) as z:
            rgb, cls, depth, score = z["rgb"], z["cls"], z["depth"].astype(np.float32), z["score"]
        for i in range(len(rgb)):
            frames += 1
            out = net(rgb[i])
            conf += np.bincount(cls[i].ravel().astype(np.int64) * k + out.probs.argmax(axis=0).ravel(),
                                minlength=k * k).reshape(k, k)
            min_px = det.config.min_area_frac * cls[i].size
            for c, cat in enumerate(TARGET_CATEGORIES):
                true = cls[i] == c + 1
                shown = bool(true.sum() >= min_px and np.median(depth[i][true]) <= MAX_RANGE_M) if true.any() else False
                dets = det.detect(rgb[i], cat)
                pred = np.zeros_like(true)
                for d in dets:
                    pred |= d.mask
                tp[c] += bool(dets) and shown
                fp[c] += bool(dets) and not shown
                fn[c] += (not dets) and shown
                inter[c] += np.count_nonzero(pred & true)
                union[c] += np.count_nonzero(pred | true)
                if np.isfinite(score[i, c]):
                    pred_s[c].append(scorer.score(rgb[i], cat))
                    true_s[c].append(float(score[i, c]))
    rows = []
    for c, cat in enumerate(TARGET_CATEGORIES):
        rho = spearmanr(pred_s[c], true_s[c]).statistic if len(pred_s[c]) > 2 else float("nan")
        rows.append({"category": cat, "shown": int(tp[c] + fn[c]), "detected": int(tp[c] + fp[c]),
                     "precision": float(tp[c] / max(1, tp[c] + fp[c])), "recall": float(tp[c] / max(1, tp[c] + fn[c])),
                     "mask_iou": float(inter[c] / max(1.0, union[c])), "score_spearman": float(rho),
                     "score_pairs": len(pred_s[c])})
    allp = [x for s in pred_s for x in s]
    allt = [x for s in true_s for x in s]
    return {"frames": frames, "houses": len(files), "per_category": rows,
            "score_spearman_all": float(spearmanr(allp, allt).statistic), "score_pairs": len(allp),
            "confusion_classes": list(CLASSES), "confusion": conf.tolist()}


PALETTE = np.array([[40, 40, 40], [230, 60, 60], [60, 200, 60], [40, 120, 255], [240, 220, 40], [220, 60, 220],
                    [40, 220, 220]], dtype=np.uint8)
"""Colour per class of :data:`CLASSES` in the sheet (background dark grey)."""


def sheet(files: Sequence[Path], net: PixelsNet, path: Path, rows: int = 8, seed: int = 0) -> None:
    """A PNG of ``rows`` frames that show a target: RGB | true classes | the network's argmax, 2x enlarged."""
    import cv2

    rng = np.random.default_rng(seed)
    picked = []
    for f in rng.permutation(len(files))[: 4 * rows]:
        with np.load(files[int(f)]) as z:
            shown = np.flatnonzero((z["cls"] > 0).mean(axis=(1, 2)) > 0.01)
            if shown.size:
                i = int(rng.choice(shown))
                picked.append((z["rgb"][i], z["cls"][i]))
        if len(picked) == rows:
            break
    lines = [np.concatenate([rgb, PALETTE[cls], PALETTE[net(rgb).probs.argmax(axis=0)]], axis=1) for rgb, cls in picked]
    img = np.concatenate(lines, axis=0)
    legend = np.zeros((18 * len(CLASSES), img.shape[1], 3), np.uint8)
    for k, name in enumerate(CLASSES):
        legend[18 * k + 3:18 * k + 15, 4:16] = PALETTE[k]
        cv2.putText(legend, name, (22, 18 * k + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1)
    img = np.concatenate([img, legend], axis=0)
    cv2.imwrite(str(path), cv2.resize(img[:, :, ::-1], None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST))


def markdown(fig: dict[str, Any]) -> str:
    """The figures as markdown tables."""
    lines = ["| category | frames showing it | frames detected | precision | recall | mask IoU | scorer Spearman |",
             "|---|---|---|---|---|---|---|"]
    for r in fig["per_category"]:
        lines.append(f"| {r['category']} | {r['shown']} | {r['detected']} | {r['precision']:.2f} | {r['recall']:.2f} "
                     f"| {r['mask_iou']:.2f} | {r['score_spearman']:.2f} |")
    lines += ["", f"Scorer Spearman over all {fig['score_pairs']} (frame, target) pairs: {fig['score_spearman_all']:.3f}",
              "", "Pixel confusion (rows: true class, columns: predicted; share of the row's pixels):", "",
              "| true \\ predicted | " + " | ".join(fig["confusion_classes"]) + " |",
              "|---|" + "---|" * len(fig["confusion_classes"])]
    conf = np.array(fig["confusion"], dtype=np.float64)
    for name, row in zip(fig["confusion_classes"], conf):
        share = row / max(1.0, row.sum())
        lines.append(f"| {name} | " + " | ".join(f"{v:.3f}" for v in share) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True, type=Path, action="append", help="a data folder (repeatable)")
    p.add_argument("--model", default=None, help="an .onnx file (default: the shipped weights)")
    p.add_argument("--card", type=Path, default=None, help="store the figures in this card under --key")
    p.add_argument("--key", default="validation")
    p.add_argument("--sheet", type=Path, default=None, help="also write a PNG of frames: RGB | truth | prediction")
    p.add_argument("--pixel-threshold", type=float, default=None, help="detector setting (default: the agent's)")
    p.add_argument("--min-score", type=float, default=None, help="detector setting (default: the agent's)")
    args = p.parse_args(argv)
    files = [f for d in args.data for f in sorted(d.glob("*.npz"))]
    base = LearnedDetectorConfig()
    config = LearnedDetectorConfig(pixel_threshold=args.pixel_threshold or base.pixel_threshold,
                                   min_score=args.min_score or base.min_score)
    fig = evaluate(files, PixelsNet(args.model), config)
    fig["detector"] = {"pixel_threshold": config.pixel_threshold, "min_score": config.min_score,
                       "min_area_frac": config.min_area_frac}
    index = [json.loads((d / "index.json").read_text()) for d in args.data if (d / "index.json").exists()]
    fig["data"] = [{"command": "tools/pixels_data.py " + " ".join(i.get("argv", [])), "seed": i.get("seed"),
                    "houses": [h["house"] for h in i.get("houses", [])]} for i in index]
    print(markdown(fig))
    if args.sheet is not None:
        sheet(files, PixelsNet(args.model), args.sheet)
    if args.card is not None:
        card = json.loads(args.card.read_text()) if args.card.exists() else {}
        card[args.key] = fig
        args.card.write_text(json.dumps(card, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
