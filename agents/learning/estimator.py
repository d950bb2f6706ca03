"""Subgoal properties from a trained network: the planners' view of :mod:`agents.learning`.

:class:`SubgoalEstimator` wraps a loaded :class:`~agents.learning.model.SubgoalNet`: it
takes the uint8 images and positions of :func:`agents.learning.features.subgoal_inputs`
and returns ``P_S``, ``R_S`` and ``R_E`` [cells] as numpy arrays, batched, without
gradients. Inference runs in float64 on a copy of the network and the outputs are rounded
(:data:`LOGIT_DECIMALS`, :data:`COST_DECIMALS`), so the planners' decisions depend neither
on the CPU's vector instructions nor on which frontiers share a batch: in float32 the costs
moved by up to 2e-3 cells between a batch and single images, and by 7e-4 cells between
AVX2 and SSE4.1 kernels, enough to flip a near-tie; in float64 both stay below 1e-11.
``precision="float32"`` runs the network as trained instead: faster, but its decisions may
differ from machine to machine (the golden record and the leaderboard use float64).
The float64 copy takes its 2 x 2 max pooling as two element-wise maxima of strided
halves (:class:`PairMaxPool`), which gives exactly ``nn.MaxPool2d(2)``'s result: torch's
float64 max pooling took a fifth of the network's time.
:class:`EnsembleEstimator` averages several networks' estimates (the planners' ``weights``
may name several checkpoints); it costs one network's time per member.
:func:`images_to_tensor` is the one conversion from stored images to network input, used
by training and planning alike.

Example:
    >>> est = SubgoalEstimator.load("office")  # the shipped office weights
    >>> est.net.config.image_shape
    (16, 64)
"""

from __future__ import annotations

import copy
import os
from pathlib import Path

import numpy as np
import torch

from agents.learning.checkpoint import load_checkpoint
from agents.learning.model import NetConfig, SubgoalNet

__all__ = [
    "COST_DECIMALS",
    "LOGIT_DECIMALS",
    "EnsembleEstimator",
    "PRECISIONS",
    "PairMaxPool",
    "WEIGHTS_DIR",
    "SubgoalEstimator",
    "images_to_tensor",
    "maps_to_tensor",
    "shipped_weights",
]

#: Folder of the shipped weights (``office.pt``, ``maze.pt``).
WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"

#: Decimals kept of the ``P_S`` logit and of the costs [cells] (float64 noise: ~1e-12).
LOGIT_DECIMALS = 8
COST_DECIMALS = 6

#: Inference precisions of :class:`SubgoalEstimator`.
PRECISIONS = ("float64", "float32")


