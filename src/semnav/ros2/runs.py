"""Run folders of ``semnav ros2 sim --out`` and ``semnav ros2 bench``: the same files as ``semnav eval``'s.

``config.json`` (command, run config, source, agents), ``episodes.json.gz``, ``episodes.jsonl`` (one
:class:`~semnav.outcomes.metrics.EpisodeRecord` per episode, as eval writes them), ``summary.json`` /
``summary.md`` / ``plots/`` (:func:`semnav.eval.report.write_report`, so ``semnav report DIR`` works), plus
``ros2.json``: the middleware figures (latency from a frame's publication to the command it caused, wall
seconds; the node's CPU per frame) over all episodes.

Re-running the same command (the same ``config.json`` but for its time and episode count) resumes the folder: its episode
records are kept (error records are dropped, so those episodes run again) and only the missing episodes run;
``ros2.json`` is rebuilt from every record's ``extra["ros2"]``. A folder with records of another command or
config is refused in one line (use another ``--out``, or delete it), as ``semnav eval`` refuses it.
"""

from __future__ import annotations

import datetime
import json
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from semnav.config import to_dict
from semnav.errors import SemNavError
from semnav.eval.evaluate import EPISODES_FILENAME, folder_errors
from semnav.eval.records import RECORDS_FILENAME, RecordFile, to_jsonable
from semnav.eval.report import CONFIG_JSON, write_json, write_report
from semnav.eval.run_config import RunConfig
from semnav.outcomes.metrics import EpisodeRecord
from semnav.ros2.simcore import TickLog, finite, percentile
from semnav.sim.episodes import EpisodeSpec, save_episodes

log = logging.getLogger("semnav.ros2")

ROS2_JSON = "ros2.json"
"""The middleware figures of a run folder."""

FREE = ("updated", "episodes")
"""``config.json`` keys a resumed folder may differ in (its time; its episode count: with more episodes of the same
sampling the earlier ones are kept)."""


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
        data = json.loads(json.dumps(data))
        self.records = RecordFile(self.out / RECORDS_FILENAME)
        self.logs: list[TickLog] = []
        self.kept: list[EpisodeRecord] = []
        with folder_errors(self.out):
            self.out.mkdir(parents=True, exist_ok=True)
            self.kept = self._resumed(data, {e.episode_id: e for e in episodes})
            save_episodes(list(episodes), self.out / EPISODES_FILENAME)
            write_json(self.out / CONFIG_JSON, data)
        self.logs = [tick_log_of(r) for r in self.kept]

    @property
    def done(self) -> set[str]:
        """The episode ids this folder already has a record of (they are not run again)."""
        return {r.episode_id for r in self.kept}

    def _resumed(self, data: Mapping[str, Any], ids: Mapping[str, EpisodeSpec]) -> list[EpisodeRecord]:
        """The records kept from an earlier run of the same command and config (the file rewritten with them)."""
        path, old = self.out / CONFIG_JSON, None
        if path.exists():
            try:
                old = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                old = None
        same = isinstance(old, dict) and {k: v for k, v in old.items() if k not in FREE} == \
            {k: v for k, v in data.items() if k not in FREE}
        loaded = self.records.load()
        if loaded.rows and not same:
            raise SemNavError(f"{self.out} holds the records of another command or config: use another --out, "
                              "or delete it")
        kept = [r for r in loaded.episodes if r.agent == self.label and same_episode(r, ids.get(r.episode_id))]
        kept = list({r.episode_id: r for r in kept}.values())
        self.records.rewrite(to_jsonable(r.to_json()) for r in kept)
        if kept:
            log.info("%s: resuming, %d of %d episodes already done", self.out, len(kept), len(ids))
        return kept

    def all_records(self, new: Sequence[EpisodeRecord]) -> list[EpisodeRecord]:
        """The kept records and ``new`` ones: the folder's episodes."""
        return [*self.kept, *new]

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


def same_episode(record: EpisodeRecord, spec: EpisodeSpec | None) -> bool:
    """``record`` is of the episode ``spec`` (its house, target and start: the trajectory's first pose)."""
    if spec is None or (record.house_id, record.object_category) != (spec.house_id, spec.object_category):
        return False
    traj = (record.extra or {}).get("trajectory") or []
    return bool(traj) and abs(float(traj[0][0]) - spec.start_position[0]) < 1e-3 and \
        abs(float(traj[0][1]) - spec.start_position[1]) < 1e-3


def tick_log_of(record: EpisodeRecord) -> TickLog:
    """The middleware figures of one record (its ``extra["ros2"]``, as :func:`~semnav.ros2.bench.episode_record`
    writes it), for ``ros2.json`` of a resumed folder."""
    r = dict((record.extra or {}).get("ros2") or {})
    return TickLog(latency_s=[float(x) / 1000.0 for x in r.get("latency_ms", [])],
                   frame_cpu_ms=[float(x) for x in r.get("frame_cpu_ms", [])],
                   step_cpu_ms=[float(x) for x in r.get("step_cpu_ms", [])],
                   resends=int(r.get("resends", 0)), idle_frames=int(r.get("idle_frames", 0)),
                   decisions=["?"] * int(r.get("decisions", 0)))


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


__all__ = ["ROS2_JSON", "RunFolder", "middleware_figures", "tick_log_of"]
