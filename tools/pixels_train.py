"""Train the pixels network (torch, as a tool) on frames of ``tools/pixels_data.py`` and export it to ONNX.

    pip install torch==2.13.0 onnx          # into a venv of its own or the clone's; never a dependency
    nice -n 10 .venv/bin/python tools/pixels_train.py --data data/pixels-train --out src/semnav/data/pixels \
        --minutes 25 --seed 0

The network (:class:`Net`) is a three-level encoder-decoder at 160 x 120 with skips: per-pixel logits
over :data:`semnav.pixels.CLASSES` (bilinearly upsampled inside the graph) and, from the
bottleneck, six view scores in [0, 1] (sigmoid). Loss: class-weighted cross-entropy plus binary
cross-entropy of the scores where the target is defined; AdamW with a warm-up and a cosine decay over the
training's progress, the larger of the steps' share of ``--epochs`` and the wall time's of ``--minutes``
(so a run cut by time still ends annealed; wall time makes a run on a loaded machine differ from one
on an idle machine). Augmentation: horizontal flips, brightness,
contrast and colour jitter, Gaussian pixel noise. Training stops after ``--epochs`` or ``--minutes`` of
wall time, whichever comes first; the last house files of ``--data`` (``--holdout``) are kept for a
loss figure (training houses' split, not the held-out ProcTHOR houses). Writes ``pixels.onnx`` and
``pixels.json`` (the card: command, seeds, data, losses; ``tools/pixels_eval.py`` adds the validation
figures).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from semnav.pixels import CLASSES, INPUT_SIZE, to_input

log = logging.getLogger("pixels_train")

CLASS_WEIGHTS = (0.5, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0)
"""The class weights of ``--class-weights fixed`` (the first shipped weights' training)."""


def make_net(width: int = 16) -> Any:
    """The torch module (imports torch)."""
    import torch
    from torch import nn

    def block(cin: int, cout: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
        return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, padding=dilation, dilation=dilation, bias=False),
                             nn.BatchNorm2d(cout), nn.ReLU(inplace=True))

    w1, w2, w3 = width, 2 * width, 3 * width

    class Net(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.enc1 = nn.Sequential(block(3, w1, 2), block(w1, w1))             # 80 x 60
            self.enc2 = nn.Sequential(block(w1, w2, 2), block(w2, w2))            # 40 x 30
            self.enc3 = nn.Sequential(block(w2, w3, 2), block(w3, w3, 1, 2), block(w3, w3, 1, 4))  # 20 x 15
            self.dec2 = block(w3 + w2, w2)
            self.dec1 = block(w2 + w1, w1)
            self.head = nn.Conv2d(w1, len(CLASSES), 1)
            self.score_conv = block(w3, w3)
            self.score_fc = nn.Sequential(nn.Linear(2 * w3, 64), nn.ReLU(inplace=True), nn.Linear(64, 6))

        def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            e1 = self.enc1(x)
            e2 = self.enc2(e1)
            e3 = self.enc3(e2)
            up = nn.functional.interpolate(e3, size=e2.shape[2:], mode="bilinear", align_corners=False)
            d2 = self.dec2(torch.cat([up, e2], 1))
            up = nn.functional.interpolate(d2, size=e1.shape[2:], mode="bilinear", align_corners=False)
            d1 = self.dec1(torch.cat([up, e1], 1))
            logits = nn.functional.interpolate(self.head(d1), size=x.shape[2:], mode="bilinear", align_corners=False)
            s = self.score_conv(e3)
            pooled = torch.cat([s.mean(dim=(2, 3)), s.amax(dim=(2, 3))], 1)
            return logits, torch.sigmoid(self.score_fc(pooled))

    return Net()


def load(files: Sequence[Path]) -> dict[str, np.ndarray]:
    """The frames of the house files, concatenated (rgb, cls, score)."""
    parts: dict[str, list[np.ndarray]] = {"rgb": [], "cls": [], "score": []}
    for f in files:
        with np.load(f) as z:
            for k in parts:
                parts[k].append(z[k])
    return {k: np.concatenate(v) for k, v in parts.items()}


def augment(rgb: np.ndarray, cls: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Flips, photometric jitter and noise of a batch (N, h, w, 3) uint8 -> float32 0..255."""
    x = rgb.astype(np.float32)
    flip = rng.random(len(x)) < 0.5
    x[flip] = x[flip, :, ::-1]
    cls = cls.copy()
    cls[flip] = cls[flip, :, ::-1]
    n = len(x)
    gain = rng.uniform(0.7, 1.3, (n, 1, 1, 1)) * rng.uniform(0.9, 1.1, (n, 1, 1, 3))
    mean = x.mean(axis=(1, 2, 3), keepdims=True)
    contrast = rng.uniform(0.75, 1.25, (n, 1, 1, 1))
    x = (x - mean) * contrast + mean
    x = x * gain + rng.uniform(-20, 20, (n, 1, 1, 1))
    x += rng.normal(0.0, rng.uniform(0, 6), (n, 1, 1, 1)) * rng.standard_normal(x.shape).astype(np.float32)
    return np.clip(x, 0, 255), cls


def losses(net: Any, rgb: np.ndarray, cls: np.ndarray, score: np.ndarray,
           weights: Sequence[float] = CLASS_WEIGHTS) -> tuple[Any, Any]:
    """(segmentation loss with class ``weights``, score loss) of a batch (float rgb 0..255)."""
    import torch

    x = torch.from_numpy(to_input(rgb))
    logits, pred = net(x)
    seg = torch.nn.functional.cross_entropy(logits, torch.from_numpy(cls.astype(np.int64)),
                                            weight=torch.tensor(list(weights)))
    t = torch.from_numpy(np.nan_to_num(score, nan=0.0))
    m = torch.from_numpy(np.isfinite(score).astype(np.float32))
    bce = torch.nn.functional.binary_cross_entropy(pred.clamp(1e-5, 1 - 1e-5), t, reduction="none")
    return seg, (bce * m).sum() / m.sum().clamp(min=1.0)


def learning_rate(peak: float, progress: float) -> float:
    """Linear warm-up over the first 5 % of training, then a cosine down to 2 % of ``peak`` at ``progress`` 1."""
    import math

    if progress < 0.05:
        return peak * (0.1 + 0.9 * progress / 0.05)
    t = min(1.0, (progress - 0.05) / 0.95)
    return peak * (0.02 + 0.98 * 0.5 * (1.0 + math.cos(math.pi * t)))


def export(net: Any, path: Path) -> None:
    """``net`` to ONNX: input ``rgb`` (N, 3, 120, 160), outputs ``logits`` and ``scores``."""
    import torch

    net.eval()
    w, h = INPUT_SIZE
    dummy = torch.zeros(1, 3, h, w)
    torch.onnx.export(net, (dummy,), str(path), input_names=["rgb"], output_names=["logits", "scores"],
                      dynamic_axes={"rgb": {0: "n"}, "logits": {0: "n"}, "scores": {0: "n"}},
                      opset_version=17, dynamo=False)


def split_files(args: argparse.Namespace) -> tuple[list[Path], list[Path]]:
    """(training files, check files): the last ``--holdout`` files of the first ``--data`` folder, the files of the
    ``--check-house`` houses in any ``--data`` folder and every file of the ``--check`` folders are check files."""
    first = sorted(args.data[0].glob("*.npz"))
    hold = set(first[-args.holdout:] if args.holdout else [])
    for d in args.data:
        index = json.loads((d / "index.json").read_text()) if (d / "index.json").exists() else {}
        hold |= {d / h["file"] for h in index.get("houses", []) if h["house"] in args.check_house}
    train_files = [f for d in args.data for f in sorted(d.glob("*.npz")) if f not in hold]
    check = sorted(hold) + [f for d in args.check for f in sorted(d.glob("*.npz"))]
    return train_files, check


def class_weights(spec: str, cls: np.ndarray) -> tuple[float, ...]:
    """The loss's class weights: ``fixed`` (:data:`CLASS_WEIGHTS`), ``sqrt`` (background 0.5, class k
    0.5 * sqrt(share of background / share of k) of the training pixels: rarer classes weigh more) or a
    comma list of len(CLASSES) numbers."""
    if spec == "fixed":
        return CLASS_WEIGHTS
    if spec == "sqrt":
        share = np.bincount(cls.ravel(), minlength=len(CLASSES)).astype(np.float64)
        share = np.maximum(share / share.sum(), 1e-6)
        return tuple(round(float(0.5 * np.sqrt(share[0] / v)), 3) for v in share)
    w = tuple(float(v) for v in spec.split(","))
    if len(w) != len(CLASSES):
        raise SystemExit(f"--class-weights needs {len(CLASSES)} numbers, got {spec!r}")
    return w


def check_losses(net: Any, val: dict[str, np.ndarray], weights: Sequence[float]) -> dict[str, float]:
    """Mean segmentation and score loss over the check frames (no augmentation)."""
    import torch

    net.eval()
    with torch.no_grad():
        vs = [losses(net, val["rgb"][i:i + 64].astype(np.float32), val["cls"][i:i + 64], val["score"][i:i + 64],
                     weights) for i in range(0, len(val["rgb"]), 64)]
    return {"check_seg_loss": float(np.mean([float(a) for a, _ in vs])),
            "check_score_loss": float(np.mean([float(s) for _, s in vs]))}


def train(args: argparse.Namespace) -> dict[str, Any]:
    """Train and export; returns the card's training part. Ctrl-C (SIGINT) ends the training early and still
    exports; with ``--save-state`` the torch weights are saved (and the ONNX exported) after every epoch."""
    import torch

    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    train_files, hold = split_files(args)
    data = load(train_files)
    val = load(hold) if hold else None
    weights = class_weights(args.class_weights, data["cls"])
    n = len(data["rgb"])
    log.info("%d training frames from %d houses, %d check frames; class weights %s", n, len(train_files),
             0 if val is None else len(val["rgb"]), weights)
    net = make_net(args.width)
    if args.init is not None:  # continue a training: the torch weights a --save-state wrote
        net.load_state_dict(torch.load(args.init, map_location="cpu"))
    params = sum(p.numel() for p in net.parameters())
    opt = torch.optim.AdamW(net.parameters(), lr=args.lr, weight_decay=1e-4)
    steps_per_epoch = max(1, n // args.batch)
    total = args.epochs * steps_per_epoch
    t0, c0 = time.time(), time.process_time()
    history: list[dict[str, Any]] = []
    step = 0
    args.out.mkdir(parents=True, exist_ok=True)
    for epoch in range(args.epochs):
        net.train()
        order = rng.permutation(n)
        seg_sum = sc_sum = 0.0
        b, stop = 0, False
        try:
            for b in range(steps_per_epoch):
                idx = np.sort(order[b * args.batch:(b + 1) * args.batch])
                x, c = augment(data["rgb"][idx], data["cls"][idx], rng)
                seg, sc = losses(net, x, c, data["score"][idx], weights)
                opt.zero_grad()
                (seg + args.score_weight * sc).backward()
                for g in opt.param_groups:
                    g["lr"] = learning_rate(args.lr, max(step / total, (time.time() - t0) / (60.0 * args.minutes)))
                opt.step()
                step += 1
                seg_sum += float(seg.detach())
                sc_sum += float(sc.detach())
                if time.time() - t0 > args.minutes * 60:
                    stop = True
                    break
        except KeyboardInterrupt:
            log.info("interrupted: exporting the weights so far")
            stop = True
        entry: dict[str, Any] = {"epoch": epoch, "steps": step, "seg_loss": seg_sum / (b + 1),
                                 "score_loss": sc_sum / (b + 1), "wall_s": round(time.time() - t0),
                                 "cpu_s": round(time.process_time() - c0)}
        if val is not None:
            entry.update(check_losses(net, val, weights))
        history.append(entry)
        log.info("%s", json.dumps(entry))
        if args.save_state is not None:
            torch.save(net.state_dict(), args.save_state)
            export(net, args.out / "pixels.onnx")
        if stop:
            break
    export(net, args.out / "pixels.onnx")
    return {"params": int(params), "width": args.width, "train_seed": args.seed, "class_weights": list(weights),
            "data": [data_card(d, hold) for d in args.data],
            "check": [data_card(d, sorted(d.glob("*.npz"))) for d in args.check],
            "train_command": "tools/pixels_train.py " + " ".join(sys.argv[1:]),
            "frames": n, "history": history, "torch": torch.__version__,
            "init": None if args.init is None else str(args.init)}


def data_card(folder: Path, hold: Sequence[Path]) -> dict[str, Any]:
    """What a data folder's ``index.json`` says: its command, seed, and which houses trained and which checked."""
    index = json.loads((folder / "index.json").read_text()) if (folder / "index.json").exists() else {}
    names = {f.name for f in hold if f.parent == folder}
    present = {f.name for f in folder.glob("*.npz")}
    houses = [h for h in index.get("houses", []) if h["file"] in present]
    return {"command": "tools/pixels_data.py " + " ".join(index.get("argv", [])), "seed": index.get("seed"),
            "train_houses": [h["house"] for h in houses if h["file"] not in names],
            "check_houses": [h["house"] for h in houses if h["file"] in names]}


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True, type=Path, action="append", help="a data folder (repeatable)")
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--minutes", type=float, default=25.0)
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--lr", type=float, default=3e-3)
    p.add_argument("--width", type=int, default=16)
    p.add_argument("--score-weight", type=float, default=1.0)
    p.add_argument("--holdout", type=int, default=4, help="last house files kept out for the check loss")
    p.add_argument("--check", type=Path, action="append", default=[],
                   help="a data folder of check frames only (training-side houses never trained on; repeatable)")
    p.add_argument("--check-house", action="append", default=[],
                   help="a house id (as in a --data folder's index.json) kept out of training for the check loss")
    p.add_argument("--class-weights", default="fixed", help="fixed, sqrt, or a comma list (see class_weights)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--init", type=Path, default=None, help="start from these torch weights (a --save-state file)")
    p.add_argument("--save-state", type=Path, default=None,
                   help="also save the torch weights here (keep it out of src/: the package ships the ONNX file only)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    card = {"training": train(args)}
    (args.out / "pixels.json").write_text(json.dumps(card, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
