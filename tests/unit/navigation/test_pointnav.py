"""The ``pointnav`` controller: VLFM's point-goal policy layout, loading, determinism, fallbacks.

Tests that need torch (the ``pointnav`` extra) skip without it, e.g. in CI: they are marked
``needs_torch``. The layout, config and missing-dependency tests run everywhere.
"""

from __future__ import annotations

import importlib.util
import logging
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from semnav.agents.semnav import SemNavConfig
from semnav.config import from_mapping
from semnav.datatypes import Action, Embodiment, Pose2D
from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.mapping.grid import GridFrame
from semnav.navigation.controller import NavStatus, PathFollower
from semnav.navigation.pointnav import PointNavConfig, PointNavController, goal_polar, normalize_depth
from semnav.navigation.pointnav_net import OPTIONAL_KEYS, expected_layout, final_spatial
from semnav.planning.fields import NavGrid, frontier_fields, goal_disk
from semnav.registry import CONTROLLERS, load_attr, lookup

HAVE_TORCH = importlib.util.find_spec("torch") is not None
needs_torch = pytest.mark.skipif(not HAVE_TORCH, reason="torch (extra 'pointnav') is not installed")

# The state dict of habitat-baselines' PointNavResNetPolicy as VLFM builds it (depth 224 x 224 x 1,
# pointgoal_with_gps_compass (2,), Discrete(4), hidden_size=512, LSTM with num_recurrent_layers=2,
# resnet18 with resnet_baseplanes=32), written out from the public sources:
#   bdaiinstitute/vlfm vlfm/policy/utils/pointnav_policy.py (load_pointnav_policy: the obs and action
#       spaces, 512 hidden units, 2 LSTM layers, resnet18, 32 base planes);
#   bdaiinstitute/vlfm vlfm/policy/utils/non_habitat_policy/{nh_pointnav_policy,resnet,rnn_state_encoder}.py
#       (the same network without habitat: tgt_embeding Linear(3, 32), visual_fc Linear(2048, 512),
#       LSTMStateEncoder(576, 512, 2), resnet18(1, 32, 16), compression Conv2d(256, 128));
#   facebookresearch/habitat-lab habitat-baselines/habitat_baselines/rl/ddppo/policy/resnet_policy.py
#       (PointNavResNetNet: prev_action_embedding Embedding(n + 1, 32), tgt_embeding (sic),
#       visual_encoder.{running_mean_and_var, backbone, compression}, visual_fc.1, state_encoder),
#       .../ddppo/policy/resnet.py (BasicBlock.convs 0/1/3/4, downsample 0/1, conv1 0/1),
#       .../ddppo/policy/running_mean_and_var.py (_mean, _var, _count),
#       .../rl/models/rnn_state_encoder.py (state_encoder.rnn = nn.LSTM),
#       .../rl/ppo/policy.py (NetPolicy: action_distribution = CategoricalNet -> .linear; critic = CriticHead -> .fc).
VLFM_LAYOUT: list[tuple[str, tuple[int, ...]]] = [
    ('net.prev_action_embedding.weight', (5, 32)),
    ('net.tgt_embeding.weight', (32, 3)),
    ('net.tgt_embeding.bias', (32,)),
    ('net.visual_encoder.running_mean_and_var._mean', (1, 1, 1, 1)),
    ('net.visual_encoder.running_mean_and_var._var', (1, 1, 1, 1)),
    ('net.visual_encoder.running_mean_and_var._count', ()),
    ('net.visual_encoder.backbone.conv1.0.weight', (32, 1, 7, 7)),
    ('net.visual_encoder.backbone.conv1.1.weight', (32,)),
    ('net.visual_encoder.backbone.conv1.1.bias', (32,)),
    ('net.visual_encoder.backbone.layer1.0.convs.0.weight', (32, 32, 3, 3)),
    ('net.visual_encoder.backbone.layer1.0.convs.1.weight', (32,)),
    ('net.visual_encoder.backbone.layer1.0.convs.1.bias', (32,)),
    ('net.visual_encoder.backbone.layer1.0.convs.3.weight', (32, 32, 3, 3)),
    ('net.visual_encoder.backbone.layer1.0.convs.4.weight', (32,)),
    ('net.visual_encoder.backbone.layer1.0.convs.4.bias', (32,)),
    ('net.visual_encoder.backbone.layer1.1.convs.0.weight', (32, 32, 3, 3)),
    ('net.visual_encoder.backbone.layer1.1.convs.1.weight', (32,)),
    ('net.visual_encoder.backbone.layer1.1.convs.1.bias', (32,)),
    ('net.visual_encoder.backbone.layer1.1.convs.3.weight', (32, 32, 3, 3)),
    ('net.visual_encoder.backbone.layer1.1.convs.4.weight', (32,)),
    ('net.visual_encoder.backbone.layer1.1.convs.4.bias', (32,)),
    ('net.visual_encoder.backbone.layer2.0.convs.0.weight', (64, 32, 3, 3)),
    ('net.visual_encoder.backbone.layer2.0.convs.1.weight', (64,)),
    ('net.visual_encoder.backbone.layer2.0.convs.1.bias', (64,)),
    ('net.visual_encoder.backbone.layer2.0.convs.3.weight', (64, 64, 3, 3)),
    ('net.visual_encoder.backbone.layer2.0.convs.4.weight', (64,)),
    ('net.visual_encoder.backbone.layer2.0.convs.4.bias', (64,)),
    ('net.visual_encoder.backbone.layer2.0.downsample.0.weight', (64, 32, 1, 1)),
    ('net.visual_encoder.backbone.layer2.0.downsample.1.weight', (64,)),
    ('net.visual_encoder.backbone.layer2.0.downsample.1.bias', (64,)),
    ('net.visual_encoder.backbone.layer2.1.convs.0.weight', (64, 64, 3, 3)),
    ('net.visual_encoder.backbone.layer2.1.convs.1.weight', (64,)),
    ('net.visual_encoder.backbone.layer2.1.convs.1.bias', (64,)),
    ('net.visual_encoder.backbone.layer2.1.convs.3.weight', (64, 64, 3, 3)),
    ('net.visual_encoder.backbone.layer2.1.convs.4.weight', (64,)),
    ('net.visual_encoder.backbone.layer2.1.convs.4.bias', (64,)),
    ('net.visual_encoder.backbone.layer3.0.convs.0.weight', (128, 64, 3, 3)),
    ('net.visual_encoder.backbone.layer3.0.convs.1.weight', (128,)),
    ('net.visual_encoder.backbone.layer3.0.convs.1.bias', (128,)),
    ('net.visual_encoder.backbone.layer3.0.convs.3.weight', (128, 128, 3, 3)),
    ('net.visual_encoder.backbone.layer3.0.convs.4.weight', (128,)),
    ('net.visual_encoder.backbone.layer3.0.convs.4.bias', (128,)),
    ('net.visual_encoder.backbone.layer3.0.downsample.0.weight', (128, 64, 1, 1)),
    ('net.visual_encoder.backbone.layer3.0.downsample.1.weight', (128,)),
    ('net.visual_encoder.backbone.layer3.0.downsample.1.bias', (128,)),
    ('net.visual_encoder.backbone.layer3.1.convs.0.weight', (128, 128, 3, 3)),
    ('net.visual_encoder.backbone.layer3.1.convs.1.weight', (128,)),
    ('net.visual_encoder.backbone.layer3.1.convs.1.bias', (128,)),
    ('net.visual_encoder.backbone.layer3.1.convs.3.weight', (128, 128, 3, 3)),
    ('net.visual_encoder.backbone.layer3.1.convs.4.weight', (128,)),
    ('net.visual_encoder.backbone.layer3.1.convs.4.bias', (128,)),
    ('net.visual_encoder.backbone.layer4.0.convs.0.weight', (256, 128, 3, 3)),
    ('net.visual_encoder.backbone.layer4.0.convs.1.weight', (256,)),
    ('net.visual_encoder.backbone.layer4.0.convs.1.bias', (256,)),
    ('net.visual_encoder.backbone.layer4.0.convs.3.weight', (256, 256, 3, 3)),
    ('net.visual_encoder.backbone.layer4.0.convs.4.weight', (256,)),
    ('net.visual_encoder.backbone.layer4.0.convs.4.bias', (256,)),
    ('net.visual_encoder.backbone.layer4.0.downsample.0.weight', (256, 128, 1, 1)),
    ('net.visual_encoder.backbone.layer4.0.downsample.1.weight', (256,)),
    ('net.visual_encoder.backbone.layer4.0.downsample.1.bias', (256,)),
    ('net.visual_encoder.backbone.layer4.1.convs.0.weight', (256, 256, 3, 3)),
    ('net.visual_encoder.backbone.layer4.1.convs.1.weight', (256,)),
    ('net.visual_encoder.backbone.layer4.1.convs.1.bias', (256,)),
    ('net.visual_encoder.backbone.layer4.1.convs.3.weight', (256, 256, 3, 3)),
    ('net.visual_encoder.backbone.layer4.1.convs.4.weight', (256,)),
    ('net.visual_encoder.backbone.layer4.1.convs.4.bias', (256,)),
    ('net.visual_encoder.compression.0.weight', (128, 256, 3, 3)),
    ('net.visual_encoder.compression.1.weight', (128,)),
    ('net.visual_encoder.compression.1.bias', (128,)),
    ('net.visual_fc.1.weight', (512, 2048)),
    ('net.visual_fc.1.bias', (512,)),
    ('net.state_encoder.rnn.weight_ih_l0', (2048, 576)),
    ('net.state_encoder.rnn.weight_hh_l0', (2048, 512)),
    ('net.state_encoder.rnn.bias_ih_l0', (2048,)),
    ('net.state_encoder.rnn.bias_hh_l0', (2048,)),
    ('net.state_encoder.rnn.weight_ih_l1', (2048, 512)),
    ('net.state_encoder.rnn.weight_hh_l1', (2048, 512)),
    ('net.state_encoder.rnn.bias_ih_l1', (2048,)),
    ('net.state_encoder.rnn.bias_hh_l1', (2048,)),
    ('action_distribution.linear.weight', (4, 512)),
    ('action_distribution.linear.bias', (4,)),
    ('critic.fc.weight', (1, 512)),
    ('critic.fc.bias', (1,)),
]


