"""VLM economy: wall time per episode against a loopback OpenAI-compatible server that answers after a latency.

Two agents run the same procedural episodes with ``OpenAIVLMScorer`` pointed at an HTTP server on
127.0.0.1 (no other address) that answers every request after ``--latency-s`` seconds (default 1.0)
with a likelihood that is a fixed function of the image bytes:

* ``every-sync``: the paper's schedule, one call per step, each answered before the step goes on
  (``scoring.rule=every``, ``scoring.background=off``; the ``semnav-paper`` preset);
* ``every-bg``: every frame asked about, calls in the background (the ``semnav`` default with ``openai``;
  at most ``max_in_flight`` calls out, so a frame is skipped while they are);
* ``new-view-bg``: the ``new_view`` rule with background calls.

The server's answers are a hash of the image, not a judgement of it: the SPL figures say nothing about the
rules' quality (``docs/vlm-economy.md`` has those), only the wall times and call counts do.

Run: ``semnav bench economy [--episodes 3] [--latency-s 1.0] [--width 640 --height 480]`` (prints JSON:
per agent, wall seconds per episode, steps, calls per step, SR and SPL, the share of the frames its rule
wanted scored that got an answer (:func:`semnav.eval.report.scoring_summary`), and the wall-time ratio).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
import threading
import time
from dataclasses import replace
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import numpy as np

from semnav.agents import make_agent
from semnav.eval.report import scoring_summary
from semnav.eval.runner import run_episode
from semnav.outcomes.metrics import spl
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import sample_episodes
from semnav.sim.houses import ProceduralHouses

AGENTS: dict[str, dict[str, Any]] = {
    "every-sync": {"rule": "every", "background": "off"},
    "every-bg": {"rule": "every"},
    "new-view-bg": {"rule": "new_view"},
}
"""Scoring settings (``agent.scoring.*``) of the agents compared; ``background`` is ``auto``: on for ``openai``."""


def _server(latency_s: float) -> ThreadingHTTPServer:
    """A chat-completions server on 127.0.0.1 answering after ``latency_s`` with a hash of the request."""

    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"
        disable_nagle_algorithm = True

        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
            pass

        def do_POST(self) -> None:
            raw = self.rfile.read(int(self.headers.get("Content-Length", "0")))
            value = (int(hashlib.sha256(raw).hexdigest()[:8], 16) % 89 + 5) / 100.0
            time.sleep(latency_s)
            body = json.dumps({
                "id": "b", "object": "chat.completion", "created": 0, "model": "bench",
                "choices": [{"index": 0, "message": {"role": "assistant", "content": f"{value:.2f}"},
                             "finish_reason": "stop"}],
                "usage": {"prompt_tokens": 100, "completion_tokens": 2, "total_tokens": 102},
            }).encode()
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

    srv = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    srv.daemon_threads = True
    threading.Thread(target=srv.serve_forever, args=(0.02,), daemon=True).start()
    return srv


def bench_economy(episodes: int = 3, latency_s: float = 1.0, width: int = 640, height: int = 480,
                  seed: int = 0, max_steps: int = 500) -> dict[str, Any]:
    """Run both agents over the same episodes; the figures as a dict."""
    sim = replace(SimConfig(), width=width, height=height, max_steps=max_steps)
    houses = ProceduralHouses()
    specs = sample_episodes(houses, episodes, seed, occupancy=sim.occupancy, camera_height=sim.camera_height)
    srv = _server(latency_s)
    url = f"http://127.0.0.1:{srv.server_address[1]}/v1"
    os.environ.setdefault("OPENAI_API_KEY", "bench")
    env = ObjectNavEnv(houses, sim)
    out: dict[str, Any] = {"latency_s": latency_s, "episodes": episodes, "size": [width, height], "agents": {}}
    try:
        for name, scoring in AGENTS.items():
            agent = make_agent("semnav", sim.embodiment, {
                "scorer": {"name": "openai", "model": "bench", "base_url": url, "timeout": 10 + 2 * latency_s},
                "scoring": scoring})
            rows = []
            for spec in specs:
                rec = run_episode(env, agent, spec, name)
                rows.append(rec)
                logging.getLogger(__name__).info("%s %s: %d steps, %.1f s", name, spec.episode_id, rec.steps,
                                                 rec.extra["wall_s"])
            close = getattr(agent, "close", None)
            if close is not None:
                close()
            calls = sum(r.extra["vlm_usage"]["calls"] for r in rows)
            steps = sum(r.steps for r in rows)
            out["agents"][name] = {
                "wall_s_per_episode": round(float(np.mean([r.extra["wall_s"] for r in rows])), 2),
                "wall_s_per_step": round(sum(r.extra["wall_s"] for r in rows) / max(steps, 1), 4),
                "steps_per_episode": round(steps / len(rows), 1),
                "calls_per_step": round(calls / max(steps, 1), 4),
                "success_rate": round(float(np.mean([r.success for r in rows])), 3),
                "spl": round(float(np.mean([spl(r) for r in rows])), 3),
                "late_answers": int(sum(r.extra.get("agent_counters", {}).get("scores_late", 0) for r in rows)),
                "answered_share": (scoring_summary(rows) or {}).get("answered_share"),
            }
    finally:
        env.close()
        srv.shutdown()
        srv.server_close()
    base = out["agents"]["every-sync"]["wall_s_per_episode"]
    out["wall_time_ratio"] = {name: round(base / max(a["wall_s_per_episode"], 1e-9), 2)
                              for name, a in out["agents"].items() if name != "every-sync"}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=3, help="procedural episodes (default 3)")
    ap.add_argument("--latency-s", type=float, default=1.0, help="seconds the server takes per answer (default 1.0)")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--seed", type=int, default=0, help="episode sampling seed")
    ap.add_argument("--max-steps", type=int, default=500)
    args = ap.parse_args(argv)
    if args.episodes < 1 or args.latency_s < 0:
        ap.error("need --episodes >= 1 and --latency-s >= 0")
    print(json.dumps(bench_economy(args.episodes, args.latency_s, args.width, args.height, args.seed,
                                   args.max_steps), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
