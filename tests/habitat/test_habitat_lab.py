"""semnav in habitat-lab: habitat.Env with the Semnav-v0 simulator on exported episodes, driven by HabitatAgent.

The equality test is the issue's contract: on 20 episodes (procedural and shared ProcTHOR), habitat's own
success and SPL equal ours per episode to 1e-6, habitat's GPS and compass equal ours at every step, and the
trajectory equals the one our own runner produces on the same episode.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tests.conftest import PROCTHOR_DIR
from tests.habitat.conftest import HABITAT_LAB

pytestmark = pytest.mark.skipif(not HABITAT_LAB, reason="habitat-lab is not installed here (make test runs these "
                                "tests in .venv-habitat, built with habitat-lab's own pins)")

SIM_SETS = ["sim.width=128", "sim.height=96"]
PROCTHOR_FILE = PROCTHOR_DIR / "procthor-gen-houses27.jsonl.gz"
ASSET_SIZES = PROCTHOR_DIR / "asset_sizes.json"


def _export(out: Path, houses: str, episodes: int, seed: int, asset_sizes: str | None = None) -> Path:
    from semnav.cli import main

    argv = ["export-habitat-dataset", "--out", str(out), "--houses", houses, "--episodes", str(episodes),
            "--seed", str(seed)]
    if asset_sizes:
        argv += ["--asset-sizes", asset_sizes]
    for s in SIM_SETS:
        argv += ["--set", s]
    assert main(argv) == 0
    return out / "objectnav_semnav.yaml"


@pytest.fixture(scope="module")
def procedural_set(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _export(tmp_path_factory.mktemp("hab-proc"), "procedural", 12, 3)


@pytest.fixture(scope="module")
def procthor_set(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not PROCTHOR_FILE.is_file():
        pytest.skip(f"shared ProcTHOR data not found at {PROCTHOR_DIR}")
    return _export(tmp_path_factory.mktemp("hab-procthor"), str(PROCTHOR_FILE), 8, 5, str(ASSET_SIZES))


def _run_habitat(cfg_path: Path, agent_name: str = "semnav") -> dict[str, dict[str, Any]]:
    """Every episode of the dataset through habitat.Env + HabitatAgent: gps, compass, world trajectory, measures."""
    import habitat
    from semnav.datasets.habitat.frames import world_xy, world_yaw
    from semnav.envs.habitat.agent import HabitatAgent
    from semnav.envs.habitat.env import habitat_config

    cfg = habitat_config(cfg_path)
    out: dict[str, dict[str, Any]] = {}
    env = habitat.Env(cfg)
    try:
        agent = HabitatAgent(agent_name, config=cfg, categories=env._dataset, privileged=lambda: env.sim.semnav_info)
        for ep in list(env.episodes):
            env.current_episode = ep
            obs = env.reset()
            agent.reset()
            gps, compass, traj = [], [], []

            def pose() -> tuple[float, float, float]:
                st = env.sim.get_agent_state()
                x, y = world_xy(st.position)
                return (x, y, world_yaw(st.rotation))

            while True:
                gps.append(np.array(obs["gps"]))
                compass.append(np.array(obs["compass"]))
                traj.append(pose())
                if env.episode_over:
                    break
                obs = env.step(agent.act(obs))
            out[ep.info["semnav_episode_id"]] = {"gps": gps, "compass": compass, "trajectory": traj,
                                                 "measures": dict(env.get_metrics())}
    finally:
        env.close()
    return out


def _run_ours(cfg_path: Path, agent_name: str = "semnav") -> dict[str, dict[str, Any]]:
    """The same episodes through our own runner and ObjectNavEnv."""
    from semnav.agents import make_agent
    from semnav.datasets.habitat.objectnav import SceneFile, episode_specs, scene_filename
    from semnav.datasets.sources import house_source
    from semnav.envs.habitat.embodiment import sim_config_from_habitat
    from semnav.envs.habitat.env import habitat_config
    from semnav.eval.runner import run_episode
    from semnav.sim.env import ObjectNavEnv

    cfg = habitat_config(cfg_path)
    sim = sim_config_from_habitat(cfg)
    root = cfg_path.parent
    specs = episode_specs(root / "objectnav" / "val" / "val.json.gz")
    scene = SceneFile.read(root / "scenes" / scene_filename(specs[0].house_id))
    houses, _ = house_source(scene.houses, scene.asset_sizes)
    out: dict[str, dict[str, Any]] = {}
    with ObjectNavEnv(houses, sim) as env:
        for spec in specs:
            gps: list[np.ndarray] = []
            compass: list[np.ndarray] = []

            def hook(obs: dict[str, Any], info: Any, action: Any, rec: Any,
                     gps: list[np.ndarray] = gps, compass: list[np.ndarray] = compass) -> None:
                gps.append(np.array(obs["gps"]))
                compass.append(np.array(obs["compass"]))

            rec = run_episode(env, make_agent(agent_name, sim.embodiment), spec, agent_name, on_step=hook)
            out[spec.episode_id] = {"gps": gps, "compass": compass, "record": rec,
                                    "trajectory": [tuple(p) for p in env.trajectory]}
    return out


def _assert_equal_runs(cfg_path: Path) -> dict[str, float]:
    from semnav.outcomes.metrics import soft_spl, spl

    hab, ours = _run_habitat(cfg_path), _run_ours(cfg_path)
    assert set(hab) == set(ours) and hab
    worst = {"gps": 0.0, "compass": 0.0, "trajectory": 0.0, "spl": 0.0}
    for eid, h in hab.items():
        o = ours[eid]
        rec = o["record"]
        assert len(h["trajectory"]) == len(o["trajectory"]) == rec.steps + 1, eid
        t_h, t_o = np.array(h["trajectory"]), np.array(o["trajectory"])
        dyaw = np.abs((t_h[:, 2] - t_o[:, 2] + math.pi) % (2 * math.pi) - math.pi)
        worst["trajectory"] = max(worst["trajectory"], float(np.abs(t_h[:, :2] - t_o[:, :2]).max()), float(dyaw.max()))
        assert np.allclose(t_h[:, :2], t_o[:, :2], atol=1e-6) and dyaw.max() < 1e-6, eid
        g_h, g_o = np.array(h["gps"]), np.array(o["gps"])
        c_h, c_o = np.array(h["compass"]), np.array(o["compass"])
        worst["gps"] = max(worst["gps"], float(np.abs(g_h - g_o).max()))
        dc = np.abs((c_h - c_o + math.pi) % (2 * math.pi) - math.pi)
        worst["compass"] = max(worst["compass"], float(dc.max()))
        assert np.abs(g_h - g_o).max() <= 1e-6, eid
        assert dc.max() <= 1e-6, eid
        m = h["measures"]
        assert bool(m["success"]) == rec.success, eid
        assert abs(float(m["spl"]) - spl(rec)) <= 1e-6, eid
        assert abs(float(m["soft_spl"]) - soft_spl(rec)) <= 1e-6, eid
        worst["spl"] = max(worst["spl"], abs(float(m["spl"]) - spl(rec)))
    return worst


@pytest.mark.egl
def test_habitat_env_on_semnav_worlds_equals_our_runner(procedural_set: Path, procthor_set: Path) -> None:
    worst = {}
    for cfg in (procedural_set, procthor_set):
        for k, v in _assert_equal_runs(cfg).items():
            worst[k] = max(worst.get(k, 0.0), v)
    print("largest differences habitat vs ours over 20 episodes:", worst)


@pytest.mark.egl
def test_habitat_reset_distance_is_our_geodesic_distance(procedural_set: Path) -> None:
    import habitat
    from semnav.datasets.habitat.objectnav import spec_of_episode
    from semnav.envs.habitat.env import habitat_config

    env = habitat.Env(habitat_config(procedural_set))
    try:
        for ep in list(env.episodes)[:4]:
            env.current_episode = ep
            env.reset()
            spec = spec_of_episode(vars(ep))
            assert abs(env.get_metrics()["distance_to_goal"] - spec.geodesic_distance) < 1e-9
            assert env.sim.is_navigable(ep.start_position)
            assert math.isinf(env.sim.geodesic_distance(ep.start_position, [[1e3, 0.0, 1e3]]))
    finally:
        env.close()


@pytest.mark.egl
def test_eval_env_habitat_writes_records_with_habitat_measures_and_resumes(procedural_set: Path, tmp_path: Path) -> None:
    from semnav.cli import main
    from semnav.eval.records import RECORDS_FILENAME
    from semnav.outcomes.metrics import EpisodeRecord, spl

    out = tmp_path / "run"
    argv = ["eval", "--env", "habitat", "--habitat-config", str(procedural_set), "--episodes", "3", "--out", str(out),
            "--quiet", "--save-videos", "1"]
    assert main(argv) == 0
    rows = [json.loads(line) for line in (out / RECORDS_FILENAME).read_text().splitlines() if line.strip()]
    assert len(rows) == 3
    for d in rows:
        assert "error" not in d, d.get("error")
        hab = d["extra"]["habitat"]
        assert set(hab) >= {"success", "spl", "soft_spl", "distance_to_goal"}
        rec = EpisodeRecord.from_json(d)
        assert bool(hab["success"]) == rec.success
        assert abs(hab["spl"] - spl(rec)) <= 1e-6
    assert (out / "summary.md").is_file()
    assert any((out / "videos").rglob("*.png"))
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["source"]["env"] == "habitat" and cfg["run"]["sim"]["width"] == 128
    assert main(argv) == 0  # resume: nothing left to run
    assert len((out / RECORDS_FILENAME).read_text().splitlines()) == 3
    assert main(["report", str(out), "--topdown", "1"]) == 0  # pictures rebuilt from the scene files
    assert any((out / "topdown").rglob("*.png"))


def test_eval_env_habitat_refuses_sim_settings_and_missing_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from semnav.cli import main

    assert main(["eval", "--env", "habitat", "--out", str(tmp_path / "a")]) == 2
    assert "--habitat-config" in capsys.readouterr().err
    assert main(["eval", "--env", "habitat", "--habitat-config", str(tmp_path / "none.yaml"), "--out",
                 str(tmp_path / "b")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["eval", "--env", "habitat", "--habitat-config", "x.yaml", "--set", "sim.width=64", "--out",
                 str(tmp_path / "c")]) == 2
    assert "--habitat-set" in capsys.readouterr().err


@pytest.mark.egl
def test_missing_scenes_and_wrong_embodiment_are_one_line_errors(procedural_set: Path, tmp_path: Path) -> None:
    from semnav.envs.habitat.env import HabitatObjectNavEnv, habitat_config, load_episodes
    from semnav.errors import SemNavError

    copy = tmp_path / "copy"
    shutil.copytree(procedural_set.parent, copy)
    cfg_text = (copy / "objectnav_semnav.yaml").read_text().replace(str(procedural_set.parent), str(copy))
    (copy / "objectnav_semnav.yaml").write_text(cfg_text)
    for f in (copy / "scenes").iterdir():
        f.unlink()
    with pytest.raises(SemNavError, match="not on disk"):
        load_episodes(habitat_config(copy / "objectnav_semnav.yaml"))
    with pytest.raises(SemNavError, match="radius"):
        HabitatObjectNavEnv(habitat_config(procedural_set, ["habitat.simulator.agents.main_agent.radius=0.3"]))
    with pytest.raises(SemNavError, match="data_path|not on disk"):
        load_episodes(habitat_config(procedural_set, ["habitat.dataset.split=test"]))
    env = HabitatObjectNavEnv(habitat_config(procedural_set))
    try:
        env.env.reset()
        with pytest.raises(SemNavError, match="level camera"):  # look_up is in habitat's action list; we refuse it
            env.env.step("look_up")
    finally:
        env.close()


def test_embodiment_comes_from_the_habitat_config() -> None:
    from semnav.envs.habitat.embodiment import sim_config_from_habitat
    from semnav.envs.habitat.env import habitat_config
    from semnav.sim.env import SimConfig

    hm3d = habitat_config("benchmark/nav/objectnav/objectnav_hm3d.yaml")
    assert sim_config_from_habitat(hm3d) == SimConfig()
    other = habitat_config("benchmark/nav/objectnav/objectnav_hm3d.yaml",
                           ["habitat.simulator.turn_angle=15", "habitat.simulator.forward_step_size=0.1",
                            "habitat.environment.max_episode_steps=300"])
    emb = sim_config_from_habitat(other).embodiment
    assert math.isclose(emb.turn_deg, 15.0) and emb.forward_step_m == 0.1 and emb.max_steps == 300


def test_habitat_agent_maps_mp3d_goals_and_refuses_truth_it_cannot_get() -> None:
    from semnav.envs.habitat.agent import HabitatAgent
    from semnav.errors import ConfigError

    mp3d = ["chair", "table", "picture", "cabinet", "cushion", "sofa", "bed", "chest_of_drawers", "plant", "sink",
            "toilet", "stool", "towel", "tv_monitor", "shower", "bathtub", "counter", "fireplace", "gym_equipment",
            "seating", "clothes"]
    with pytest.raises(ConfigError, match="truth"):
        HabitatAgent("semnav")  # ground-truth detector and simulator scorer need labels
    from semnav.datatypes import Embodiment, LabelFrames

    emb = Embodiment()
    obs = {"rgb": np.zeros((480, 640, 3), np.uint8), "depth": np.full((480, 640, 1), 0.5, np.float32),
           "gps": np.zeros(2, np.float32), "compass": np.zeros(1, np.float32),
           "objectgoal": np.array([mp3d.index("fireplace")], np.int64)}
    blank = np.full((480, 640), -1, np.int32)
    labels = LabelFrames(blank, blank, blank, ())
    agent = HabitatAgent("semnav", embodiment=emb, categories={c: i for i, c in enumerate(mp3d)},
                         privileged=lambda: {"labels": labels})
    assert agent.target_of(obs) == "fireplace"
    agent.reset()
    a = agent.act(obs)
    assert a["action"] in {"stop", "move_forward", "turn_left", "turn_right"}
    assert agent.agent.target == "fireplace"


def test_the_truth_refusal_suggests_only_registered_parts_that_read_no_labels() -> None:
    """Issue 26: the refusal suggested a detector 'yolo', which is not registered (it is 'ultralytics')."""
    import ast

    from semnav.envs.habitat.agent import HabitatAgent
    from semnav.errors import ConfigError
    from semnav.registry import lookup, names

    with pytest.raises(ConfigError) as e:
        HabitatAgent("semnav")
    msg = str(e.value)
    swap = ast.literal_eval(msg[msg.index("overrides ") + len("overrides "):msg.rindex(")")])
    assert swap and "yolo" not in msg
    for kind, choice in swap.items():
        assert choice["name"] in names(kind) and not lookup(kind, choice["name"]).needs_labels
    with pytest.raises(ConfigError, match="reads simulator truth itself"):
        HabitatAgent("oracle")


@pytest.mark.egl
def test_habitat_benchmark_evaluates_a_habitat_agent(procedural_set: Path) -> None:
    """habitat's own evaluation loop (``Benchmark.evaluate``) drives HabitatAgent on Semnav-v0."""
    import habitat
    import semnav.envs.habitat.simulator  # noqa: F401  (registers Semnav-v0)
    from semnav.envs.habitat.agent import HabitatAgent

    bench = habitat.Benchmark(str(procedural_set))
    env = bench._env
    agent = HabitatAgent("semnav", config=habitat.get_config(str(procedural_set)), categories=env._dataset,
                         privileged=lambda: env.sim.semnav_info)
    metrics = bench.evaluate(agent, num_episodes=3)
    assert set(metrics) >= {"success", "spl", "soft_spl", "distance_to_goal"}
    assert 0.0 <= metrics["spl"] <= metrics["success"] <= 1.0
    assert metrics["success"] > 0.0  # the oracle-perception agent finds most of these targets