class PairMaxPool(torch.nn.Module):
    """``nn.MaxPool2d(2)`` (stride 2, no padding, odd edges dropped), as two maxima.

    The maximum of each 2 x 2 window, taken first over row pairs and then over column
    pairs: the same values as ``nn.MaxPool2d(2)`` (a maximum is exact in any order), about
    5x faster in float64 on the CPU for the small feature maps of :class:`SubgoalNet`.
    """

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Pool ``[batch, channels, height, width]`` to half the height and width."""
        height, width = x.shape[-2] // 2 * 2, x.shape[-1] // 2 * 2
        rows = torch.maximum(x[..., 0:height:2, :width], x[..., 1:height:2, :width])
        return torch.maximum(rows[..., 0::2], rows[..., 1::2])


def _inference_copy(net: SubgoalNet) -> SubgoalNet:
    """A float64 copy of ``net`` in eval mode, its 2 x 2 max poolings as :class:`PairMaxPool`."""
    run = copy.deepcopy(net).double().eval()
    for module in run.modules():
        for name, child in module.named_children():
            if (
                isinstance(child, torch.nn.MaxPool2d)
                and child.kernel_size in (2, (2, 2))
                and child.stride in (2, (2, 2))
                and child.padding in (0, (0, 0))
                and child.dilation in (1, (1, 1))
                and not child.ceil_mode
            ):
                setattr(module, name, PairMaxPool())
    return run


def shipped_weights(world: str) -> Path:
    """Path of the shipped checkpoint of ``world`` (``"office"`` or ``"maze"``)."""
    if world not in ("office", "maze"):
        raise ValueError(f"world must be 'office' or 'maze', got {world!r}")
    return WEIGHTS_DIR / f"{world}.pt"


def images_to_tensor(
    images: np.ndarray | torch.Tensor, image_shape: tuple[int, int]
) -> torch.Tensor:
    """Convert ``uint8[k, h, w, 3]`` images to ``float32[k, 3, H, W]`` in ``[0, 1]``.

    Images larger than ``image_shape`` by an integer factor are shrunk by average pooling
    (area averaging), so stored 32 x 128 images feed a 16 x 64 network.

    Raises:
        ValueError: the images are not ``[k, h, w, 3]`` or not an integer multiple of
            ``image_shape``.
    """
    tensor = torch.as_tensor(images)
    if tensor.ndim != 4 or tensor.shape[-1] != 3:
        raise ValueError(f"images must be [k, height, width, 3], got {tuple(tensor.shape)}")
    height, width = image_shape
    fy, ry = divmod(int(tensor.shape[1]), height)
    fx, rx = divmod(int(tensor.shape[2]), width)
    if ry or rx or fy < 1 or fy != fx:
        raise ValueError(
            f"images of {tuple(tensor.shape[1:3])} pixels cannot feed a network of "
            f"{tuple(image_shape)}: need the same integer factor on both sides"
        )
    x = tensor.permute(0, 3, 1, 2).to(torch.float32).div_(255.0)
    if fy > 1:
        x = torch.nn.functional.avg_pool2d(x, fy)
    return x.contiguous()


def maps_to_tensor(maps: np.ndarray | torch.Tensor, config: NetConfig) -> torch.Tensor:
    """Convert ``uint8[k, s, s, c]`` map crops to ``float32[k, c, s, s]`` in ``[0, 1]``.

    Raises:
        ValueError: the crops do not have the ``map_size`` and ``map_channels`` of
            ``config``.
    """
    tensor = torch.as_tensor(maps)
    want = (config.map_size, config.map_size, config.map_channels)
    if tensor.ndim != 4 or tuple(tensor.shape[1:]) != want:
        raise ValueError(
            f"map crops must be [k, {want[0]}, {want[1]}, {want[2]}] for this network, "
            f"got {tuple(tensor.shape)}"
        )
    return tensor.permute(0, 3, 1, 2).to(torch.float32).div_(255.0).contiguous()


class SubgoalEstimator:
    """Batched inference of subgoal properties.

    Args:
        net: A trained network (put in eval mode).
        world: The world it was trained on (informational).
        threads: torch threads used during :meth:`estimate` (restored afterwards);
            ``None`` keeps torch's setting. One thread is fastest for the few subgoals of
            a step, and does not oversubscribe the cores when episodes run in parallel.
        precision: ``"float64"`` (default): a float64 copy of ``net`` made here, whose
            rounded outputs are the same on every CPU (changing ``net`` afterwards does
            not change the estimates); ``"float32"``: ``net`` itself, faster
            (``benchmarks/results/planner_step.md``) but not bit-reproducible across CPUs
            or batch compositions.

    Raises:
        ValueError: ``precision`` is not one of :data:`PRECISIONS`.
    """

    def __init__(
        self,
        net: SubgoalNet,
        world: str | None = None,
        threads: int | None = 1,
        precision: str = "float64",
    ) -> None:
        """Wrap ``net``."""
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
        self.net = net.eval()
        self.precision = precision
        self._dtype = torch.float64 if precision == "float64" else torch.float32
        self._run = _inference_copy(self.net) if precision == "float64" else self.net
        self.world = world
        self.threads = threads

    @classmethod
    def load(cls, source: str | os.PathLike[str], precision: str = "float64") -> SubgoalEstimator:
        """Load ``"office"``/``"maze"`` (the shipped weights) or a checkpoint path.

        Raises:
            FileNotFoundError: no such checkpoint.
            agents.learning.checkpoint.CheckpointError: the file is unusable.
            ValueError: ``precision`` is not one of :data:`PRECISIONS`.
        """
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
        path = shipped_weights(str(source)) if str(source) in ("office", "maze") else Path(source)
        net, info = load_checkpoint(path)
        return cls(net, info.get("world"), precision=precision)

    @property
    def map_context(self) -> bool:
        """Whether the network also takes map crops (``NetConfig.map_channels > 0``)."""
        return bool(self.net.config.map_channels)

    def estimate(
        self, images: np.ndarray, positions: np.ndarray, maps: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(prob_feasible, success_cost, exploration_cost)``, ``float64[k]`` each.

        Costs are in cells and clipped at 0. The logit and the costs are rounded to
        :data:`LOGIT_DECIMALS` and :data:`COST_DECIMALS` decimals.

        Args:
            images: ``uint8[k, h, w, 3]`` from :func:`~agents.learning.features.subgoal_inputs`.
            positions: ``float32[k, 4]`` from the same call.
            maps: ``uint8[k, size, size, channels]`` from
                :func:`~agents.learning.features.map_context`, for a network with a map
                input (:attr:`map_context`); ``None`` otherwise.

        Raises:
            ValueError: ``maps`` missing for a network with a map input, given to one
                without, or of the wrong shape.
        """
        k = len(images)
        if k == 0:
            empty = np.zeros(0)
            return empty, empty.copy(), empty.copy()
        x = images_to_tensor(images, self.net.config.image_shape).to(self._dtype)
        p = torch.as_tensor(np.asarray(positions, dtype=np.float32)).reshape(k, -1)
        p = p.to(self._dtype)
        if (maps is None) == self.map_context:
            raise ValueError(
                "this network takes map crops (features.map_context)"
                if self.map_context
                else "this network takes no map crops; pass maps=None"
            )
        m = None if maps is None else maps_to_tensor(maps, self.net.config).to(self._dtype)
        previous = torch.get_num_threads()
        if self.threads is not None and self.threads != previous:
            torch.set_num_threads(self.threads)
        try:
            with torch.inference_mode():
                out = self._run(x, p, m).numpy().astype(np.float64)
        finally:
            if torch.get_num_threads() != previous:
                torch.set_num_threads(previous)
        logit = np.round(out[:, 0], LOGIT_DECIMALS)
        costs = np.round(out[:, 1:3], COST_DECIMALS)
        prob = 1.0 / (1.0 + np.exp(-logit))
        return prob, np.maximum(costs[:, 0], 0.0), np.maximum(costs[:, 1], 0.0)