def _layout_without(*drop: str) -> dict[str, tuple[int, ...]]:
    return {k: v for k, v in VLFM_LAYOUT if k not in drop}


# ----------------------------------------------------------------------------- no torch needed


def test_layout_matches_vlfm_and_habitat_baselines() -> None:
    assert list(expected_layout().items()) == VLFM_LAYOUT
    assert set(OPTIONAL_KEYS) == {k for k, _ in VLFM_LAYOUT if "running_mean_and_var" in k or k.startswith("critic.")}
    assert final_spatial(224, 224) == (4, 4)
    assert final_spatial(212, 240) == (4, 4)  # VLFM's Spot depth size gives the same 2048 features


def test_registered_under_its_name() -> None:
    assert lookup("controller", "pointnav") is PointNavController
    assert load_attr(CONTROLLERS["pointnav"]).config_cls is PointNavConfig


def test_config_needs_an_existing_weights_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"^agent\.controller\.weights is required"):
        from_mapping(SemNavConfig, {"controller": {"name": "pointnav"}}, "agent")
    with pytest.raises(ConfigError, match=r"^agent\.controller\.weights: '.*nope\.pth' is not an existing file"):
        from_mapping(SemNavConfig, {"controller": {"name": "pointnav", "weights": str(tmp_path / "nope.pth")}}, "agent")
    f = tmp_path / "w.pth"
    f.write_bytes(b"\0")
    cfg = from_mapping(SemNavConfig, {"controller": {"name": "pointnav", "weights": str(f), "local_goal_m": 1.0,
                                                     "follower": {"replan_every": 3}}}, "agent")
    pc = cfg.controller.config
    assert isinstance(pc, PointNavConfig) and pc.depth_height == pc.depth_width == 224 and pc.device == "cpu"
    assert pc.min_depth_m == 0.5 and pc.max_depth_m == 5.0 and pc.follower.replan_every == 3
    with pytest.raises(ConfigError, match="depth_height and depth_width"):
        PointNavConfig(weights=str(f), depth_height=128)
    with pytest.raises(ConfigError, match="local_goal_m"):
        PointNavConfig(weights=str(f), local_goal_m=0.0)