@pytest.mark.egl
@pytest.mark.subprocess
def test_eval_env_habitat_with_workers_matches_one_process(procedural_set: Path, tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """Worker processes build their own habitat.Env (HabitatEnvFactory is picklable); results do not depend on it."""
    from tests.conftest import REPO

    from semnav.cli import main
    from semnav.eval.records import RECORDS_FILENAME

    site = tmp_path / "site"
    site.mkdir()
    # spawned workers are fresh interpreters: give them the stand-ins too (real habitat-sim needs none of this)
    (site / "sitecustomize.py").write_text("from tests.habitat.standins import install\ninstall()\n")
    monkeypatch.setenv("PYTHONPATH", f"{site}:{REPO}")

    def run(workers: int) -> dict[str, Any]:
        out = tmp_path / f"w{workers}"
        assert main(["eval", "--env", "habitat", "--habitat-config", str(procedural_set), "--episodes", "4",
                     "--workers", str(workers), "--out", str(out), "--quiet"]) == 0
        rows = [json.loads(x) for x in (out / RECORDS_FILENAME).read_text().splitlines() if x.strip()]
        return {d["episode_id"]: (d["extra"]["trajectory"], d["extra"]["habitat"]) for d in rows}

    assert run(2) == run(1)


def test_no_egl_device_is_a_one_line_error(procedural_set: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import semnav.envs.habitat.env as henv
    from semnav.errors import SemNavError

    def no_gpu(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("Platform::WindowlessEglApplication::tryCreateContext(): unable to find CUDA device 0 "
                           "among 0 EGL devices in total\nmore lines")

    monkeypatch.setattr(henv.habitat, "Env", no_gpu)
    with pytest.raises(SemNavError, match="no EGL/GPU device") as e:
        henv.HabitatObjectNavEnv(henv.habitat_config(procedural_set))
    assert "\n" not in str(e.value) and "gpu_device_id" in str(e.value)


def test_habitat_env_reports_the_same_measures_as_ours_step_by_step(procedural_set: Path) -> None:
    """The same actions through HabitatObjectNavEnv (Semnav-v0) and ObjectNavEnv: the task's measures (collisions,
    path length, distance to goal, success) agree at every step, free moves and blocked ones alike."""
    from semnav.datasets.habitat.objectnav import SceneFile, scene_filename
    from semnav.datasets.sources import house_source
    from semnav.datatypes import Action
    from semnav.envs.habitat.embodiment import sim_config_from_habitat
    from semnav.envs.habitat.env import HabitatObjectNavEnv, habitat_config, load_episodes
    from semnav.sim.env import ObjectNavEnv

    cfg = habitat_config(procedural_set)
    _, specs = load_episodes(cfg)
    scene = SceneFile.read(procedural_set.parent / "scenes" / scene_filename(specs[0].house_id))
    houses, _ = house_source(scene.houses, scene.asset_sizes)
    actions = [Action.MOVE_FORWARD] * 30 + [Action.TURN_LEFT] * 3 + [Action.MOVE_FORWARD] * 30 + [Action.STOP]
    keys = ("steps", "collisions", "collided", "path_length", "distance_to_goal", "success", "stopped")
    hab = HabitatObjectNavEnv(cfg)
    try:
        with ObjectNavEnv(houses, sim_config_from_habitat(cfg)) as ours:
            _, hi = hab.reset(options={"episode": specs[0]})
            _, oi = ours.reset(options={"episode": specs[0]})
            blocked = 0
            for a in actions:
                assert {k: hi[k] for k in keys} == pytest.approx({k: oi[k] for k in keys}), (a, hi["steps"])
                _, _, term, trunc, hi = hab.step(a)
                _, _, _, _, oi = ours.step(a)
                blocked += int(oi["collided"])
                if term or trunc:
                    break
            assert {k: hi[k] for k in keys} == pytest.approx({k: oi[k] for k in keys})
            assert blocked > 0 and oi["collisions"] == blocked  # 30 steps ahead meet a wall at least once
            assert hi["collisions"] < sum(a == Action.MOVE_FORWARD for a in actions)  # free moves are not collisions
    finally:
        hab.close()
