"""Frontier-scorer timings: parsing, JPEG encoding, the SQLite cache, the simulator stand-in, and
the OpenAI-compatible scorer against an in-process server on 127.0.0.1 (no other address).

Run: ``.venv/bin/python benchmarks/bench_scoring.py [--latency-ms 50] [--calls 64]`` (prints JSON).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import threading
import time
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import numpy as np

from semnav.categories import SEMANTIC_ID
from semnav.datatypes import LabelFrames
from semnav.scoring.openai_vlm import OpenAIVLMScorer
from semnav.scoring.sim_semantic import SimSemanticScorer
from semnav.vlm.cache import AnswerCache, cache_key
from semnav.vlm.image import encode_jpeg
from semnav.vlm.parse import parse_likelihood

ANSWERS = ("0.7", "Likelihood: 0.65 (moderate)", "70%", "7/10", "I cannot tell.", "between 0.6 and 0.8")


def _per_call_ms(fn: Callable[[], object], n: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) * 1000.0 / n


def _labels(h: int = 480, w: int = 640) -> LabelFrames:
    sem = np.full((h, w), SEMANTIC_ID["wall"], np.int32)
    sem[h // 2 :] = SEMANTIC_ID["floor"]
    room = np.zeros((h, w), np.int32)
    room[:, w // 3 : 2 * w // 3] = 1
    sem[:, w // 3 - 8 : w // 3] = SEMANTIC_ID["door_frame"]
    depth = np.where(room == 1, 4.5, 1.5).astype(np.float32)
    return LabelFrames(sem, np.zeros((h, w), np.int32), room, ("hallway", "bathroom"), depth)


def _server(latency_s: float) -> ThreadingHTTPServer:
    body = json.dumps(
        {
            "id": "b",
            "object": "chat.completion",
            "created": 0,
            "model": "bench",
            "choices": [
                {"index": 0, "message": {"role": "assistant", "content": "0.42"}, "finish_reason": "stop"}
            ],
            "usage": {"prompt_tokens": 100, "completion_tokens": 2, "total_tokens": 102},
        }
    ).encode()

    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"
        disable_nagle_algorithm = True

        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
            pass

        def do_POST(self) -> None:
            self.rfile.read(int(self.headers.get("Content-Length", "0")))
            time.sleep(latency_s)
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

    srv = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    srv.daemon_threads = True
    threading.Thread(target=srv.serve_forever, args=(0.02,), daemon=True).start()
    return srv


def bench_scoring(latency_ms: float = 50.0, calls: int = 64) -> dict[str, Any]:
    """All figures as a dict (milliseconds per call, or calls per second)."""
    out: dict[str, Any] = {}
    out["parse_us"] = round(
        _per_call_ms(lambda: [parse_likelihood(a) for a in ANSWERS], 2000) * 1000 / len(ANSWERS), 2
    )
    rgb = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    out["jpeg_640x480_to_512_ms"] = round(_per_call_ms(lambda: encode_jpeg(rgb, 512, 90), 50), 3)

    labels = _labels()
    sim = SimSemanticScorer()
    out["sim_semantic_640x480_ms"] = round(_per_call_ms(lambda: sim.score(rgb, "toilet", labels), 50), 3)

    with tempfile.TemporaryDirectory() as d:
        cache = AnswerCache(d)
        keys = [cache_key("e", "m", str(i), b"") for i in range(500)]
        t0 = time.perf_counter()
        for k in keys:
            cache.put(k, "0.5", 0.5)
        out["cache_put_ms"] = round((time.perf_counter() - t0) * 1000 / len(keys), 4)
        t0 = time.perf_counter()
        for k in keys:
            cache.get(k)
        out["cache_get_ms"] = round((time.perf_counter() - t0) * 1000 / len(keys), 4)
        cache.close()

    srv = _server(latency_ms / 1000.0)
    url = f"http://127.0.0.1:{srv.server_address[1]}/v1"
    images = [np.random.default_rng(i).integers(0, 256, (480, 640, 3), dtype=np.uint8) for i in range(calls)]
    try:
        with tempfile.TemporaryDirectory() as d:
            serial = OpenAIVLMScorer(model="bench", base_url=url, api_key="bench", cache_dir=d)
            t0 = time.perf_counter()
            for im in images[: max(1, calls // 4)]:
                serial.score(im, "bed")
            out["openai_serial_calls_per_s"] = round(max(1, calls // 4) / (time.perf_counter() - t0), 1)
            for conc in (1, 4, 16):
                with tempfile.TemporaryDirectory() as d2:
                    batch = OpenAIVLMScorer(
                        model="bench", base_url=url, api_key="bench", cache_dir=d2, max_concurrency=conc
                    )
                    t0 = time.perf_counter()
                    batch.score_batch(images, "bed")
                    out[f"openai_batch_c{conc}_calls_per_s"] = round(calls / (time.perf_counter() - t0), 1)
                    t0 = time.perf_counter()
                    batch.score_batch(images, "bed")
                    out[f"openai_cached_c{conc}_calls_per_s"] = round(calls / (time.perf_counter() - t0), 1)
                    batch.close()
            serial.close()
    finally:
        srv.shutdown()
        srv.server_close()
    out["server_latency_ms"] = latency_ms
    out["calls"] = calls
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--latency-ms", type=float, default=50.0, help="server delay per request")
    ap.add_argument("--calls", type=int, default=64)
    args = ap.parse_args(argv)
    print(json.dumps(bench_scoring(args.latency_ms, args.calls)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