def test_without_torch_building_raises_dependency_not_installed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "torch", None)  # `import torch` fails, installed or not
    f = tmp_path / "pointnav_weights.pth"
    f.write_bytes(b"\0")
    with pytest.raises(DependencyNotInstalled) as exc:
        PointNavController(PointNavConfig(weights=str(f)), Embodiment())
    assert 'pip install "semnav[pointnav]"' in str(exc.value) and "torch" in str(exc.value)
    assert exc.value.extra == "pointnav"
    from semnav.agents import make_agent

    with pytest.raises(DependencyNotInstalled, match="pointnav"):
        make_agent("semnav", Embodiment(), {"controller": {"name": "pointnav", "weights": str(f)}})


def test_goal_polar_is_left_positive_in_the_robot_frame() -> None:
    pose = Pose2D(1.0, 2.0, math.pi / 2)  # facing +y
    rho, phi = goal_polar(pose, (1.0, 4.0))
    assert rho == pytest.approx(2.0) and phi == pytest.approx(0.0)
    assert goal_polar(pose, (0.0, 2.0))[1] == pytest.approx(math.pi / 2)  # on its left
    assert goal_polar(pose, (2.0, 2.0))[1] == pytest.approx(-math.pi / 2)  # on its right


def test_normalize_depth_like_habitat() -> None:
    d = np.array([[0.0, 0.3, 0.5], [2.75, 5.0, 9.0]], dtype=np.float32)
    out = normalize_depth(d, 0.5, 5.0, (2, 3))
    np.testing.assert_allclose(out, [[0.0, 0.0, 0.0], [0.5, 1.0, 1.0]], atol=1e-6)
    big = normalize_depth(np.full((120, 160, 1), 2.75, dtype=np.float32), 0.5, 5.0, (224, 224))
    assert big.shape == (224, 224) and big.dtype == np.float32
    np.testing.assert_allclose(big, 0.5, atol=1e-6)


