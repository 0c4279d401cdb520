"""``--backend ray``: the same records as ``--workers 1``, a killed actor, a killed driver, the CLI's errors.

One local Ray instance (2 CPUs) serves the whole module (Ray takes seconds to start); the CLI runs connect to
it with ``--ray-address``. The CLI error tests need neither ray nor EGL.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from tests.integration.eval_helpers import lines, plan, six_episodes, without_timing
from tests.integration.proc_helpers import (
    alive,
    cmdline,
    descendants,
    record_count,
    require_proc,
    wait_gone,
    wait_records,
)
from tests.waiting import HANG_GUARD_S

from semnav.cli import main
from semnav.eval.evaluate import run_eval
from semnav.eval.ray_backend import DIED_MESSAGE, RayOptions
from semnav.eval.report import strip_timing
from semnav.eval.run_config import RunConfig
from semnav.sim.env import SimConfig
from semnav.sim.episodes import EpisodeSpec, sample_episodes
from semnav.sim.houses import ProceduralHouses

ROOT = Path(__file__).resolve().parents[2]
CFG = RunConfig(sim=replace(SimConfig(), width=160, height=120))
"""The issue's small episodes: 160 x 120."""
AGENTS = ("oracle", "mapping")
N = 8
SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48"]


# ----------------------------------------------------------------------------- CLI errors (no ray, no EGL needed)
@pytest.mark.parametrize("argv, message", [
    (["eval", "--ray-address", "auto"], "--ray-address goes with --backend ray"),
    (["eval", "--ray-cpus-per-episode", "0.5", "--ray-gpus-per-episode", "1"],
     "--ray-cpus-per-episode, --ray-gpus-per-episode go with --backend ray"),
    (["sweep", "--grid", "agent.scorer.noise_sigma=0,0.1", "--ray-address", "auto"], "--ray-address goes with --backend ray"),
    (["eval", "--backend", "ray", "--ray-gpus-per-episode", "1.5"],
     "--ray-gpus-per-episode must be a fraction below 1 or a whole number (Ray's rule), got 1.5"),
    (["eval", "--backend", "ray", "--ray-cpus-per-episode", "-1"], "--ray-cpus-per-episode must be a finite number >= 0"),
])
def test_ray_options_are_checked_in_one_line(tmp_path: Path, capsys, argv: list[str], message: str) -> None:
    out = tmp_path / "x"
    assert main([*argv, "--out", str(out), "--agent", "oracle", "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("semnav: error: ") and message in err, err
    assert not out.exists()  # nothing written


def test_backend_ray_without_ray_says_which_extra(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError, as when it is absent
    out = tmp_path / "x"
    assert main(["eval", "--backend", "ray", "--out", str(out), "--agent", "oracle", "--episodes", "1", *SMALL_SETS]) == 2
    err = capsys.readouterr().err
    assert err == 'semnav: error: --backend ray needs an optional dependency (ray): pip install "semnav[ray]"\n'
    assert not out.exists()  # refused before the folder was made


@pytest.mark.subprocess
@pytest.mark.network
def test_an_address_nothing_listens_on_is_one_line_and_writes_nothing(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    import socket

    with socket.socket() as sock:  # a port that was free a moment ago: nothing listens there
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    out = tmp_path / "x"
    r = subprocess.run([sys.executable, "-m", "semnav.cli", "eval", "--backend", "ray", "--ray-address",
                        f"127.0.0.1:{port}", "--out", str(out), "--agent", "oracle", "--episodes", "1", *SMALL_SETS],
                       capture_output=True, text=True, timeout=HANG_GUARD_S)  # in its own process: not connected to Ray yet
    assert r.returncode == 2, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith(f"semnav: error: cannot connect to the Ray cluster at 127.0.0.1:{port}: "), r.stderr
    assert not (out / "config.json").exists() and not (out / "episodes.jsonl").exists()


# ----------------------------------------------------------------------------- runs on a local Ray instance
@pytest.fixture(scope="module")
def episodes() -> tuple[EpisodeSpec, ...]:
    six_episodes()  # skips without moderngl / EGL
    return tuple(sample_episodes(ProceduralHouses(), N, 0, CFG.sampler, CFG.sim.occupancy, CFG.sim.camera_height))


@pytest.fixture(scope="module")
def ray_cluster(episodes) -> Iterator[str]:
    """A local Ray instance with 2 CPUs for the module; yields its GCS address (for ``--ray-address``)."""
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        pytest.skip("this process is already connected to Ray")
    path = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])
    ctx = ray.init(address="local", num_cpus=2, logging_level=logging.WARNING,
                   runtime_env={"env_vars": {"PYTHONPATH": path}})  # actors import tests.integration.eval_agents
    try:
        yield str(ctx.address_info["gcs_address"])
    finally:
        ray.shutdown()


@pytest.fixture(scope="module")
def reference(tmp_path_factory, episodes) -> tuple[dict[str, Any], list[dict]]:
    """The ``--workers 1`` run of the module's episodes: its summary and its records without timing."""
    out = tmp_path_factory.mktemp("serial") / "run"
    summary = run_eval(plan(out, episodes, agents=AGENTS, cfg=CFG, workers=1))
    rows = lines(out)
    assert len(rows) == N * len(AGENTS) and not any("error" in d for d in rows)
    return summary, without_timing(rows)


def _ray_plan(out: Path, episodes, **kw: Any) -> Any:
    return plan(out, episodes, agents=kw.pop("agents", AGENTS), cfg=CFG, backend="ray", ray=RayOptions(**kw))


def _actors() -> list[int]:
    """The pids of this test process's Ray actors (``ray::EvalActor`` processes under its raylet)."""
    return [p for p in descendants(os.getpid()) if cmdline(p).startswith("ray::EvalActor") and alive(p)]


def test_ray_gives_the_same_records_as_one_worker(tmp_path: Path, episodes, ray_cluster, reference) -> None:
    s_ref, rows_ref = reference
    out = tmp_path / "ray"
    s = run_eval(_ray_plan(out, episodes))
    rows = lines(out)
    assert sorted((d["agent"], d["episode_id"]) for d in rows) == sorted((d["agent"], d["episode_id"]) for d in rows_ref)
    assert without_timing(rows) == rows_ref
    assert strip_timing(s) == strip_timing(s_ref)
    assert s["agents"]["oracle"]["success_rate"]["mean"] == 1.0
    assert json.loads((out / "config.json").read_text())["backend"] == "ray"
    wait_gone(_actors(), "the run's actors at its end")  # ray.kill is asynchronous

    # a resume has nothing to do: no record is added
    run_eval(_ray_plan(out, episodes))
    assert len(lines(out)) == len(rows)


def test_a_killed_actor_is_replaced_and_every_episode_runs_once(tmp_path: Path, episodes, ray_cluster, reference,
                                                                caplog) -> None:
    require_proc()
    out = tmp_path / "ray"
    killed: list[int] = []
    stop = threading.Event()

    def killer() -> None:  # the event: two records in (14 to go); then SIGKILL one actor
        while not stop.wait(0.01):
            pids = _actors() if record_count(out / "episodes.jsonl") >= 2 else []
            if pids:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])
                return

    t = threading.Thread(target=killer, daemon=True)
    t.start()
    try:
        with caplog.at_level(logging.ERROR, logger="semnav.eval.ray_backend"):
            run_eval(_ray_plan(out, episodes))
    finally:
        stop.set()
        t.join()
    assert killed, "the kill should land mid-run"
    assert any("died while running episode" in r.getMessage() for r in caplog.records), caplog.text
    rows = lines(out)
    assert len(rows) == N * len(AGENTS)  # every (agent, episode) exactly once
    assert without_timing(rows) == reference[1]  # and no error record: the same records as one worker
    assert not alive(killed[0])


