"""The pixels network's speed on one core: frames per second of CPU time (thread time) through onnxruntime.

Run: ``semnav bench pixels [--frames 200] [--size 160x120]`` (prints JSON lines). Needs the extra
``learned``. Rows: ``net`` (one ONNX pass of a frame already at the input size), ``detector`` (the
learned detector's ``detect`` on a frame of ``--size``: resize, network, components; the one-frame
cache is defeated by a new frame each call) and ``scorer`` (the learned scorer on the same frames,
after the detector: the network's output is shared, so this is the scorer's own cost). CPU time is
``time.thread_time`` with onnxruntime on one intra-op thread (and the whole process's CPU time, which
counts any helper thread); wall time is given too (unreliable on a loaded machine).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable, Sequence

import numpy as np

from semnav.perception.learned import LearnedDetector
from semnav.pixels import INPUT_SIZE, PixelsNet
from semnav.scoring.learned import LearnedScorer


def _rate(fn: Callable[[int], object], n: int) -> dict[str, float]:
    fn(0)
    c0, p0, w0 = time.thread_time(), time.process_time(), time.perf_counter()
    for i in range(n):
        fn(i + 1)
    cpu, proc, wall = time.thread_time() - c0, time.process_time() - p0, time.perf_counter() - w0
    return {"frames": n, "cpu_s": round(cpu, 3), "fps_cpu": round(n / max(cpu, 1e-9), 1),
            "fps_process_cpu": round(n / max(proc, 1e-9), 1), "fps_wall": round(n / max(wall, 1e-9), 1)}


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--size", default="160x120", help="WIDTHxHEIGHT of the frames given to the detector")
    args = p.parse_args(argv)
    w, h = (int(v) for v in args.size.split("x"))
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, (args.frames + 1, h, w, 3), dtype=np.uint8)
    small = rng.integers(0, 256, (args.frames + 1, INPUT_SIZE[1], INPUT_SIZE[0], 3), dtype=np.uint8)
    net = PixelsNet(threads=1)
    det = LearnedDetector(net=net)
    scorer = LearnedScorer(net=net)
    rows = [
        {"what": "net", "size": f"{INPUT_SIZE[0]}x{INPUT_SIZE[1]}", **_rate(lambda i: net.run_batch(small[i:i + 1]), args.frames)},
        {"what": "detector", "size": args.size, **_rate(lambda i: det.detect(frames[i], "bed"), args.frames)},
        {"what": "scorer", "size": args.size, **_rate(lambda i: scorer.score(frames[min(i, args.frames)], "bed"), args.frames)},
    ]
    for row in rows:
        print(json.dumps(row))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
