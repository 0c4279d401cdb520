"""VLFM's point-goal policy network: its state-dict layout, the torch module, its weights and its state.

The layout (:func:`expected_layout`, plain Python, no torch) is habitat-baselines'
``PointNavResNetPolicy`` under its parameter names, so VLFM's ``data/pointnav_weights.pth`` loads
as it is (:func:`read_state_dict`, :func:`check_state_dict`); the module (:func:`build_network`) is
defined on first use, as torch is an optional extra (``pip install "semnav[pointnav]"``).
:class:`PointNavPolicy` drives it one step at a time with its recurrent state. What it sees and
how the controller uses it: :mod:`semnav.navigation.pointnav`.
"""

from __future__ import annotations

import functools
import importlib
import logging
import math
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.errors import ConfigError, DependencyNotInstalled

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


def import_torch() -> ModuleType:
    """torch, or :class:`~semnav.errors.DependencyNotInstalled` naming the extra ``pointnav``."""
    try:
        return importlib.import_module("torch")
    except ImportError as e:
        raise DependencyNotInstalled("the pointnav controller", "pointnav", "torch") from e


@functools.cache
def _network_class() -> Any:
    """The policy's ``nn.Module`` class (defined on first use: torch is an optional extra)."""
    torch = import_torch()
    return _policy_class(torch, _net_class(torch, _backbone_class(torch)))


def _backbone_class(torch: Any) -> Any:
    """habitat-baselines' ResNet-18 on one depth channel (``conv1``, ``layer1`` .. ``layer4``)."""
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

    return _Backbone


def _net_class(torch: Any, backbone_cls: Any) -> Any:
    """habitat-baselines' ``PointNavResNetNet`` (``net``): embeddings, visual encoder, LSTM."""
    nn = torch.nn
    fn = torch.nn.functional
    Module: Any = torch.nn.Module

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
            self.backbone = backbone_cls()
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

    return _Net


def _policy_class(torch: Any, net_cls: Any) -> Any:
    """The whole policy: ``net``, the action head and PPO's value head, with the one-step ``forward``."""
    nn = torch.nn
    Module: Any = torch.nn.Module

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
            self.net = net_cls(channels, channels * h * w)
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
    torch = torch if torch is not None else import_torch()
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
        self.torch = import_torch()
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
        torch = import_torch()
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