def test_an_episode_that_kills_every_actor_becomes_an_error_record(tmp_path: Path, episodes, ray_cluster,
                                                                   caplog) -> None:
    out = tmp_path / "ray"
    with caplog.at_level(logging.ERROR, logger="semnav.eval.ray_backend"):
        s = run_eval(_ray_plan(out, episodes[:3], agents=("dying",), max_retries=1))
    rows = {d["episode_id"]: d for d in lines(out)}
    assert sorted(rows) == ["s0-00000", "s0-00001", "s0-00002"]  # each once
    assert rows["s0-00001"]["error"] == DIED_MESSAGE  # the pool's message
    assert all(rows[k]["success"] for k in ("s0-00000", "s0-00002"))
    deaths = [r.getMessage() for r in caplog.records if "died while running episode s0-00001" in r.getMessage()]
    assert len(deaths) == 2  # run once, retried once (max_retries=1), then the error record
    assert s["agents"]["dying"]["errors"] == 1 and s["agents"]["dying"]["episodes"] == 2


def _eval_cmd(out: Path, n: int, address: str) -> list[str]:
    return [sys.executable, "-m", "semnav.cli", "eval", "--backend", "ray", "--ray-address", address, "--workers", "2",
            "--out", str(out), "--episodes", str(n), "--quiet", "--agent", "oracle", *SMALL_SETS]


def _start_and_wait(out: Path, n: int, address: str, records: int) -> subprocess.Popen:
    """Start ``semnav eval --backend ray`` in its own session; return once ``records`` records are in."""
    proc = subprocess.Popen(_eval_cmd(out, n, address), start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        wait_records(out / "episodes.jsonl", records, proc)
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    return proc


def test_sigterm_then_sigkill_of_the_driver_then_rerun_gives_every_episode_once(tmp_path: Path, episodes,
                                                                                ray_cluster) -> None:
    require_proc()
    out = tmp_path / "run"
    rec = out / "episodes.jsonl"
    n = 24
    # SIGTERM: the run stops the way Ctrl-C stops it (Ray's own SIGTERM handler does not take over)
    proc = _start_and_wait(out, n, ray_cluster, 3)
    try:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=HANG_GUARD_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "semnav: terminated by SIGTERM; re-run the same command to resume" in err
    after_term = rec.read_bytes().count(b"\n")
    assert 3 <= after_term < n, "the signal should land mid-run"
    wait_gone(_actors(), "the actors of a run stopped by SIGTERM")

    # SIGKILL of the driver, with nothing of ours to clean up: Ray kills the actors of a dead driver
    proc = _start_and_wait(out, n, ray_cluster, after_term + 3)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()
    done = rec.read_bytes().count(b"\n")
    assert after_term + 3 <= done < n, "the kill should land mid-run"
    wait_gone(_actors(), "the actors of a killed driver")

    r = subprocess.run(_eval_cmd(out, n, ray_cluster), capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert r.returncode == 0, r.stderr
    rows = lines(out)
    assert sorted(d["episode_id"] for d in rows) == [f"s0-{i:05d}" for i in range(n)]  # every episode exactly once
    assert all("error" not in d and d["success"] for d in rows)
    assert json.loads((out / "summary.json").read_text())["agents"]["oracle"]["episodes"] == n
    assert f"| oracle | {n} | 0 | 1.000 [1.000, 1.000]" in r.stdout
    assert "resuming" in r.stderr
