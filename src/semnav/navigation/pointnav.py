"""``pointnav``: VLFM's learned point-goal policy as a local controller (optional extra ``pointnav``).

VLFM moves its robot with a point-goal policy trained with DD-PPO in habitat: habitat-baselines'
``PointNavResNetPolicy`` (depth-only ResNet-18 with 32 base planes and GroupNorm, a 2-layer LSTM of
512 units, 4 discrete actions), which VLFM loads from its ``data/pointnav_weights.pth`` through
``WrappedPointNavResNetPolicy`` (``vlfm/policy/utils/pointnav_policy.py``). This module rebuilds that
network with the same parameter names (:func:`expected_layout`), so that file's state dict loads
as it is, and drives it one step at a time with its recurrent state.

What the policy sees each step (habitat's conventions, as VLFM feeds it):

* **depth**: one (``depth_height``, ``depth_width``) = (224, 224) image (VLFM's
  ``depth_image_shape``), values in [0, 1] over [``min_depth_m``, ``max_depth_m``] = [0.5, 5.0] m
  (habitat's depth sensor normalisation in VLFM's config; nearer than the minimum and invalid
  pixels are 0, farther than the maximum 1), resized from the camera's image with area
  interpolation;
* **goal**: ``(rho, phi)`` of a goal point in the robot frame: rho metres, phi radians
  counter-clockwise from the heading (positive to the left), i.e. habitat's
  ``pointgoal_with_gps_compass`` (habitat returns ``-atan2(right, forward)``) and VLFM's
  ``rho_theta``. The network embeds it as ``(rho, cos(-phi), sin(-phi))``;
* **previous action** and a mask (0 on the first step after a reset: a start token, and the
  LSTM state zeroed).

Its output is one of STOP / MOVE_FORWARD / TURN_LEFT / TURN_RIGHT (habitat's numbering, the same
as :class:`~semnav.datatypes.Action`), taken deterministically (argmax of the logits; the model in
eval mode).

The controller (:class:`PointNavController`) keeps an fmm :class:`~semnav.navigation.controller.PathFollower`
for everything but the choice of action: it takes the agent's distance fields, keeps the path,
reports REACHED / UNREACHABLE / STUCK exactly as the ``fmm`` controller does, and remembers
collisions. While MOVING, the policy is asked for the action toward a *local goal*: the point of
the field's descent path ``local_goal_m`` metres ahead along it (the path's end when the goal is
nearer). The follower's own action is used instead when

* the policy says STOP (STOP is the agent's decision: ``agent.stop_radius_m`` and its stop rule);
* the policy says MOVE_FORWARD into a move the map calls blocked, or one that already collided
  from here (``check_moves``, on by default);
* no depth image of this pose was handed over with :meth:`PointNavController.observe` (the agent
  must call it every step before deciding; a warning says when it does not).

The recurrent state is reset on a new goal (a new ``goal_key``), on :meth:`~PointNavController.reset`
and on :meth:`~PointNavController.start_episode`; the previous action it is fed is the action
actually returned (the follower's, when it stood in).

The policy was trained on HM3D with VLFM's embodiment (0.25 m steps, 30 degree turns, a 79 degree
depth camera at 0.88 m): another embodiment gets a warning, as its actions mean other moves.

``torch`` is imported only when a controller is built (``pip install "semnav[pointnav]"``);
without it building one raises :class:`~semnav.errors.DependencyNotInstalled`. Weights are read
with ``torch.load(..., weights_only=True)`` (tensors only, no code from the file).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Action, Embodiment, Pose2D, wrap_angle
from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.mapping.grid import GridFrame
from semnav.navigation.controller import ControllerConfig, NavStatus, PathFollower
from semnav.planning.fields import DistanceField

log = logging.getLogger(__name__)

HIDDEN_SIZE = 512
"""LSTM units and visual feature size of the policy (habitat-baselines ``hidden_size``)."""
NUM_LSTM_LAYERS = 2
"""LSTM layers (VLFM: ``num_recurrent_layers=2``, ``rnn_type="LSTM"``)."""
BASE_PLANES = 32
"""ResNet-18 base planes (``resnet_baseplanes``); GroupNorm groups are half of it."""
NUM_ACTIONS = 4
"""STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT."""
EMBED = 32
"""Width of the goal and previous-action embeddings."""
FLAT_FEATURES = 2048
"""Flattened size of the compressed visual feature map (habitat's ``after_compression_flat_size``)."""
TRAINED_STEP_M = 0.25
"""Forward step the policy was trained with, metres."""
TRAINED_TURN_RAD = math.radians(30.0)
"""Turn the policy was trained with, radians."""

OPTIONAL_KEYS = (
    "net.visual_encoder.running_mean_and_var._mean",
    "net.visual_encoder.running_mean_and_var._var",
    "net.visual_encoder.running_mean_and_var._count",
    "critic.fc.weight",
    "critic.fc.bias",
)
"""Keys a weights file may lack: the input normalisation (habitat-baselines builds it only with
``normalize_visual_inputs``; absent, the depth is used as it is, as VLFM's own non-habitat loader
does) and the PPO value head (never used to act)."""

_KEY_ALIASES = {"net.prev_action_embedding_discrete.weight": "net.prev_action_embedding.weight"}
"""Other spellings of a key (VLFM's non-habitat copy of the network names the discrete one so)."""


# --------------------------------------------------------------------------------------------
# The layout (plain Python: no torch needed).
# --------------------------------------------------------------------------------------------


def final_spatial(depth_height: int, depth_width: int) -> tuple[int, int]:
    """Size (rows, cols) of the ResNet-18 output for a depth image of that size in pixels.

    The image is average-pooled by 2, then halved (rounding up) five times: the stem convolution,
    the max pool and the first block of layers 2, 3 and 4.

    >>> final_spatial(224, 224)
    (4, 4)
    """
    out = []
    for side in (int(depth_height), int(depth_width)):
        s = side // 2
        for _ in range(5):
            s = (s + 1) // 2
        out.append(s)
    return out[0], out[1]


def compression_channels(depth_height: int, depth_width: int) -> int:
    """Channels of the compression layer: habitat-baselines' ``round(2048 / (h * w))`` for the
    rounded-up final size (h, w) = ``ceil(side / 2 / 32)``."""
    h = math.ceil((int(depth_height) // 2) / 32)
    w = math.ceil((int(depth_width) // 2) / 32)
    return int(round(FLAT_FEATURES / (h * w)))


def expected_layout(depth_height: int = 224, depth_width: int = 224) -> dict[str, tuple[int, ...]]:
    """Every key of the policy's state dict and its shape, in module order.

    The names are habitat-baselines' ``PointNavResNetPolicy`` (``net.*``, ``action_distribution.linear``,
    ``critic.fc``) for a depth-only observation space with ``pointgoal_with_gps_compass``, 4 discrete
    actions, a 2-layer LSTM and ResNet-18; :data:`OPTIONAL_KEYS` may be missing from a file.

    Args:
        depth_height: policy input rows, pixels.
        depth_width: policy input columns, pixels.
    """
    c = compression_channels(depth_height, depth_width)
    g = BASE_PLANES
    out: dict[str, tuple[int, ...]] = {
        "net.prev_action_embedding.weight": (NUM_ACTIONS + 1, EMBED),
        "net.tgt_embeding.weight": (EMBED, 3),
        "net.tgt_embeding.bias": (EMBED,),
        "net.visual_encoder.running_mean_and_var._mean": (1, 1, 1, 1),
        "net.visual_encoder.running_mean_and_var._var": (1, 1, 1, 1),
        "net.visual_encoder.running_mean_and_var._count": (),
        "net.visual_encoder.backbone.conv1.0.weight": (g, 1, 7, 7),
        "net.visual_encoder.backbone.conv1.1.weight": (g,),
        "net.visual_encoder.backbone.conv1.1.bias": (g,),
    }
    inplanes = g
    for layer, planes in enumerate((g, 2 * g, 4 * g, 8 * g), start=1):
        for block in range(2):
            p = f"net.visual_encoder.backbone.layer{layer}.{block}"
            cin = inplanes if block == 0 else planes
            out[f"{p}.convs.0.weight"] = (planes, cin, 3, 3)
            out[f"{p}.convs.1.weight"] = (planes,)
            out[f"{p}.convs.1.bias"] = (planes,)
            out[f"{p}.convs.3.weight"] = (planes, planes, 3, 3)
            out[f"{p}.convs.4.weight"] = (planes,)
            out[f"{p}.convs.4.bias"] = (planes,)
            if block == 0 and (layer > 1 or inplanes != planes):
                out[f"{p}.downsample.0.weight"] = (planes, cin, 1, 1)
                out[f"{p}.downsample.1.weight"] = (planes,)
                out[f"{p}.downsample.1.bias"] = (planes,)
        inplanes = planes
    h, w = final_spatial(depth_height, depth_width)
    out["net.visual_encoder.compression.0.weight"] = (c, 8 * g, 3, 3)
    out["net.visual_encoder.compression.1.weight"] = (c,)
    out["net.visual_encoder.compression.1.bias"] = (c,)
    out["net.visual_fc.1.weight"] = (HIDDEN_SIZE, c * h * w)
    out["net.visual_fc.1.bias"] = (HIDDEN_SIZE,)
    rnn_in = HIDDEN_SIZE + 2 * EMBED
    for layer in range(NUM_LSTM_LAYERS):
        n_in = rnn_in if layer == 0 else HIDDEN_SIZE
        out[f"net.state_encoder.rnn.weight_ih_l{layer}"] = (4 * HIDDEN_SIZE, n_in)
        out[f"net.state_encoder.rnn.weight_hh_l{layer}"] = (4 * HIDDEN_SIZE, HIDDEN_SIZE)
        out[f"net.state_encoder.rnn.bias_ih_l{layer}"] = (4 * HIDDEN_SIZE,)
        out[f"net.state_encoder.rnn.bias_hh_l{layer}"] = (4 * HIDDEN_SIZE,)
    out["action_distribution.linear.weight"] = (NUM_ACTIONS, HIDDEN_SIZE)
    out["action_distribution.linear.bias"] = (NUM_ACTIONS,)
    out["critic.fc.weight"] = (1, HIDDEN_SIZE)
    out["critic.fc.bias"] = (1,)
    return out


def goal_polar(pose: Pose2D, goal_xy: NDArray[np.float64] | tuple[float, float]) -> tuple[float, float]:
    """``(rho, phi)`` of an episode-frame point in the robot frame (habitat's ``pointgoal_with_gps_compass``).

    Returns:
        rho in metres; phi in radians in [-pi, pi), counter-clockwise from the heading (left positive).

    >>> [round(v, 4) for v in goal_polar(Pose2D(1.0, 1.0, math.pi / 2), (0.0, 1.0))]
    [1.0, 1.5708]
    """
    dx, dy = float(goal_xy[0]) - pose.x, float(goal_xy[1]) - pose.y
    return math.hypot(dx, dy), wrap_angle(math.atan2(dy, dx) - pose.yaw)


def normalize_depth(depth_m: NDArray[np.floating[Any]], min_depth_m: float, max_depth_m: float,
                    shape: tuple[int, int]) -> NDArray[np.float32]:
    """Metric depth -> the policy's input: (rows, cols) float32 in [0, 1], area-resized.

    Args:
        depth_m: (H, W) z-depth in metres; 0 (or any value <= 0, or NaN) is invalid.
        min_depth_m: depth mapped to 0, metres (nearer and invalid pixels are 0).
        max_depth_m: depth mapped to 1, metres (farther pixels are 1).
        shape: (rows, cols) of the output, pixels.
    """
    d = np.asarray(depth_m, dtype=np.float32)
    if d.ndim == 3 and d.shape[2] == 1:
        d = d[..., 0]
    if d.ndim != 2:
        raise ValueError(f"depth must be (H, W) metres, got shape {d.shape}")
    valid = np.isfinite(d) & (d > 0.0)
    x = np.where(valid, (d - min_depth_m) / (max_depth_m - min_depth_m), 0.0)
    x = np.clip(np.nan_to_num(x, nan=0.0), 0.0, 1.0).astype(np.float32)
    rows, cols = int(shape[0]), int(shape[1])
    if x.shape != (rows, cols):
        x = cv2.resize(x, (cols, rows), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(x, dtype=np.float32)


# --------------------------------------------------------------------------------------------
# Config.
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PointNavConfig:
    """Settings of the ``pointnav`` controller (``agent.controller.*``).

    Attributes:
        weights: path of a local policy file, e.g. VLFM's ``data/pointnav_weights.pth``
            (a state dict with :func:`expected_layout`'s keys; also accepted: a checkpoint dict with
            its ``state_dict``, keys prefixed ``actor_critic.``). Required.
        device: torch device string ("cpu", "cuda", "cuda:1", ...).
        depth_height: policy input rows, pixels (VLFM's ``depth_image_shape``: 224). VLFM's weights
            need a 4 x 4 final feature map: 194 to 257 pixels a side.
        depth_width: policy input columns, pixels (224).
        min_depth_m: depth mapped to 0 in the policy's input, metres (VLFM's habitat sensor: 0.5).
        max_depth_m: depth mapped to 1, metres (5.0).
        local_goal_m: the policy is steered to the point this many metres ahead along the field's
            descent path (the path's end when the goal is nearer), metres.
        check_moves: replace a MOVE_FORWARD the map calls blocked (or that collided from here
            before) by the fmm follower's action.
        follower: the fmm follower that keeps the field, the path and the REACHED / UNREACHABLE /
            STUCK bookkeeping (``agent.controller.follower.replan_every``, ...); its path is kept
            at least ``local_goal_m`` long.
    """

    weights: str | None = None
    device: str = "cpu"
    depth_height: int = 224
    depth_width: int = 224
    min_depth_m: float = 0.5
    max_depth_m: float = 5.0
    local_goal_m: float = 1.5
    check_moves: bool = True
    follower: ControllerConfig = field(default_factory=ControllerConfig)

    def __post_init__(self) -> None:
        if not self.weights:
            raise ConfigError("weights is required: the path of a local point-goal policy file "
                              "(VLFM ships data/pointnav_weights.pth)")
        p = Path(str(self.weights)).expanduser()
        if not p.is_file():
            raise ConfigError(f"weights: {self.weights!r} is not an existing file (a local policy file, e.g. "
                              "VLFM's data/pointnav_weights.pth)")
        if not self.device:
            raise ConfigError("device must be a non-empty torch device string, e.g. 'cpu'")
        for name in ("depth_height", "depth_width"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise ConfigError(f"{name} must be a positive whole number of pixels, got {v}")
        if final_spatial(self.depth_height, self.depth_width) != (4, 4):
            raise ConfigError(f"depth_height and depth_width must be 194 to 257 pixels (the weights' 4 x 4 final "
                              f"feature map), got {self.depth_height}x{self.depth_width}")
        if not 0.0 <= self.min_depth_m < self.max_depth_m:
            raise ConfigError(f"min_depth_m and max_depth_m need 0 <= min < max metres, got "
                              f"{self.min_depth_m}, {self.max_depth_m}")
        if not self.local_goal_m > 0.0:
            raise ConfigError(f"local_goal_m must be > 0 metres, got {self.local_goal_m}")


# --------------------------------------------------------------------------------------------
# The network (torch, imported lazily).
# --------------------------------------------------------------------------------------------


def _import_torch() -> ModuleType:
    try:
        return importlib.import_module("torch")
    except ImportError as e:
        raise DependencyNotInstalled("the pointnav controller", "pointnav", "torch") from e


@functools.cache
def _network_class() -> Any:
    """The policy's ``nn.Module`` class (defined on first use: torch is an optional extra)."""
    torch = _import_torch()
    nn = torch.nn
    fn = torch.nn.functional
    Module: Any = torch.nn.Module  # typed Any: torch is an optional, untyped import here
    groups = BASE_PLANES // 2

    class _Block(Module):
        """Residual block: two 3x3 convolutions with GroupNorm (``convs``), 1x1 ``downsample`` skip."""

        def __init__(self, cin: int, planes: int, stride: int) -> None:
            super().__init__()
            self.convs = nn.Sequential(
                nn.Conv2d(cin, planes, 3, stride=stride, padding=1, bias=False), nn.GroupNorm(groups, planes),
                nn.ReLU(True),
                nn.Conv2d(planes, planes, 3, padding=1, bias=False), nn.GroupNorm(groups, planes),
            )
            self.downsample = None
            if stride != 1 or cin != planes:
                self.downsample = nn.Sequential(nn.Conv2d(cin, planes, 1, stride=stride, bias=False),
                                                nn.GroupNorm(groups, planes))

        def forward(self, x: Any) -> Any:
            skip = x if self.downsample is None else self.downsample(x)
            return fn.relu(self.convs(x) + skip)

    class _Backbone(Module):
        """ResNet-18 on one depth channel: stem ``conv1`` + max pool, ``layer1`` .. ``layer4``."""

        def __init__(self) -> None:
            super().__init__()
            g = BASE_PLANES
            self.conv1 = nn.Sequential(nn.Conv2d(1, g, 7, stride=2, padding=3, bias=False), nn.GroupNorm(groups, g),
                                       nn.ReLU(True))
            self.maxpool = nn.MaxPool2d(3, stride=2, padding=1)
            cin = g
            for i, planes in enumerate((g, 2 * g, 4 * g, 8 * g), start=1):
                stride = 1 if i == 1 else 2
                setattr(self, f"layer{i}", nn.Sequential(_Block(cin, planes, stride), _Block(planes, planes, 1)))
                cin = planes

        def forward(self, x: Any) -> Any:
            x = self.maxpool(self.conv1(x))
            return self.layer4(self.layer3(self.layer2(self.layer1(x))))

    class _Normalize(Module):
        """Fixed input normalisation (habitat's running mean and variance, frozen): identity until loaded."""

        def __init__(self) -> None:
            super().__init__()
            self.register_buffer("_mean", torch.zeros(1, 1, 1, 1))
            self.register_buffer("_var", torch.ones(1, 1, 1, 1))
            self.register_buffer("_count", torch.zeros(()))

        def forward(self, x: Any) -> Any:
            return (x - self._mean) * torch.rsqrt(torch.clamp(self._var, min=1e-2))

    class _Encoder(Module):
        def __init__(self, channels: int) -> None:
            super().__init__()
            self.running_mean_and_var = _Normalize()
            self.backbone = _Backbone()
            self.compression = nn.Sequential(nn.Conv2d(8 * BASE_PLANES, channels, 3, padding=1, bias=False),
                                             nn.GroupNorm(1, channels), nn.ReLU(True))

        def forward(self, depth: Any) -> Any:
            x = fn.avg_pool2d(depth, 2)
            return self.compression(self.backbone(self.running_mean_and_var(x)))

    class _StateEncoder(Module):
        def __init__(self) -> None:
            super().__init__()
            self.rnn = nn.LSTM(HIDDEN_SIZE + 2 * EMBED, HIDDEN_SIZE, num_layers=NUM_LSTM_LAYERS)

    class _Net(Module):
        def __init__(self, channels: int, flat: int) -> None:
            super().__init__()
            self.prev_action_embedding = nn.Embedding(NUM_ACTIONS + 1, EMBED)
            self.tgt_embeding = nn.Linear(3, EMBED)  # (sic): habitat-baselines' spelling
            self.visual_encoder = _Encoder(channels)
            self.visual_fc = nn.Sequential(nn.Flatten(), nn.Linear(flat, HIDDEN_SIZE), nn.ReLU(True))
            self.state_encoder = _StateEncoder()

    class _ActionHead(Module):
        """Logits of the categorical action distribution (``linear``)."""

        def __init__(self) -> None:
            super().__init__()
            self.linear = nn.Linear(HIDDEN_SIZE, NUM_ACTIONS)

    class _ValueHead(Module):
        """PPO's value head (``fc``): loaded with the file, never used to act."""

        def __init__(self) -> None:
            super().__init__()
            self.fc = nn.Linear(HIDDEN_SIZE, 1)

    class PointNavNetwork(Module):
        """habitat-baselines' ``PointNavResNetPolicy`` (depth, 4 actions) under its parameter names.

        :meth:`forward` takes one step of a batch of N: depth (N, 1, rows, cols) in [0, 1], goal
        (N, 2) (rho metres, phi radians left-positive), previous action (N,) long, mask (N,) bool
        (False: first step), LSTM state ``(h, c)`` each (layers, N, 512); it returns the action
        logits (N, 4) and the new state.
        """

        def __init__(self, depth_height: int = 224, depth_width: int = 224) -> None:
            super().__init__()
            channels = compression_channels(depth_height, depth_width)
            h, w = final_spatial(depth_height, depth_width)
            self.net = _Net(channels, channels * h * w)
            self.action_distribution = _ActionHead()
            self.critic = _ValueHead()

        def forward(self, depth: Any, goal: Any, prev_action: Any, mask: Any, state: tuple[Any, Any]) -> Any:
            net = self.net
            visual = net.visual_fc(net.visual_encoder(depth))
            rho, phi = goal[:, 0], goal[:, 1]
            target = net.tgt_embeding(torch.stack([rho, torch.cos(-phi), torch.sin(-phi)], dim=-1))
            token = torch.where(mask, prev_action + 1, torch.zeros_like(prev_action))  # 0: start token
            prev = net.prev_action_embedding(token)
            keep = mask.view(1, -1, 1).to(visual.dtype)
            h, c = (s * keep for s in state)  # a new episode starts from a zero state
            out, (h, c) = net.state_encoder.rnn(torch.cat([visual, target, prev], dim=1).unsqueeze(0), (h, c))
            return self.action_distribution.linear(out.squeeze(0)), (h, c)

    return PointNavNetwork


def build_network(depth_height: int = 224, depth_width: int = 224) -> Any:
    """A randomly initialised policy network (torch ``nn.Module``) in eval mode.

    Raises:
        DependencyNotInstalled: torch is not installed.
    """
    return _network_class()(depth_height, depth_width).eval()


def read_state_dict(path: str | Path, torch: ModuleType | None = None) -> dict[str, Any]:
    """The tensors of a policy file, keys as :func:`expected_layout` spells them.

    Accepts a plain state dict (VLFM's ``pointnav_weights.pth``), or a checkpoint dict holding one
    under ``state_dict``; a leading ``actor_critic.`` (habitat-baselines' trainer) is dropped and
    :data:`_KEY_ALIASES` renamed.

    Raises:
        ConfigError: the file cannot be read as tensors (one line naming the file).
    """
    torch = torch if torch is not None else _import_torch()
    try:
        data = torch.load(str(path), map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad weights file
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ConfigError(f"weights={str(path)!r}: not a readable torch state dict ({first}); a checkpoint "
                          "with pickled objects must be saved again as a plain state dict") from e
    if isinstance(data, Mapping) and isinstance(data.get("state_dict"), Mapping):
        data = data["state_dict"]
    if not isinstance(data, Mapping):
        raise ConfigError(f"weights={str(path)!r}: expected a state dict (a mapping of names to tensors), "
                          f"got {type(data).__name__}")
    out: dict[str, Any] = {}
    for key, value in data.items():
        k = str(key)
        if k.startswith("actor_critic."):
            k = k[len("actor_critic."):]
        out[_KEY_ALIASES.get(k, k)] = value
    return out


def check_state_dict(state: Mapping[str, Any], layout: Mapping[str, tuple[int, ...]], where: str) -> list[str]:
    """Check keys and shapes of ``state`` against ``layout``.

    Args:
        state: name -> tensor (anything with ``.shape``).
        layout: name -> expected shape (:func:`expected_layout`).
        where: the file, for messages.

    Returns:
        The keys of ``state`` the layout does not have (ignored when loading).

    Raises:
        ConfigError: one line naming the first missing key (optional keys aside) or the first key
            whose shape differs.
    """
    if any(k.startswith("action_distribution.mu_maybe_std") for k in state):
        raise ConfigError(f"weights={where!r}: a continuous-action policy (action_distribution.mu_maybe_std), "
                          "not the 4-action point-goal policy")
    missing = [k for k in layout if k not in state and k not in OPTIONAL_KEYS]
    if missing:
        more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
        raise ConfigError(f"weights={where!r}: missing key {missing[0]!r}{more} (expected the PointNavResNetPolicy "
                          "layout of VLFM's pointnav_weights.pth)")
    for k, want in layout.items():
        if k in state:
            got = tuple(int(n) for n in getattr(state[k], "shape", ()))
            if got != tuple(want):
                raise ConfigError(f"weights={where!r}: key {k!r} has shape {got}, expected {tuple(want)}")
    return sorted(k for k in state if k not in layout)


class PointNavPolicy:
    """The point-goal policy with its recurrent state, one robot at a time (numpy in, action out).

    Args:
        network: a :func:`build_network` module (moved to ``device``, eval mode).
        device: torch device string.
    """

    def __init__(self, network: Any, device: str = "cpu") -> None:
        self.torch = _import_torch()
        self.device = self.torch.device(device)
        self.network = network.to(self.device).eval()
        self.reset()

    @classmethod
    def from_file(cls, path: str | Path, device: str = "cpu", depth_height: int = 224,
                  depth_width: int = 224) -> PointNavPolicy:
        """Load a policy file (see :func:`read_state_dict`), checking every key and shape first.

        Raises:
            DependencyNotInstalled: torch is not installed.
            ConfigError: unreadable file, missing key or wrong shape (one line naming it).
        """
        torch = _import_torch()
        state = read_state_dict(path, torch)
        layout = expected_layout(depth_height, depth_width)
        extra = check_state_dict(state, layout, str(path))
        if extra:
            log.info("pointnav weights %s: %d keys not used: %s", path, len(extra), ", ".join(extra[:8]))
        network = build_network(depth_height, depth_width)
        own = network.state_dict()
        known = {k: v for k, v in state.items() if k in own}
        network.load_state_dict({**own, **known}, strict=True)
        return cls(network, device)

    def reset(self) -> None:
        """Zero the recurrent state; the next step is a first step (start token)."""
        torch = self.torch
        shape = (NUM_LSTM_LAYERS, 1, HIDDEN_SIZE)
        self._state = (torch.zeros(shape, device=self.device), torch.zeros(shape, device=self.device))
        self._prev = 0
        self._first = True

    def act(self, depth01: NDArray[np.float32], rho: float, phi: float) -> int:
        """One deterministic step (argmax of the logits).

        Args:
            depth01: (rows, cols) policy input in [0, 1] (:func:`normalize_depth`).
            rho: distance to the goal point, metres.
            phi: bearing of the goal point, radians, left positive.

        Returns:
            The action id (0 STOP, 1 MOVE_FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT).
        """
        torch = self.torch
        dev = self.device
        with torch.inference_mode():
            depth = torch.as_tensor(np.ascontiguousarray(depth01, dtype=np.float32), device=dev)[None, None]
            goal = torch.tensor([[rho, phi]], dtype=torch.float32, device=dev)
            prev = torch.tensor([self._prev], dtype=torch.long, device=dev)
            mask = torch.tensor([not self._first], dtype=torch.bool, device=dev)
            logits, self._state = self.network(depth, goal, prev, mask, self._state)
            action = int(torch.argmax(logits[0]).item())
        self._first = False
        self._prev = action
        return action

    def taken(self, action: int) -> None:
        """The action actually sent was ``action`` (fed back as the previous action next step)."""
        self._prev = int(action)


# --------------------------------------------------------------------------------------------
# The controller.
# --------------------------------------------------------------------------------------------


class PointNavController:
    """A local controller that asks VLFM's point-goal policy for each action (see module docstring).

    Same interface as :class:`~semnav.navigation.controller.PathFollower` (``wants_field``,
    ``set_field``, ``step``, ``reset``, ``start_episode``, ``invalidate``, ``note_collision``,
    ``path``, ``goal_key``, ``distance_to_goal``), plus :meth:`observe`, which the agent calls
    with each frame's depth before deciding.

    Args:
        config: settings (``weights`` is loaded here unless ``policy`` is given).
        embodiment: the robot.
        policy: a ready :class:`PointNavPolicy` to use instead of loading ``config.weights``.

    Raises:
        DependencyNotInstalled: torch is not installed.
        ConfigError: the weights file does not hold the expected layout.
    """

    config_cls = PointNavConfig

    def __init__(self, config: PointNavConfig, embodiment: Embodiment | None = None,
                 policy: PointNavPolicy | None = None) -> None:
        _import_torch()
        self.config = config
        self.embodiment = embodiment if embodiment is not None else Embodiment()
        fcfg = config.follower
        if fcfg.lookahead_m < config.local_goal_m:
            fcfg = dataclasses.replace(fcfg, lookahead_m=config.local_goal_m)
        self.follower = PathFollower(fcfg, self.embodiment)
        self.policy = policy if policy is not None else PointNavPolicy.from_file(
            str(config.weights), config.device, config.depth_height, config.depth_width)
        emb = self.embodiment
        if abs(emb.forward_step_m - TRAINED_STEP_M) > 1e-6 or abs(emb.turn_rad - TRAINED_TURN_RAD) > 1e-6:
            log.warning("the pointnav policy was trained with %.2f m steps and %.0f degree turns; this robot has "
                        "%.2f m and %.0f degrees", TRAINED_STEP_M, math.degrees(TRAINED_TURN_RAD),
                        emb.forward_step_m, emb.turn_deg)
        self._depth: NDArray[np.float32] | None = None
        self._depth_pose: Pose2D | None = None
        self._warned = False
        self.counts = {"policy": 0, "fallback_stop": 0, "fallback_blocked": 0, "fallback_no_depth": 0}
        """Steps this episode: actions from the policy, and the follower's in each fallback case."""

    @classmethod
    def from_config(cls, config: PointNavConfig, embodiment: Embodiment) -> PointNavController:
        """Build from its config and the robot (the registry's constructor; loads the weights)."""
        return cls(config, embodiment)

    # ----------------------------------------------------------- the follower's bookkeeping
    def start_episode(self) -> None:
        """Forget everything: the follower's failed moves, the policy's state, the last depth."""
        self.follower.start_episode()
        self.policy.reset()
        self._depth = None
        self._depth_pose = None
        self._warned = False
        self.counts = dict.fromkeys(self.counts, 0)

    def reset(self) -> None:
        """Forget the goal, the field and the policy's recurrent state (failed moves are kept)."""
        self.follower.reset()
        self.policy.reset()

    def note_collision(self, pose: Pose2D) -> None:
        """A forward move from ``pose`` did not move the robot (see ``PathFollower.note_collision``)."""
        self.follower.note_collision(pose)

    def invalidate(self) -> None:
        """Ask for a fresh field at the next step."""
        self.follower.invalidate()

    def wants_field(self, goal_key: object) -> bool:
        """Whether the agent should hand a fresh field for ``goal_key`` before :meth:`step`."""
        return self.follower.wants_field(goal_key)

    def set_field(self, field: DistanceField, goal_key: object) -> None:
        """Follow ``field`` toward ``goal_key``; a new goal resets the policy's recurrent state."""
        if goal_key != self.follower.goal_key:
            self.policy.reset()
        self.follower.set_field(field, goal_key)

    @property
    def path(self) -> NDArray[np.float64]:
        """(K, 2) episode-frame metres: the follower's path from the agent toward the goal."""
        return self.follower.path

    @property
    def goal_key(self) -> object:
        """The key of the goal being followed (None when none)."""
        return self.follower.goal_key

    def distance_to_goal(self, pose: Pose2D) -> float:
        """Geodesic metres to the goal on the current field (inf if unknown)."""
        return self.follower.distance_to_goal(pose)

    # ----------------------------------------------------------- the policy
    def observe(self, depth_m: NDArray[np.floating[Any]], pose: Pose2D) -> None:
        """This step's depth image, before :meth:`step`.

        Args:
            depth_m: (H, W) (or (H, W, 1)) z-depth in metres of the camera at ``pose``; 0 is invalid
                (what :meth:`~semnav.datatypes.CameraSpec.denormalize_depth` gives).
            pose: agent pose in the episode frame when the image was taken.
        """
        cfg = self.config
        self._depth = normalize_depth(depth_m, cfg.min_depth_m, cfg.max_depth_m, (cfg.depth_height, cfg.depth_width))
        self._depth_pose = pose

    def local_goal(self, pose: Pose2D) -> NDArray[np.float64] | None:
        """The point ``local_goal_m`` metres along the current path (its end if shorter); None without a path."""
        path = self.follower.path
        if len(path) == 0:
            return None
        pts = np.vstack([pose.xy[None, :], path])
        seg = np.hypot(*np.diff(pts, axis=0).T)
        along = np.cumsum(seg)
        k = int(np.searchsorted(along, self.config.local_goal_m))
        return np.asarray(path[min(k, len(path) - 1)], dtype=np.float64)

    def step(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> tuple[Action | None, NavStatus]:
        """One control step: the follower's status, the policy's action toward the local goal.

        Args:
            frame: the map frame ``navigable`` lives on.
            navigable: (rows, cols) bool cells the robot's centre may occupy.
            pose: agent pose, episode frame.

        Returns:
            (action, status): action None when REACHED, UNREACHABLE or STUCK (never STOP).
        """
        fallback, status = self.follower.step(frame, navigable, pose)
        if fallback is None:
            return None, status
        action = self._policy_action(frame, navigable, pose, fallback)
        self.policy.taken(int(action))
        return action, status

    def _policy_action(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D,
                       fallback: Action) -> Action:
        goal = self.local_goal(pose)
        if self._depth is None or self._depth_pose is None or not _same_pose(self._depth_pose, pose) or goal is None:
            if not self._warned and goal is not None:
                log.warning("pointnav controller: no depth image for this pose (the agent must call "
                            "controller.observe(depth_m, pose) every step); using the fmm follower's action")
                self._warned = True
            self.counts["fallback_no_depth"] += 1
            return fallback
        rho, phi = goal_polar(pose, goal)
        learned = Action(self.policy.act(self._depth, rho, phi))
        if learned == Action.STOP:
            self.counts["fallback_stop"] += 1
            return fallback
        if (learned == Action.MOVE_FORWARD and self.config.check_moves
                and not self.follower._move_free(frame, navigable, pose)):
            self.counts["fallback_blocked"] += 1
            return fallback
        self.counts["policy"] += 1
        return learned


def _same_pose(a: Pose2D, b: Pose2D) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) < 1e-6 and abs(wrap_angle(a.yaw - b.yaw)) < 1e-6
