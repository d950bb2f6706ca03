"""The RL policy network, its weights-only files and masked greedy decisions.

:class:`NavFeaturesExtractor` is the Stable-Baselines3 features extractor of the
observations :class:`~agents.rl.observations.RobotView` makes: a CNN over the map crop,
a CNN over the shrunk panorama and an MLP over the vector, concatenated. PPO and
``MaskablePPO`` use it through ``MultiInputPolicy``.

A trained policy is shipped as one weights-only file (``torch.load(weights_only=True)``;
no pickled code) holding the observation config, the network settings, metadata and a
SHA-256 of the weights: :func:`save_policy` / :func:`load_policy`.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from agents.rl.observations import ObservationConfig, RobotView
from agents.weights_file import (
    CheckpointError,
    read_weights_file,
    world_header,
    write_weights_file,
)

__all__ = [
    "NavFeaturesExtractor",
    "PolicyFile",
    "PolicySettings",
    "build_policy",
    "load_policy",
    "masked_greedy",
    "save_policy",
]

FORMAT = "mrlsp-rl-policy"
VERSION = 1


def _conv_stack(in_channels: int, widths: tuple[int, ...], first_kernel: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    channels = in_channels
    for i, width in enumerate(widths):
        kernel = first_kernel if i == 0 else 3
        layers += [nn.Conv2d(channels, width, kernel, stride=2, padding=kernel // 2), nn.ReLU()]
        channels = width
    layers.append(nn.Flatten())
    return nn.Sequential(*layers)


def _head(in_features: int, out_features: int) -> nn.Sequential:
    """Linear, layer norm, ReLU: each branch enters the mix at the same scale.

    Without the norm the map branch (a crop mostly of walls, so mostly ones) gave
    features 20-40x larger than the vector branch, and PPO learned to ignore the goal.
    """
    return nn.Sequential(
        nn.Linear(in_features, out_features), nn.LayerNorm(out_features), nn.ReLU()
    )


class NavFeaturesExtractor(BaseFeaturesExtractor):
    """Map-crop CNN + panorama CNN + vector MLP, concatenated and mixed.

    Args:
        observation_space: A ``Dict`` space with ``map``, ``vector`` and optionally
            ``panorama`` (see :class:`~agents.rl.observations.RobotView`).
        features_dim: Size of the mixed features; the output also carries the raw
            vector (``features_dim + vector size`` in all).
        map_widths: Channels of the stride-2 convolutions over the map crop.
        panorama_widths: Channels of the stride-2 convolutions over the panorama.
    """

    def __init__(
        self,
        observation_space: gymnasium.spaces.Dict,
        features_dim: int = 256,
        map_widths: tuple[int, ...] = (16, 32, 32),
        panorama_widths: tuple[int, ...] = (8, 16, 16),
    ) -> None:
        """Build the branches; their flattened sizes come from a dummy forward pass."""
        super().__init__(observation_space, features_dim)
        spaces = observation_space.spaces
        self.has_map = "map" in spaces
        if self.has_map:
            self.map_net = _conv_stack(spaces["map"].shape[0], tuple(map_widths), 5)
        self.has_panorama = "panorama" in spaces
        with torch.no_grad():
            sizes = [64]
            if self.has_map:
                map_out = self.map_net(torch.zeros(1, *spaces["map"].shape)).shape[1]
                self.map_head = _head(map_out, 128)
                sizes.append(128)
            if self.has_panorama:
                self.panorama_net = _conv_stack(3, tuple(panorama_widths), 5)
                pano_out = self.panorama_net(torch.zeros(1, *spaces["panorama"].shape)).shape[1]
                self.panorama_head = _head(pano_out, 64)
                sizes.append(64)
        vector_size = spaces["vector"].shape[0]
        self.vector_net = _head(vector_size, 64)
        self.mix = nn.Sequential(nn.Linear(sum(sizes), features_dim), nn.ReLU())
        self._features_dim = features_dim + vector_size

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        """Features of a batch (images already scaled to [0, 1] by SB3's preprocessing)."""
        parts = [self.vector_net(observations["vector"])]
        if self.has_map:
            parts.append(self.map_head(self.map_net(observations["map"])))
        if self.has_panorama:
            parts.append(self.panorama_head(self.panorama_net(observations["panorama"])))
        # The raw vector skips the mix, so the heads can read the goal direction
        # linearly (without it PPO took far longer to condition on the goal).
        return torch.cat([self.mix(torch.cat(parts, dim=1)), observations["vector"]], dim=1)


@dataclass(frozen=True)
class PolicySettings:
    """Network settings of a policy (what :func:`build_policy` needs besides spaces).

    Attributes:
        features_dim: Output size of :class:`NavFeaturesExtractor`.
        net_arch: Hidden layers of the policy and value heads after the features.
        masked: Built for ``MaskablePPO`` (sb3-contrib) rather than PPO.
    """

    features_dim: int = 256
    net_arch: tuple[int, ...] = (128,)
    masked: bool = True

    def policy_kwargs(self) -> dict[str, Any]:
        """``policy_kwargs`` for PPO / ``MaskablePPO``."""
        return {
            "features_extractor_class": NavFeaturesExtractor,
            "features_extractor_kwargs": {"features_dim": self.features_dim},
            "net_arch": {"pi": list(self.net_arch), "vf": list(self.net_arch)},
        }

    def to_json(self) -> str:
        """JSON of the settings."""
        return json.dumps(
            {
                "features_dim": self.features_dim,
                "net_arch": list(self.net_arch),
                "masked": self.masked,
            },
            sort_keys=True,
        )

    @classmethod
    def from_json(cls, text: str) -> PolicySettings:
        """Read :meth:`to_json` output."""
        data = json.loads(text)
        return cls(
            int(data["features_dim"]), tuple(int(x) for x in data["net_arch"]), bool(data["masked"])
        )


def build_policy(
    observation_space: gymnasium.spaces.Dict, num_actions: int, settings: PolicySettings
) -> Any:
    """A fresh SB3 actor-critic policy (maskable or not) for these spaces, in eval mode."""
    action_space = gymnasium.spaces.Discrete(num_actions)
    if settings.masked:
        from sb3_contrib.common.maskable.policies import MaskableMultiInputActorCriticPolicy as cls
    else:
        from stable_baselines3.common.policies import MultiInputActorCriticPolicy as cls
    policy = cls(observation_space, action_space, lambda _: 0.0, **settings.policy_kwargs())
    policy.set_training_mode(False)
    return policy


@dataclass
class PolicyFile:
    """A loaded policy and what its file says about it.

    Attributes:
        policy: The SB3 policy (eval mode, CPU).
        observation: The observation config it was trained with.
        settings: Its network settings.
        num_actions: Its action count.
        world: The world kind it was trained on.
        metadata: Training metadata (command, budget, results).
        sha256: Digest of the weights.
        world_version: Generator version of the worlds it was trained on (files
            written before versions were recorded: 1).
    """

    policy: Any
    observation: ObservationConfig
    settings: PolicySettings
    num_actions: int
    world: str
    metadata: dict[str, Any]
    sha256: str
    world_version: int = 1


def save_policy(
    path: str | os.PathLike[str],
    policy: Any,
    observation: ObservationConfig,
    settings: PolicySettings,
    num_actions: int,
    world: str,
    metadata: dict[str, Any],
) -> Path:
    """Write ``policy``'s weights with its configs and ``metadata`` atomically."""
    header = {
        "format": FORMAT,
        "version": VERSION,
        **world_header(world),
        "num_actions": int(num_actions),
        "observation": observation.to_json(),
        "settings": settings.to_json(),
        "metadata": json.dumps(metadata, sort_keys=True),
    }
    return write_weights_file(path, header, _unaliased(policy.state_dict()))


#: Prefixes under which SB3 lists the shared features extractor a second and third time.
_ALIASES = ("pi_features_extractor.", "vf_features_extractor.")


def _unaliased(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """``state`` without the alias entries of the shared features extractor."""
    return {k: v for k, v in state.items() if not k.startswith(_ALIASES)}


def load_policy(
    path: str | os.PathLike[str], camera_shape: tuple[int, int] = (128, 512)
) -> PolicyFile:
    """Load a policy file safely (weights only, checksum checked).

    Args:
        path: The file.
        camera_shape: Panorama size of the envs it will see (for the observation space).

    Raises:
        FileNotFoundError: ``path`` does not exist.
        CheckpointError: unreadable, unsafe, altered, or not a policy of this format.
    """
    payload = read_weights_file(path, FORMAT, VERSION)
    try:
        observation = ObservationConfig.from_json(payload["observation"])
        settings = PolicySettings.from_json(payload["settings"])
        num_actions = int(payload["num_actions"])
        metadata = json.loads(payload["metadata"])
    except (KeyError, TypeError, ValueError) as err:
        raise CheckpointError(f"{path} has an unreadable policy header: {err}") from None
    view = RobotView(observation, 1.0, num_actions, camera_shape if observation.panorama else None)
    policy = build_policy(view.observation_space, num_actions, settings)
    expected = set(_unaliased(policy.state_dict()))
    state = _unaliased(payload["state_dict"])
    if set(state) != expected:
        missing, extra = sorted(expected - set(state)), sorted(set(state) - expected)
        raise CheckpointError(
            f"{path}: the weights do not fit the policy they name (missing {missing[:3]}, "
            f"unexpected {extra[:3]})"
        )
    try:
        policy.load_state_dict(state, strict=False)
    except RuntimeError as err:
        raise CheckpointError(
            f"{path}: the weights do not fit the policy they name: "
            + " ".join(str(err).splitlines()[:3])
        ) from None
    policy.set_training_mode(False)
    return PolicyFile(
        policy,
        observation,
        settings,
        num_actions,
        str(payload.get("world")),
        metadata,
        str(payload["sha256"]),
        int(payload.get("world_version", 1)),
    )


def masked_greedy(
    policy: Any, observations: dict[str, np.ndarray], masks: np.ndarray
) -> np.ndarray:
    """The most likely legal action of each row of a batch (ties: lowest index).

    Args:
        policy: An SB3 actor-critic policy.
        observations: Batched :class:`~agents.rl.observations.RobotView` observations.
        masks: ``bool[batch, num_actions]`` legal moves; a row with none allowed
            falls back to every action.
    """
    masks = np.asarray(masks, dtype=bool)
    with torch.no_grad():
        obs_tensor, _ = policy.obs_to_tensor(observations)
        features = policy.extract_features(obs_tensor)
        latent_pi = policy.mlp_extractor.forward_actor(features)
        logits = policy.action_net(latent_pi).cpu().numpy().astype(np.float64)
    masks = np.where(masks.any(axis=1, keepdims=True), masks, True)
    logits = np.where(masks, logits, -np.inf)
    return np.argmax(logits, axis=1)
