"""Simulator noise (issue 27): each model's statistics match its definition; noise off changes nothing."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import stats
from tests.houses import two_room_house

from semnav.config import ConfigError, from_mapping
from semnav.datatypes import Action, Pose2D
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseList
from semnav.sim.noise import (
    LOCOBOT,
    FrameDelivery,
    NoiseConfig,
    Odometer,
    actuate,
    kinect_sigma,
    noisy_depth,
    noisy_rgb,
    slide,
)
from semnav.sim.render import RenderedFrame

N = 20000


def _truncnorm_moments(mean: float, var: float, low: float | None = None) -> tuple[float, float]:
    sd = math.sqrt(var)
    a = -3.0 if low is None else max(-3.0, (low - mean) / sd)
    d = stats.truncnorm(a, 3.0, loc=mean, scale=sd)
    return float(d.mean()), float(d.var())


@pytest.mark.parametrize("multiplier", [1.0, 2.0])
def test_forward_actuation_noise_matches_locobot_ilqr(multiplier: float) -> None:
    rng = np.random.default_rng(1)
    lin = LOCOBOT["ILQR"].linear
    draws = np.array([actuate(rng, 0.25, 0.0, multiplier, LOCOBOT["ILQR"]) for _ in range(N)])
    low = -0.95 * 0.25 / multiplier
    for k, (mu, var, lo, sign) in enumerate([(lin.xy_mean[0], lin.xy_var[0], low, 1.0),
                                             (lin.xy_mean[1], lin.xy_var[1], None, -1.0),  # right -> left
                                             (lin.yaw_mean, lin.yaw_var, None, 1.0)]):
        m, v = _truncnorm_moments(mu, var, lo)
        noise = (draws[:, k] - (0.25 if k == 0 else 0.0)) * sign / multiplier
        assert noise.mean() == pytest.approx(m, abs=4 * math.sqrt(v / N))
        assert noise.var() == pytest.approx(v, rel=0.05)
    assert draws[:, 0].min() >= 0.05 * 0.25 - 1e-12  # a move never reverses


def test_turn_actuation_noise_overshoots_either_way() -> None:
    rng = np.random.default_rng(2)
    rot = LOCOBOT["ILQR"].rotational
    turn = math.radians(30)
    m, v = _truncnorm_moments(rot.yaw_mean, rot.yaw_var, -0.95 * turn)
    left = np.array([actuate(rng, 0.0, turn, 1.0, LOCOBOT["ILQR"])[2] for _ in range(N)]) - turn
    right = np.array([actuate(rng, 0.0, -turn, 1.0, LOCOBOT["ILQR"])[2] for _ in range(N)]) + turn
    assert left.mean() == pytest.approx(m, abs=4 * math.sqrt(v / N))
    assert -right.mean() == pytest.approx(m, abs=4 * math.sqrt(v / N))
    assert left.var() == pytest.approx(v, rel=0.05) and right.var() == pytest.approx(v, rel=0.05)
    assert actuate(rng, 0.25, 0.0, 0.0, LOCOBOT["ILQR"]) == (0.25, 0.0, 0.0)


def test_odometry_drift_is_a_random_walk_of_the_documented_size() -> None:
    cfg = NoiseConfig(odometry=1.0, odometry_drift=0.02, odometry_turn_drift=1.0 / 30.0)
    rng = np.random.default_rng(3)
    ends = []
    for _ in range(2000):
        odo = Odometer(Pose2D(0.0, 0.0, 0.0), cfg, rng)
        for _ in range(4):
            odo.step((0.25, 0.0, 0.0), (0.25, 0.0, 0.0))
        ends.append((odo.pose.x, odo.pose.y))
    e = np.array(ends)
    # four 0.25 m steps: along-track sd 0.02 * 0.25 * sqrt(4) = 1 cm
    assert e[:, 0].mean() == pytest.approx(1.0, abs=0.001)
    assert e[:, 0].std() == pytest.approx(0.02 * 0.25 * 2, rel=0.08)
    turns = []
    for _ in range(4000):
        odo = Odometer(Pose2D(0.0, 0.0, 0.0), cfg, rng)
        odo.step((0.0, 0.0, math.radians(30)), (0.0, 0.0, math.radians(30)))
        turns.append(odo.pose.yaw - math.radians(30))
    assert np.std(turns) == pytest.approx(math.radians(1.0), rel=0.08)  # 1 deg per 30 deg turn
    assert abs(np.mean(turns)) < 4 * math.radians(1.0) / math.sqrt(4000)


def test_odometry_follows_the_commanded_or_the_actuated_motion() -> None:
    rng = np.random.default_rng(0)
    cmd = Odometer(Pose2D(0, 0, 0), NoiseConfig(odometry=1.0, odometry_drift=0.0, odometry_turn_drift=0.0), rng)
    act = Odometer(Pose2D(0, 0, 0), NoiseConfig(odometry=1.0, odometry_drift=0.0, odometry_turn_drift=0.0,
                                                odometry_reference="actuated"), rng)
    for o in (cmd, act):
        o.step((0.25, 0.0, 0.0), (0.3, 0.05, 0.1))
    assert (cmd.pose.x, cmd.pose.y, cmd.pose.yaw) == pytest.approx((0.25, 0.0, 0.0))
    assert (act.pose.x, act.pose.y, act.pose.yaw) == pytest.approx((0.3, 0.05, 0.1))


def test_depth_axial_noise_follows_the_kinect_model() -> None:
    rng = np.random.default_rng(4)
    cfg = NoiseConfig(depth=1.0, depth_edge_drop=0.0, depth_dark_drop=0.0, depth_shiny_drop=0.0)
    grey = np.full((200, 200, 3), 128, np.uint8)
    for z, mult in ((1.0, 1.0), (3.0, 1.0), (4.5, 2.0)):
        out = noisy_depth(rng, np.full((200, 200), z, np.float32), grey, replace(cfg, depth=mult), 5.0)
        assert out.mean() == pytest.approx(z, abs=4 * mult * kinect_sigma(z) / 200)
        assert out.std() == pytest.approx(mult * float(kinect_sigma(z)), rel=0.03)
    assert float(kinect_sigma(3.0)) == pytest.approx(0.0012 + 0.0019 * 2.6 ** 2)


def test_depth_missing_returns_at_edges_dark_shiny_and_beyond_range() -> None:
    rng = np.random.default_rng(5)
    cfg = NoiseConfig(depth=1.0, depth_edge_drop=0.5, depth_dark_drop=0.3, depth_shiny_drop=0.2)
    z = np.full((100, 100), 2.0, np.float32)
    z[:, 50:] = 3.0  # an edge between columns 49 and 50
    z[:10, :] = np.inf  # nothing hit
    z[10:20, :] = 6.0  # beyond the 5 m range
    rgb = np.full((100, 100, 3), 128, np.uint8)
    rgb[40:70, :40] = 2  # dark
    rgb[70:100, :40] = 255  # shiny
    out = noisy_depth(rng, z, rgb, cfg, 5.0)
    assert (out[:20] == 0).all()  # no return beyond range
    edge = out[20:, 49:51]
    assert (edge == 0).mean() == pytest.approx(0.5, abs=0.12)
    assert (out[40:70, :40] == 0).mean() == pytest.approx(0.3, abs=0.05)
    assert (out[70:100, :40] == 0).mean() == pytest.approx(0.2, abs=0.05)
    assert (out[21:40, :40] == 0).mean() == 0.0  # plain grey, no edge (row 20 borders the far band): a return
    doubled = noisy_depth(rng, z, rgb, replace(cfg, depth=2.0), 5.0)
    assert (doubled[40:70, :40] == 0).mean() == pytest.approx(0.6, abs=0.05)  # probability x multiplier


def test_rgb_noise_is_habitats_gaussian() -> None:
    rng = np.random.default_rng(6)
    img = np.full((300, 300, 3), 128, np.uint8)
    out = noisy_rgb(rng, img, 0.5).astype(np.float64) / 255.0
    # sigma 0.2 x 0.5 = 0.1 on [0, 1]; truncation to uint8 lowers the mean by half a level on average
    assert out.std() == pytest.approx(0.1, rel=0.03)
    assert out.mean() == pytest.approx(128 / 255 - 0.5 / 255, abs=0.002)


def test_frames_arrive_late_or_not_at_all_at_their_rates() -> None:
    from semnav.datatypes import LabelFrames

    rng = np.random.default_rng(7)
    d = FrameDelivery(NoiseConfig(frames=2.0, frame_late=0.05, frame_drop=0.1), rng)
    lab = LabelFrames(np.zeros((2, 2), np.int32), np.zeros((2, 2), np.int32), np.zeros((2, 2), np.int32), ())
    n = 20000
    for i in range(n):
        rgb, depth, labels = d.deliver(np.full((2, 2, 3), i % 250, np.uint8), np.full((2, 2, 1), 0.5, np.float32), lab)
        if d.dropped and depth[0, 0, 0] == 0.0:
            assert (labels.semantic == -1).all()
    assert d.late / n == pytest.approx(0.1, abs=0.01)
    assert d.dropped / n == pytest.approx(0.2, abs=0.012)


def test_slide_goes_along_a_wall() -> None:
    def free(a: np.ndarray, b: np.ndarray) -> bool:  # a wall at x = 1
        return bool(a[0] < 1.0 and b[0] < 1.0)

    end = slide(free, np.array([0.8, 0.0]), np.array([1.2, 0.4]))
    assert end[0] == pytest.approx(1.0, abs=0.01) and end[1] > 0.35  # the y motion survives
    assert slide(free, np.array([0.0, 0.0]), np.array([0.5, 0.0])) == pytest.approx([0.5, 0.0])


def test_presets_and_settings_from_the_command_line() -> None:
    sim = from_mapping(SimConfig, {"noise": "robot"}, "sim")
    assert (sim.noise.actuation, sim.noise.depth, sim.noise.rgb, sim.noise.slide, sim.noise.odometry) == (1, 1, 1, True, 0)
    sim = from_mapping(SimConfig, {"noise": {"preset": "robot-drift", "depth": 2}}, "sim")
    assert sim.noise.odometry == 1.0 and sim.noise.depth == 2.0 and sim.noise.actuation == 1.0
    assert not SimConfig().noise.active
    with pytest.raises(ConfigError, match="sim.noise"):
        from_mapping(SimConfig, {"noise": "lidar"}, "sim")
    with pytest.raises(ConfigError, match="sim.noise.depth"):
        from_mapping(SimConfig, {"noise": {"depth": -1}}, "sim")


class _FlatRenderer:
    """A renderer stand-in: the same grey wall 3 m ahead from any pose (no GL)."""

    def load_house(self, house: object) -> None:
        pass

    def render(self, pose: Pose2D) -> RenderedFrame:
        h, w = 30, 40
        z = np.full((h, w), 3.0, np.float32)
        z[:, :5] = np.inf
        return RenderedFrame(np.full((h, w, 3), 120, np.uint8), z, np.zeros((h, w), np.int32),
                             np.zeros((h, w), np.int32), np.zeros((h, w), np.int32))

    def close(self) -> None:
        pass


def _run(config: SimConfig, actions: list[Action]) -> list[tuple]:
    env = ObjectNavEnv(HouseList([two_room_house()]), config, renderer=_FlatRenderer())
    spec = EpisodeSpec("t", "two-room", (2.0, 2.0), 0.0, "bed", 4.0)
    obs, info = env.reset(options={"episode": spec})
    out = [(obs["depth"].copy(), obs["gps"].copy(), obs["compass"].copy(), info["pose"])]
    for a in actions:
        obs, _, _, _, info = env.step(a)
        out.append((obs["depth"].copy(), obs["gps"].copy(), obs["compass"].copy(), info["pose"], info["collided"]))
    return out


ACTIONS = [Action.MOVE_FORWARD] * 3 + [Action.TURN_LEFT] * 2 + [Action.MOVE_FORWARD] * 8


def test_noise_off_changes_nothing_and_noise_on_is_reproducible() -> None:
    base = replace(SimConfig(), width=40, height=30)
    plain = _run(base, ACTIONS)
    off = _run(from_mapping(SimConfig, {"width": 40, "height": 30, "noise": {"preset": "off", "seed": 9}}, "sim"), ACTIONS)
    for a, b in zip(plain, off):
        for x, y in zip(a, b):
            assert np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y
    noisy_cfg = replace(base, noise=NoiseConfig.preset_named("robot-drift"))
    n1, n2 = _run(noisy_cfg, ACTIONS), _run(noisy_cfg, ACTIONS)
    assert all(np.array_equal(a[0], b[0]) and a[3] == b[3] for a, b in zip(n1, n2))
    assert n1[-1][3] != plain[-1][3]  # the truth moved differently
    end = n1[-1][3]
    truth_gps = np.array([end.x - 2.0, -(end.y - 2.0)])  # start (2, 2) facing +x: gps = [forward, right]
    # robot-drift: the GPS integrates the commands (0.25 m forward), not the noisy truth
    assert not np.allclose(n1[-1][1], truth_gps, atol=1e-3)


def test_the_ros2_simulator_gets_the_same_noise() -> None:
    from semnav.sim.continuous import ContinuousSim

    cfg = replace(SimConfig(), width=40, height=30, noise=NoiseConfig.preset_named("robot-drift"))
    sim = ContinuousSim(HouseList([two_room_house()]), cfg, renderer=_FlatRenderer())
    sim.reset(EpisodeSpec("t", "two-room", (2.0, 2.0), 0.0, "bed", 4.0))
    for a in (Action.MOVE_FORWARD, Action.TURN_LEFT, Action.MOVE_FORWARD):
        sim.apply_discrete(a)
    assert sim.odometry_pose != sim.pose  # /odom drifts from the truth
    frame = sim.sense()
    assert (frame.depth_m[:, :5] == 0).all()  # nothing hit: no return (REP 118 0), not "far"
    assert 0 < float(np.std(frame.depth_m[:, 10:])) < 0.2  # axial noise on the 3 m wall
    plain = ContinuousSim(HouseList([two_room_house()]), replace(cfg, noise=NoiseConfig()), renderer=_FlatRenderer())
    plain.reset(EpisodeSpec("t", "two-room", (2.0, 2.0), 0.0, "bed", 4.0))
    plain.apply_discrete(Action.MOVE_FORWARD)
    assert plain.odometry_pose == plain.pose == Pose2D(2.25, 2.0, 0.0)