class EnsembleEstimator:
    """The mean estimate of several networks (not in the paper).

    ``P_S`` is the mean of the members' probabilities (not of their logits), ``R_S`` and
    ``R_E`` the means of their costs; each member's estimate is rounded as
    :meth:`SubgoalEstimator.estimate` rounds it, so the mean is reproducible in float64.
    On office validation maps an ensemble of three networks removed LSA-LSP's one-robot
    episodes above 4x the known-map cost, but teams did not gain, and the network time
    was about three networks' (``benchmarks/results/sweeps/README.md``), so the shipped
    planners use one network.

    Args:
        members: The estimators, all of one world and all with or all without a map
            input.

    Raises:
        ValueError: no members, members of different worlds, or some with a map input
            and some without.
    """

    def __init__(self, members: list[SubgoalEstimator] | tuple[SubgoalEstimator, ...]) -> None:
        """Keep the members."""
        members = tuple(members)
        if not members:
            raise ValueError("an ensemble needs at least one estimator")
        worlds = sorted({str(m.world) for m in members})
        if len(worlds) > 1:
            raise ValueError(f"the ensemble's networks are of different worlds: {worlds}")
        if len({bool(m.map_context) for m in members}) > 1:
            raise ValueError(
                "the ensemble mixes networks with and without a map input (map_context); "
                "give networks of one kind"
            )
        self.members = members
        self.world = members[0].world
        self.map_context = bool(members[0].map_context)

    @classmethod
    def load(
        cls,
        sources: list[str | os.PathLike[str]] | tuple[str | os.PathLike[str], ...],
        precision: str = "float64",
    ) -> EnsembleEstimator:
        """Load every source (as :meth:`SubgoalEstimator.load`) into one ensemble."""
        return cls([SubgoalEstimator.load(source, precision) for source in sources])

    def estimate(
        self, images: np.ndarray, positions: np.ndarray, maps: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(prob_feasible, success_cost, exploration_cost)``: the members' means.

        Arguments and errors as :meth:`SubgoalEstimator.estimate`.
        """
        outs = [member.estimate(images, positions, maps) for member in self.members]
        prob, success, exploration = (np.mean([out[k] for out in outs], axis=0) for k in range(3))
        return prob, success, exploration