# ----------------------------------------------------------------------------- with torch


@pytest.fixture
def torch() -> Any:
    torch = pytest.importorskip("torch", reason="torch (extra 'pointnav') is not installed")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # a shared 2-core machine; and deterministic reductions
    yield torch
    torch.set_num_threads(threads)


def _random_weights(torch: Any, path: Path, seed: int = 0) -> Any:
    from semnav.navigation.pointnav_net import build_network

    torch.manual_seed(seed)
    net = build_network()
    with torch.no_grad():  # non-trivial input normalisation, so that loading it matters
        net.net.visual_encoder.running_mean_and_var._mean.fill_(0.3)
        net.net.visual_encoder.running_mean_and_var._var.fill_(0.04)
    torch.save(net.state_dict(), str(path))
    return net


def _inputs(n: int = 8) -> list[tuple[np.ndarray, float, float]]:
    rng = np.random.default_rng(1)
    out = []
    for i in range(n):
        depth = np.clip(rng.random((224, 224)) * (i + 1) / n, 0, 1).astype(np.float32)
        out.append((depth, float(rng.uniform(0.2, 4.0)), float(rng.uniform(-math.pi, math.pi))))
    return out


def _actions(policy: Any, inputs: list[tuple[np.ndarray, float, float]]) -> list[int]:
    policy.reset()
    return [policy.act(d, rho, phi) for d, rho, phi in inputs]


@needs_torch
def test_saved_weights_load_back_through_the_config_and_act_the_same(torch: Any, tmp_path: Path) -> None:
    from semnav.navigation.pointnav_net import PointNavPolicy

    f = tmp_path / "pointnav_weights.pth"
    net = _random_weights(torch, f)
    reference = PointNavPolicy(net)
    ctl = PointNavController.from_config(PointNavConfig(weights=str(f)), Embodiment())
    loaded = ctl.policy.network.state_dict()
    for k, v in net.state_dict().items():
        assert torch.equal(loaded[k], v), k
    inputs = _inputs()
    want = _actions(reference, inputs)
    assert _actions(ctl.policy, inputs) == want
    assert _actions(ctl.policy, inputs) == want  # deterministic: reset, same inputs, same actions
    assert not ctl.policy.network.training
    assert all(a in (0, 1, 2, 3) for a in want)
    # the recurrent state is carried: the last step alone, from a fresh state, sees another history
    ctl.policy.reset()
    logits_fresh = _logits(torch, ctl.policy, *inputs[-1])
    ctl.policy.reset()
    for d, rho, phi in inputs[:-1]:
        ctl.policy.act(d, rho, phi)
    assert not torch.allclose(logits_fresh, _logits(torch, ctl.policy, *inputs[-1]))


