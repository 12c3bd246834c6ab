"""The Q-networks: the paper's CNN (figure 2) and the MLP baseline, as SB3 policy settings.

Both are built by stable-baselines3's ``DQNPolicy`` from a features extractor and a head
``net_arch``; this module only says which. The Q-network of each model:

| Model | Features extractor                          | Head (``net_arch``)          |
|-------|---------------------------------------------|------------------------------|
| cnn   | conv 32 8x8/4, ReLU; conv 64 4x4/2, ReLU;   | ``[]``: Linear(512, 4)       |
|       | conv 64 3x3/1, ReLU; Linear(3136, 512), ReLU|                              |
| mlp   | flatten (no layers)                         | ``[512]``: Linear(obs, 512), |
|       |                                             | ReLU, Linear(512, 4)         |

The paper's figure 2 (section 3.2.2) is three convolutions with filter sizes 8, 4, 3 and strides
4, 2, 1, each followed by a ReLU, then two fully connected layers, the last with one output per
action (four). The filter counts 32, 64, 64 and the 512 hidden units are those of the Atari DQN
the paper takes its layers from (Mnih et al. 2015), which is exactly SB3's :class:`NatureCNN`
(conv stack, flatten, ``Linear(n_flatten, features_dim)``, ReLU), so it is used as is rather than
copied. The paper's text puts a ReLU after both fully connected layers; after the output one it
would forbid negative Q-values, which the proximity, collision and out-of-bounds penalties make
common, so the output is linear as in Mnih et al. (a documented reading). On 84 x 84 inputs
the convolutions give 20 x 20, 9 x 9, then 7 x 7 maps, so ``n_flatten = 64 * 7 * 7 = 3136``.

The readings study (``studies/readings``) also runs a literal reading of the paper's other
sentence about the filters, "Sub-sampling was achieved without pooling layer by making the
convolutional kernels larger (ranging from 20x20 pixels to 7x7 pixels per kernel)":
``cnn_architecture: kernels_20_12_7`` (:class:`LargeKernelCNN`), kernels of 20, 12 and 7
pixels with the paper's strides 4, 2, 1. The study's own reading is that the sentence gives the
*feature maps*, 20 x 20 down to 7 x 7, which are exactly those of the 8/4/3 filters above.

SB3 divides ``uint8`` image observations by 255 before the network (``normalize_images=True``,
the policy default), so the CNN sees values in [0, 1]; positions observations are already
scaled to [-1, 1] by the environment and pass unchanged.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor, NatureCNN
from torch import nn

from cdr.common.names import CNN_ARCHITECTURES, MODELS, CnnArchitecture, Model
from cdr.sim.env.observations import SsdSetSpace

#: Units of the hidden fully connected layer (figure 2; Mnih et al. 2015).
HIDDEN_UNITS = 512


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")


def policy_name(model: Model) -> str:
    """Return the SB3 DQN policy alias for ``model``: ``"CnnPolicy"`` or ``"MlpPolicy"``."""
    _check_model(model)
    return "CnnPolicy" if model == "cnn" else "MlpPolicy"


class ChannelsLastNatureCNN(NatureCNN):
    """Returns :class:`NatureCNN`'s features, its convolutions run in channels-last format.

    The same layers, parameters and function as NatureCNN (its state dict loads into either);
    only the memory layout of the convolutions' weights and inputs differs, so results differ
    by floating-point rounding only. On the README's 2-core CPU, channels-last convolutions made
    a DQN gradient step (batch 64, 4 x 84 x 84) about 1.5x faster and the study's CNN training
    loop 1.2x faster (README, Benchmarks: ``cdr bench train --memory-format``).

    :param observation_space: the image observation space, channels first.
    :param features_dim: units of the last layer, 512 as in Mnih et al. 2015.
    :param normalized_image: as in :class:`NatureCNN`.
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        features_dim: int = HIDDEN_UNITS,
        normalized_image: bool = False,
    ) -> None:
        super().__init__(observation_space, features_dim, normalized_image)
        # Before the optimizer exists: it must hold these very parameters.
        self.cnn.to(memory_format=torch.channels_last)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Return the features of ``observations`` (channels first, as SB3 gives them)."""
        return self.linear(self.cnn(observations.contiguous(memory_format=torch.channels_last)))


def same_padding(size: int, kernel: int, stride: int) -> tuple[int, int, int, int]:
    """Return TensorFlow's ``padding="same"`` for one square layer: (left, right, top, bottom).

    The output has ``ceil(size / stride)`` pixels; the padding that makes it so is split with
    the odd pixel on the right and bottom, as TensorFlow (the paper's backend) splits it.
    """
    out = math.ceil(size / stride)
    total = max((out - 1) * stride + kernel - size, 0)
    return (total // 2, total - total // 2, total // 2, total - total // 2)


class LargeKernelCNN(BaseFeaturesExtractor):
    """The paper's kernel sentence read literally: convolutions of 20, 12 and 7 pixels.

    "Sub-sampling was achieved without pooling layer by making the convolutional kernels
    larger (ranging from 20x20 pixels to 7x7 pixels per kernel)" (section 3.2.2). The paper
    gives the first and last sizes; the middle one, 12, is about their geometric mean (11.8).
    Filter counts (32, 64, 64), strides (4, 2, 1), the ReLUs and the 512-unit layer are figure
    2's, as in :class:`NatureCNN`. A 20-pixel kernel with stride 4, then 12 with stride 2,
    leave no room for a 7-pixel one on an 84 x 84 image without padding, so every layer pads as
    TensorFlow's ``padding="same"`` does (:func:`same_padding`): 84 -> 21 -> 11 -> 11 pixels,
    ``n_flatten = 64 * 11 * 11 = 7744``. About nine times the multiply-adds of NatureCNN.

    :param observation_space: the image observation space, channels first.
    :param features_dim: units of the last layer, 512 as in Mnih et al. 2015.
    :param normalized_image: as in :class:`NatureCNN`.
    :param channels_last: run the convolutions in channels-last format (as
        :class:`ChannelsLastNatureCNN` does).
    """

    KERNELS = (20, 12, 7)
    STRIDES = (4, 2, 1)
    FILTERS = (32, 64, 64)

    def __init__(
        self,
        observation_space: spaces.Box,
        features_dim: int = HIDDEN_UNITS,
        normalized_image: bool = False,
        channels_last: bool = False,
    ) -> None:
        super().__init__(observation_space, features_dim)
        channels, height, width = observation_space.shape
        if height != width:
            raise ValueError(f"LargeKernelCNN needs square images, got {height} x {width}")
        layers: list[nn.Module] = []
        size, depth = height, channels
        for kernel, stride, filters in zip(self.KERNELS, self.STRIDES, self.FILTERS, strict=True):
            layers += [
                nn.ZeroPad2d(same_padding(size, kernel, stride)),
                nn.Conv2d(depth, filters, kernel_size=kernel, stride=stride),
                nn.ReLU(),
            ]
            size, depth = math.ceil(size / stride), filters
        layers.append(nn.Flatten())
        self.cnn = nn.Sequential(*layers)
        self.linear = nn.Sequential(nn.Linear(depth * size * size, features_dim), nn.ReLU())
        self.channels_last = channels_last
        if channels_last:
            self.cnn.to(memory_format=torch.channels_last)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Return the features of ``observations`` (channels first, as SB3 gives them)."""
        if self.channels_last:
            observations = observations.contiguous(memory_format=torch.channels_last)
        return self.linear(self.cnn(observations))


#: The set encoder of :class:`SsdSetExtractor`, the ceiling plan's ``attention`` option:
#: "a small transformer encoder (2 layers, 4 heads, masked)"; its width is this module's.
SET_LAYERS, SET_HEADS, SET_WIDTH = 2, 4, 64


class SsdSetExtractor(BaseFeaturesExtractor):
    """The solution space diagram's CNN beside a transformer encoder over the intruders' slots
    (the ceiling's ``attention`` option, issue 25), for the ``ssd_set`` observation
    (:class:`cdr.sim.env.observations.SsdSetSpace`: the diagram's frames in [0, 1], the
    target's features, one slot per intruder with ``present`` first).

    The frames go through :class:`NatureCNN` (the ``ssd`` model's network, ``features_dim``
    wide). Each slot is embedded linearly to ``width`` and the present slots attend to each
    other through a :class:`torch.nn.TransformerEncoder` of ``layers`` layers and ``heads``
    heads (absent slots masked out as keys; no dropout, as DQN's networks have none), then are
    pooled: the mean and the maximum over the present slots (zero where there is none), so
    that any number of intruders, up to the slots, gives features of one width. The CNN's
    features, the pooled set and the target's features are joined by ``Linear`` and ReLU to
    ``features_dim``, the width the Q head reads. With no intruder present the encoder attends
    to the first (all-zero) slot, whose output the pooling leaves out, so that no row is NaN.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        features_dim: int = HIDDEN_UNITS,
        width: int = SET_WIDTH,
        layers: int = SET_LAYERS,
        heads: int = SET_HEADS,
    ) -> None:
        if not isinstance(observation_space, SsdSetSpace):
            raise TypeError(
                "SsdSetExtractor reads the ssd_set observation (SsdSetSpace), got "
                f"{observation_space}"
            )
        super().__init__(observation_space, features_dim)
        self.layout = observation_space
        frames = spaces.Box(
            0, 255, (observation_space.frames, observation_space.size, observation_space.size),
            dtype=np.uint8,
        )  # fmt: skip
        self.cnn = NatureCNN(frames, features_dim=features_dim)
        self.embed = nn.Linear(observation_space.slot_features, width)
        layer = nn.TransformerEncoderLayer(
            width, heads, dim_feedforward=2 * width, dropout=0.0, batch_first=True
        )
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.join = nn.Sequential(
            nn.Linear(features_dim + 2 * width + observation_space.own, features_dim), nn.ReLU()
        )

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Return the features of a batch of flat ``ssd_set`` observations."""
        sp, batch = self.layout, observations.shape[0]
        image = observations[:, : sp.image_length].reshape(batch, sp.frames, sp.size, sp.size)
        own = observations[:, sp.image_length : sp.image_length + sp.own]
        slots = observations[:, sp.image_length + sp.own :].reshape(
            batch, sp.slots, sp.slot_features
        )
        present = slots[..., 0] > 0.5
        ignored = ~present
        ignored[:, 0] &= present.any(dim=1)  # a row without intruders attends to its first slot
        encoded = self.encoder(self.embed(slots), src_key_padding_mask=ignored)
        weight = present.unsqueeze(-1).to(encoded.dtype)
        mean = (encoded * weight).sum(dim=1) / weight.sum(dim=1).clamp(min=1.0)
        peak = encoded.masked_fill(~present.unsqueeze(-1), float("-inf")).amax(dim=1)
        peak = torch.where(present.any(dim=1, keepdim=True), peak, torch.zeros_like(peak))
        return self.join(torch.cat([self.cnn(image), mean, peak, own], dim=1))


def set_policy_kwargs() -> dict[str, Any]:
    """Return the ``policy_kwargs`` of the ``cnn`` model on the ``ssd_set`` observation:
    :class:`SsdSetExtractor` (``features_dim=512``) and the empty head, so the Q-network is
    the extractor -> Linear(512, 4), as the ``ssd`` model's is its CNN -> Linear(512, 4)."""
    return {
        "features_extractor_class": SsdSetExtractor,
        "features_extractor_kwargs": {"features_dim": HIDDEN_UNITS},
        "net_arch": [],
    }


def policy_kwargs(
    model: Model, channels_last: bool = False, architecture: CnnArchitecture = "nature"
) -> dict[str, Any]:
    """Return the ``policy_kwargs`` that make SB3's DQN policy build ``model``'s Q-network.

    ``cnn``: :class:`NatureCNN` with ``features_dim=512`` and an empty head, so the Q-network is
    conv stack -> Linear(3136, 512) -> ReLU -> Linear(512, 4). ``mlp``: "the same fully
    connected head without the convolutions", :class:`FlattenExtractor` and ``net_arch=[512]``,
    so Linear(obs_dim, 512) -> ReLU -> Linear(512, 4). A new dict on every call, so a caller
    may add keys (``optimizer_kwargs``) without changing the next model's. ``channels_last``
    (cnn only) takes :class:`ChannelsLastNatureCNN`, the same network in a faster layout.
    ``architecture`` (cnn only): ``kernels_20_12_7`` takes :class:`LargeKernelCNN`.
    """
    _check_model(model)
    if architecture not in CNN_ARCHITECTURES:
        raise ValueError(f"architecture must be one of {CNN_ARCHITECTURES}, got {architecture!r}")
    if model == "cnn" and architecture == "kernels_20_12_7":
        return {
            "features_extractor_class": LargeKernelCNN,
            "features_extractor_kwargs": {
                "features_dim": HIDDEN_UNITS,
                "channels_last": channels_last,
            },
            "net_arch": [],
        }
    if model == "cnn":
        return {
            "features_extractor_class": ChannelsLastNatureCNN if channels_last else NatureCNN,
            "features_extractor_kwargs": {"features_dim": HIDDEN_UNITS},
            "net_arch": [],
        }
    return {"features_extractor_class": FlattenExtractor, "net_arch": [HIDDEN_UNITS]}
