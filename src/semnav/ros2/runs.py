"""Run folders of ``semnav ros2 sim --out`` and ``semnav ros2 bench``: the same files as ``semnav eval``'s.

``config.json`` (command, run config, source, agents), ``episodes.json.gz``, ``episodes.jsonl`` (one
:class:`~semnav.outcomes.metrics.EpisodeRecord` per episode, as eval writes them), ``summary.json`` /
``summary.md`` / ``plots/`` (:func:`semnav.eval.report.write_report`, so ``semnav report DIR`` works), plus
``ros2.json``: the middleware figures (latency from a frame's publication to the command it caused, wall
seconds; the node's CPU per frame) over all episodes.
"""

from __future__ import annotations

import datetime
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from semnav.config import to_dict
from semnav.eval.evaluate import EPISODES_FILENAME, folder_errors
from semnav.eval.records import RECORDS_FILENAME, RecordFile, to_jsonable
from semnav.eval.report import CONFIG_JSON, write_json, write_report
from semnav.eval.run_config import RunConfig
from semnav.outcomes.metrics import EpisodeRecord
from semnav.ros2.simcore import TickLog, finite, percentile
from semnav.sim.episodes import EpisodeSpec, save_episodes

ROS2_JSON = "ros2.json"
"""The middleware figures of a run folder."""


class RunFolder:
    """Writes one agent label's run folder (see the module docstring).

    Args:
        out: the folder (created).
        command: ``"ros2-bench"`` or ``"ros2-sim"`` (kept in ``config.json``).
        cfg: the run config (its ``agents`` section names the label).
        label: the agent label of the records.
        episodes: the episodes, in order.
        source: the episode source's identity (``--houses`` ...), with the seed.
        extra: more keys for ``config.json`` (the mode, the node's settings).
    """

    def __init__(self, out: Path, command: str, cfg: RunConfig, label: str, episodes: Sequence[EpisodeSpec],
                 source: Mapping[str, Any], extra: Mapping[str, Any] | None = None) -> None:
        self.out = Path(out)
        self.label = label
        run = to_dict(cfg)
        specs = run.pop("agents", None) if isinstance(run, dict) else None
        data = {"command": command, "run": run, "source": dict(source), "agents": [label],
                "agent_specs": dict(specs or {}), "episodes": len(episodes), "workers": 1, "backend": "ros2",
                "save_videos": 0, "updated": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                **dict(extra or {})}
        with folder_errors(self.out):
            self.out.mkdir(parents=True, exist_ok=True)
            (self.out / RECORDS_FILENAME).unlink(missing_ok=True)  # a bench always starts afresh
            save_episodes(list(episodes), self.out / EPISODES_FILENAME)
            write_json(self.out / CONFIG_JSON, json.loads(json.dumps(data)))
        self.records = RecordFile(self.out / RECORDS_FILENAME)
        self.logs: list[TickLog] = []

    def add(self, record: EpisodeRecord, tick_log: TickLog | None) -> None:
        """Append one episode's record (and keep its middleware figures)."""
        with folder_errors(self.out):
            self.records.append(to_jsonable(record.to_json()))
        if tick_log is not None:
            self.logs.append(tick_log)

    def add_error(self, spec: EpisodeSpec, error: str) -> None:
        """Append an error record (eval's shape: the episode, the agent, the error line)."""
        from semnav.eval.worker import Job, error_record

        with folder_errors(self.out):
            self.records.append(error_record(Job(self.label, spec), message=error))

    def finish(self) -> dict[str, Any]:
        """Write the summary, plots and ``ros2.json``; return ``ros2.json``'s figures."""
        figures = middleware_figures(self.logs)
        with folder_errors(self.out):
            write_json(self.out / ROS2_JSON, figures)
            write_report(self.out, [self.label])
        return figures


def middleware_figures(logs: Sequence[TickLog]) -> dict[str, Any]:
    """Median / p95 of latency (ms, wall) and node CPU per frame (ms), over every decision of ``logs``."""
    lat = [1000.0 * x for lg in logs for x in lg.latency_s]
    cpu = [x for lg in logs for x in lg.frame_cpu_ms]
    step = [x for lg in logs for x in lg.step_cpu_ms]
    return {
        "decisions": sum(len(lg.decisions) for lg in logs),
        "latency_ms": {"what": "wall clock, the sim publishing the last input of a frame (its odometry; the images went "
                               "just before) -> the sim receiving the command decided on it: both middleware hops and "
                               "the node's work", "n": len(lat),
                       "median": finite(percentile(lat, 50)), "p95": finite(percentile(lat, 95))},
        "node_cpu_ms_per_frame": {"what": "CPU time (time.process_time) of the node process between two decisions: "
                                          "receiving, decoding, the agent, publishing", "n": len(cpu),
                                  "median": finite(percentile(cpu, 50)), "p95": finite(percentile(cpu, 95))},
        "node_step_cpu_ms": {"what": "CPU time (time.thread_time) of the runner step that decided", "n": len(step),
                             "median": finite(percentile(step, 50)), "p95": finite(percentile(step, 95))},
        "resends": sum(lg.resends for lg in logs), "idle_frames": sum(lg.idle_frames for lg in logs),
    }


__all__ = ["ROS2_JSON", "RunFolder", "middleware_figures"]