def _logits(torch: Any, policy: Any, depth: np.ndarray, rho: float, phi: float) -> Any:
    with torch.inference_mode():
        out, _ = policy.network(torch.as_tensor(depth)[None, None], torch.tensor([[rho, phi]]),
                                torch.tensor([policy._prev]), torch.tensor([not policy._first]), policy._state)
    return out


@needs_torch
@pytest.mark.parametrize(("edit", "message"), [
    ("drop", r"missing key 'net\.tgt_embeding\.weight'"),
    ("rename", r"missing key 'action_distribution\.linear\.weight'"),
    ("shape", r"key 'net\.visual_fc\.1\.weight' has shape \(512, 1024\), expected \(512, 2048\)"),
])
def test_a_bad_file_names_the_key_in_one_line(torch: Any, tmp_path: Path, edit: str, message: str) -> None:
    f = tmp_path / "pointnav_weights.pth"
    sd = _random_weights(torch, f).state_dict()
    if edit == "drop":
        del sd["net.tgt_embeding.weight"]
    elif edit == "rename":
        sd["action_distribution.fc.weight"] = sd.pop("action_distribution.linear.weight")
    else:
        sd["net.visual_fc.1.weight"] = torch.zeros(512, 1024)
    torch.save(sd, str(f))
    with pytest.raises(ConfigError, match=message) as exc:
        PointNavController(PointNavConfig(weights=str(f)), Embodiment())
    assert "\n" not in str(exc.value) and str(f) in str(exc.value)


@needs_torch
def test_other_spellings_of_the_file_load(torch: Any, tmp_path: Path) -> None:
    from semnav.navigation.pointnav_net import PointNavPolicy

    f = tmp_path / "a.pth"
    net = _random_weights(torch, f)
    sd = net.state_dict()
    want = _actions(PointNavPolicy(net), _inputs(4))
    # a habitat-baselines trainer checkpoint: {"state_dict": {"actor_critic." + key: ...}}, VLFM's
    # non-habitat name for the discrete action embedding
    ck = {"state_dict": {"actor_critic." + k: v for k, v in sd.items()}, "extra_state": {"step": 3}}
    ck["state_dict"]["actor_critic.net.prev_action_embedding_discrete.weight"] = \
        ck["state_dict"].pop("actor_critic.net.prev_action_embedding.weight")
    torch.save(ck, str(tmp_path / "b.pth"))
    assert _actions(PointNavPolicy.from_file(tmp_path / "b.pth"), _inputs(4)) == want
    # no input normalisation and no value head (habitat-baselines without normalize_visual_inputs)
    plain = {k: v for k, v in sd.items() if k not in OPTIONAL_KEYS}
    torch.save(plain, str(tmp_path / "c.pth"))
    p = PointNavPolicy.from_file(tmp_path / "c.pth")
    assert float(p.network.net.visual_encoder.running_mean_and_var._var) == 1.0  # identity
    (tmp_path / "d.pth").write_bytes(b"not a torch file")
    with pytest.raises(ConfigError, match="not a readable torch state dict"):
        PointNavPolicy.from_file(tmp_path / "d.pth")


# ----------------------------------------------------------------------------- the controller


def _corridor() -> tuple[GridFrame, np.ndarray]:
    """A 6 m x 1 m free corridor along x at y in [0, 1] (5 cm cells)."""
    f = GridFrame(res=0.05, row0=-20, col0=-20, rows=60, cols=160)
    free = np.zeros(f.shape, dtype=bool)
    c = f.cell_centers()
    free[(c[..., 0] > 0) & (c[..., 0] < 6) & (c[..., 1] > 0) & (c[..., 1] < 1)] = True
    return f, free


def _field(f: GridFrame, free: np.ndarray, pose: Pose2D, goal_xy: tuple[float, float]) -> Any:
    grid = NavGrid.build(f, free, 2, keep=f.disk_mask(goal_xy, 0.4), keep_xy=pose.xy)
    _, fields = frontier_fields(grid, pose.xy, [goal_disk(grid, goal_xy, 0.4)])
    return fields[0]


