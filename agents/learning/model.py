"""The subgoal-property network (Khanal and Stein, ICRA 2023, section IV; DESIGN.md section 7).

The paper's structure, scaled to train on two CPU cores: the panorama rolled to the
subgoal passes through ``early_blocks`` convolution blocks; the robot-frame positions of
subgoal and goal (four numbers) are then broadcast over the feature map and concatenated
as channels ("injected"); ``late_blocks`` more convolution blocks follow, then fully
connected layers to three outputs: the logit of ``P_S`` (``prob_feasible``), ``R_S``
(``success_cost``) and ``R_E`` (``exploration_cost``), both costs in cells.

The paper uses a 128 x 512 image, 4 + 9 convolutions and 5 fully connected layers; the
defaults here take a 16 x 64 image (area-averaged from the 128 x 512 panorama: on two
CPU cores a 32 x 128 input trained 3-4x slower per sample), 2 blocks of one 3 x 3
convolution, the injection, 3 blocks of two (2 + 6 convolutions; 2 x 2 max pooling after
each block until the feature map is 2 rows tall), and 4 fully connected layers.
With ``stem_stride=2`` the network takes the stored 32 x 128 image itself: its first
convolution (4 x 4, stride 2) learns the down-sampling that area averaging does
otherwise, at the cost of the 16 x 64 network's first layer (the rest is unchanged).
:class:`NetConfig` records the choice and travels with every checkpoint.

With ``map_channels > 0`` (not in the paper) the network also takes the team map around
the subgoal (:func:`agents.learning.features.map_context`): a branch of four stride-2
3 x 3 convolutions and one fully connected layer, whose features join the image
features and the positions at the head.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

__all__ = ["COST_SCALE", "NetConfig", "SubgoalNet", "subgoal_loss"]

#: Scales of the cost terms in the loss [cells] (ref: ``R_S`` over 100^2, ``R_E`` over 200^2).
COST_SCALE = {"success": 100.0, "exploration": 200.0}


@dataclass(frozen=True)
class NetConfig:
    """Architecture of :class:`SubgoalNet`.

    Attributes:
        image_shape: ``(height, width)`` of the input image.
        early_channels: Output channels of each convolution block before the positions
            are injected (each block: two 3 x 3 convolutions with batch norm and ReLU,
            then 2 x 2 max pooling while the map is taller than 2 rows).
        late_channels: Output channels of each block after the injection.
        hidden: Widths of the fully connected layers before the 3 outputs.
        position_features: Numbers of position inputs (subgoal x, y, goal x, y).
        map_channels: Channels of the map-context input (0: none, the paper's network).
        map_size: Side of the map-context input [pixels].
        map_branch: Output channels of the map branch's stride-2 convolutions.
        map_features: Width of the map branch's output (joined at the head with the
            image features and the positions).
        early_convs: Convolutions per early block.
        late_convs: Convolutions per late block.
        stem_stride: Stride of the first convolution (1: a 3 x 3 convolution like the
            others; 2: a 4 x 4 convolution of stride 2, which halves the image before
            the first pooling). ``image_shape`` is the input size either way.
    """

    image_shape: tuple[int, int] = (16, 64)
    early_channels: tuple[int, ...] = (16, 32)
    late_channels: tuple[int, ...] = (48, 64, 64)
    hidden: tuple[int, ...] = (128, 64, 32)
    position_features: int = 4
    early_convs: int = 1
    late_convs: int = 2
    stem_stride: int = 1
    map_channels: int = 0
    map_size: int = 64
    map_branch: tuple[int, ...] = (16, 32, 32, 32)
    map_features: int = 64

    def __post_init__(self) -> None:
        """Check the fields and that pooling leaves at least one pixel."""
        if self.stem_stride not in (1, 2):
            raise ValueError(f"stem_stride must be 1 or 2, got {self.stem_stride!r}")
        height, width = self.image_shape
        factor = self.stem_stride * 2**self.pools
        if height % factor or width % factor or min(height, width) < 2 * self.stem_stride:
            raise ValueError(
                f"image_shape {self.image_shape} must be divisible by {factor} (stem stride "
                f"{self.stem_stride} and the 2 x 2 poolings that leave a feature map of height 2)"
            )
        if int(self.map_channels) < 0:
            raise ValueError(f"map_channels must be >= 0, got {self.map_channels!r}")
        if self.map_channels and (
            int(self.map_size) % 2 ** len(self.map_branch) or int(self.map_size) < 1
        ):
            raise ValueError(
                f"map_size {self.map_size} must be a positive multiple of "
                f"{2 ** len(self.map_branch)} (one halving per map_branch layer)"
            )
        for name in ("map_channels", "map_size", "map_features"):
            object.__setattr__(self, name, int(getattr(self, name)))
        for name in ("early_channels", "late_channels", "hidden", "map_branch"):
            values = tuple(int(v) for v in getattr(self, name))
            if not values or min(values) < 1:
                raise ValueError(f"{name} must be a non-empty tuple of positive ints, got {values}")
            object.__setattr__(self, name, values)
        object.__setattr__(self, "image_shape", (int(height), int(width)))

    @property
    def pools(self) -> int:
        """2 x 2 poolings: one after each block while the feature map is taller than 2."""
        blocks = len(self.early_channels) + len(self.late_channels)
        height, pools = int(self.image_shape[0]) // self.stem_stride, 0
        while pools < blocks and height > 2 and height % 2 == 0:
            height //= 2
            pools += 1
        return pools

    def to_dict(self) -> dict[str, list[int] | int]:
        """JSON-ready fields (tuples become lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, values: dict) -> NetConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise ``ValueError``."""
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown NetConfig fields {unknown}; allowed: {sorted(known)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def _block(cin: int, cout: int, convs: int, pool: bool, stride: int = 1) -> nn.Sequential:
    layers: list[nn.Module] = []
    for k in range(convs):
        conv = (
            nn.Conv2d(cin, cout, 4, stride=2, padding=1, bias=False)
            if k == 0 and stride == 2
            else nn.Conv2d(cin if k == 0 else cout, cout, 3, padding=1, bias=False)
        )
        layers += [
            conv,
            nn.BatchNorm2d(cout),
            nn.ReLU(inplace=True),
        ]
    if pool:
        layers.append(nn.MaxPool2d(2))
    return nn.Sequential(*layers)


class SubgoalNet(nn.Module):
    """CNN from (rolled panorama, positions) to (logit P_S, R_S, R_E).

    Args:
        config: The architecture.

    Example:
        >>> net = SubgoalNet(NetConfig())
        >>> out = net(torch.zeros(2, 3, 32, 128), torch.zeros(2, 4))
        >>> tuple(out.shape)
        (2, 3)
    """

    def __init__(self, config: NetConfig | None = None) -> None:
        """Build the layers."""
        super().__init__()
        self.config = config or NetConfig()
        cfg = self.config
        pools = cfg.pools
        early, cin = [], 3
        for k, cout in enumerate(cfg.early_channels):
            stride = cfg.stem_stride if k == 0 else 1
            early.append(_block(cin, cout, cfg.early_convs, k < pools, stride))
            cin = cout
        self.early = nn.Sequential(*early)
        late, cin = [], cin + cfg.position_features
        for k, cout in enumerate(cfg.late_channels, start=len(cfg.early_channels)):
            late.append(_block(cin, cout, cfg.late_convs, k < pools))
            cin = cout
        self.late = nn.Sequential(*late)
        height, width = (v // cfg.stem_stride >> pools for v in cfg.image_shape)
        flat = cin * height * width
        self.map_net: nn.Sequential | None = None
        if cfg.map_channels:
            layers: list[nn.Module] = []
            cin = cfg.map_channels
            for cout in cfg.map_branch:
                layers += [
                    nn.Conv2d(cin, cout, 3, stride=2, padding=1, bias=False),
                    nn.BatchNorm2d(cout),
                    nn.ReLU(inplace=True),
                ]
                cin = cout
            side = cfg.map_size >> len(cfg.map_branch)
            layers += [
                nn.Flatten(),
                nn.Linear(cin * side * side, cfg.map_features),
                nn.ReLU(inplace=True),
            ]
            self.map_net = nn.Sequential(*layers)
            flat += cfg.map_features + cfg.position_features
        head: list[nn.Module] = []
        for width in cfg.hidden:
            head += [nn.Linear(flat, width), nn.ReLU(inplace=True)]
            flat = width
        head.append(nn.Linear(flat, 3))
        self.head = nn.Sequential(*head)

    def forward(
        self, images: torch.Tensor, positions: torch.Tensor, maps: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Return ``[batch, 3]``: logit of ``P_S``, ``R_S`` and ``R_E`` [cells].

        Args:
            images: ``float32[batch, 3, height, width]`` in ``[0, 1]``.
            positions: ``float32[batch, position_features]``.
            maps: ``float32[batch, map_channels, map_size, map_size]`` in ``[0, 1]``;
                required exactly when ``config.map_channels > 0``.

        Raises:
            ValueError: ``maps`` given to a network without a map input or missing for
                one with it.
        """
        if (maps is None) != (self.map_net is None):
            want = self.config.map_channels
            raise ValueError(
                f"this network takes {'no map input' if not want else f'{want}-channel maps'}"
                f", got {'none' if maps is None else tuple(maps.shape)}"
            )
        x = self.early(images)
        pos = positions[:, :, None, None].expand(-1, -1, x.shape[2], x.shape[3])
        x = self.late(torch.cat([x, pos], dim=1))
        x = torch.flatten(x, 1)
        if self.map_net is not None:
            x = torch.cat([x, self.map_net(maps), positions], dim=1)
        out = self.head(x)
        # Costs are predicted in units of their loss scale, so the head sees O(1) targets.
        scale = out.new_tensor([1.0, COST_SCALE["success"], COST_SCALE["exploration"]])
        return out * scale