class _Scripted:
    """A stand-in policy that answers a fixed action and records what it was asked."""

    def __init__(self, action: int) -> None:
        self.action = action
        self.calls: list[tuple[float, float]] = []
        self.resets = 0
        self.taken_actions: list[int] = []

    def reset(self) -> None:
        self.resets += 1

    def act(self, depth01: np.ndarray, rho: float, phi: float) -> int:
        assert depth01.shape == (224, 224) and depth01.dtype == np.float32
        self.calls.append((rho, phi))
        return self.action

    def taken(self, action: int) -> None:
        self.taken_actions.append(action)


def _controller(tmp_path: Path, policy: Any, **kw: Any) -> PointNavController:
    f = tmp_path / "w.pth"
    f.write_bytes(b"\0")
    return PointNavController(PointNavConfig(weights=str(f), **kw), Embodiment(), policy=policy)


@needs_torch
def test_the_policy_steers_to_a_point_along_the_path(tmp_path: Path) -> None:
    f, free = _corridor()
    pose = Pose2D(0.5, 0.5, 0.0)  # facing down the corridor
    policy = _Scripted(int(Action.TURN_LEFT))
    ctl = _controller(tmp_path, policy, local_goal_m=1.5)
    ctl.set_field(_field(f, free, pose, (5.5, 0.5)), ("frontier", 1))
    ctl.observe(np.full((120, 160), 2.0, dtype=np.float32), pose)
    action, status = ctl.step(f, free, pose)
    assert (action, status) == (Action.TURN_LEFT, NavStatus.MOVING)
    (rho, phi), = policy.calls
    assert 1.4 < rho < 1.7 and abs(phi) < 0.1  # 1.5 m ahead along the straight corridor
    assert policy.taken_actions == [int(Action.TURN_LEFT)]
    assert len(ctl.path) > 0 and ctl.goal_key == ("frontier", 1)
    assert ctl.counts["policy"] == 1


@needs_torch
def test_the_follower_stands_in_for_stop_blocked_moves_and_missing_depth(tmp_path: Path,
                                                                        caplog: pytest.LogCaptureFixture) -> None:
    f, free = _corridor()
    pose = Pose2D(0.5, 0.8, math.pi / 2)  # facing the corridor's wall, a step from it
    fld = _field(f, free, pose, (5.5, 0.5))
    ref = PathFollower(embodiment=Embodiment())
    ref.set_field(fld, "g")
    want, _ = ref.step(f, free, pose)
    assert want == Action.TURN_RIGHT
    depth = np.full((120, 160), 0.3, dtype=np.float32)
    for answer, case in ((Action.STOP, "fallback_stop"), (Action.MOVE_FORWARD, "fallback_blocked")):
        policy = _Scripted(int(answer))
        ctl = _controller(tmp_path, policy)
        ctl.set_field(fld, "g")
        ctl.observe(depth, pose)
        assert ctl.step(f, free, pose) == (want, NavStatus.MOVING), answer
        assert ctl.counts[case] == 1 and policy.taken_actions == [int(want)]
    policy = _Scripted(int(Action.MOVE_FORWARD))
    ctl = _controller(tmp_path, policy)
    ctl.set_field(fld, "g")
    with caplog.at_level(logging.WARNING):
        assert ctl.step(f, free, pose) == (want, NavStatus.MOVING)  # never observed
        ctl.observe(depth, Pose2D(0.5, 0.8, 0.0))
        assert ctl.step(f, free, pose)[0] == want  # depth of another pose
    assert policy.calls == [] and ctl.counts["fallback_no_depth"] == 2
    assert caplog.text.count("controller.observe(depth_m, pose)") == 1