def subgoal_loss(
    output: torch.Tensor,
    prob_feasible: torch.Tensor,
    success_cost: torch.Tensor,
    exploration_cost: torch.Tensor,
    positive_weight: torch.Tensor,
    negative_weight: torch.Tensor,
    success_weight: float = 1.0,
) -> torch.Tensor:
    """Loss of a batch (DESIGN.md section 7; mean over the batch).

    Weighted binary cross-entropy on ``P_S`` (positives weighted by ``positive_weight``,
    negatives by ``negative_weight``), plus the squared error of ``R_S`` on positives
    over ``100^2`` and of ``R_E`` on negatives over ``200^2`` (the latter weighted by the
    negative weight, ref). ``success_weight`` multiplies the ``R_S`` term (1: the
    reference loss; other values are not in the paper).
    """
    logit, success, exploration = output[:, 0], output[:, 1], output[:, 2]
    positive = prob_feasible
    negative = 1.0 - prob_feasible
    xent = -(
        positive * positive_weight * nn.functional.logsigmoid(logit)
        + negative * negative_weight * nn.functional.logsigmoid(-logit)
    )
    success_err = (
        success_weight * positive * (success - success_cost) ** 2 / COST_SCALE["success"] ** 2
    )
    exploration_err = (
        negative
        * negative_weight
        * (exploration - exploration_cost) ** 2
        / COST_SCALE["exploration"] ** 2
    )
    return (xent + success_err + exploration_err).mean()