@needs_torch
def test_status_comes_from_the_field_and_a_new_goal_resets_the_policy(tmp_path: Path) -> None:
    f, free = _corridor()
    pose = Pose2D(5.5, 0.5, 0.0)
    policy = _Scripted(int(Action.MOVE_FORWARD))
    ctl = _controller(tmp_path, policy)
    resets = policy.resets
    ctl.set_field(_field(f, free, pose, (5.5, 0.5)), "a")
    assert policy.resets == resets + 1
    ctl.observe(np.ones((10, 10), dtype=np.float32), pose)
    assert ctl.step(f, free, pose) == (None, NavStatus.REACHED)
    assert policy.calls == []
    ctl.set_field(_field(f, free, pose, (5.5, 0.5)), "a")  # the same goal: the state is kept
    assert policy.resets == resets + 1
    assert not ctl.wants_field("a")
    ctl.invalidate()
    assert ctl.wants_field("a")
    ctl.note_collision(pose)
    ctl.start_episode()
    assert policy.resets == resets + 2 and ctl.goal_key is None


# ----------------------------------------------------------------------------- in an episode


class _Bearing:
    """A stand-in policy that steers by the goal vector alone: turn toward phi, else forward."""

    def reset(self) -> None:
        pass

    def act(self, depth01: np.ndarray, rho: float, phi: float) -> int:
        if abs(phi) > math.radians(20.0):
            return int(Action.TURN_LEFT if phi > 0 else Action.TURN_RIGHT)
        return int(Action.MOVE_FORWARD)

    def taken(self, action: int) -> None:
        pass


def _observing(agent: Any) -> Any:
    """The agent, calling ``controller.observe(depth_m, pose)`` before each step's decision (the call
    SemNavAgent.act makes, if it does not yet)."""
    act = agent.act

    def wrapped(obs: Any, privileged: Any = None) -> Any:
        agent.follower.observe(agent.camera.denormalize_depth(obs.depth[..., 0]), obs.pose)
        return act(obs, privileged)

    agent.act = wrapped
    return agent


def _sim_env(max_steps: int) -> Any:
    pytest.importorskip("moderngl")
    from dataclasses import replace

    from tests.houses import two_room_house

    from semnav.errors import RendererUnavailable
    from semnav.sim.env import ObjectNavEnv, SimConfig
    from semnav.sim.episodes import EpisodeSpec
    from semnav.sim.houses import HouseList

    sim = replace(SimConfig(), width=160, height=120, max_steps=max_steps)
    env = ObjectNavEnv(HouseList([two_room_house()]), sim)
    spec = EpisodeSpec("t", "two-room", (2.0, 0.8), math.pi, "bed", 0.0)
    try:
        env.reset(options={"episode": spec})
    except RendererUnavailable as err:
        env.close()
        pytest.skip(str(err))
    return env, sim, replace(spec, geodesic_distance=env.task_for(spec).goal("bed").distance_at(np.array((2.0, 0.8))))


@needs_torch
def test_an_episode_steered_by_the_goal_vector_alone_succeeds(torch: Any, tmp_path: Path) -> None:
    from semnav.agents import make_agent
    from semnav.eval.runner import run_episode

    env, sim, spec = _sim_env(300)
    try:
        f = tmp_path / "pointnav_weights.pth"
        _random_weights(torch, f)
        agent = make_agent("semnav", sim.embodiment, {"map": {"depth_stride": 2},
                                                       "controller": {"name": "pointnav", "weights": str(f)}})
        assert isinstance(agent.follower, PointNavController)
        agent.follower.policy = _Bearing()  # type: ignore[assignment]
        rec = run_episode(env, _observing(agent), spec, "semnav")
    finally:
        env.close()
    counts = agent.follower.counts
    assert rec.success, (rec, counts)
    assert counts["policy"] > 10 and counts["fallback_no_depth"] == 0


@needs_torch
def test_the_real_network_drives_an_episode(torch: Any, tmp_path: Path) -> None:
    from semnav.agents import make_agent
    from semnav.eval.runner import run_episode

    env, sim, spec = _sim_env(30)
    try:
        f = tmp_path / "pointnav_weights.pth"
        _random_weights(torch, f)
        agent = make_agent("semnav", sim.embodiment, {"map": {"depth_stride": 2},
                                                       "controller": {"name": "pointnav", "weights": str(f)}})
        rec = run_episode(env, _observing(agent), spec, "semnav")
    finally:
        env.close()
    counts = agent.follower.counts
    assert 1 <= rec.steps <= 30
    assert counts["policy"] + counts["fallback_stop"] + counts["fallback_blocked"] > 0  # the network was asked
    assert counts["fallback_no_depth"] == 0
