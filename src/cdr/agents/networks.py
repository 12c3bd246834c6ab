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

SB3 divides ``uint8`` image observations by 255 before the network (``normalize_images=True``,
the policy default), so the CNN sees values in [0, 1]; positions observations are already
scaled to [-1, 1] by the environment and pass unchanged.
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import FlattenExtractor, NatureCNN

from cdr.common.names import MODELS, Model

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


def policy_kwargs(model: Model, channels_last: bool = False) -> dict[str, Any]:
    """Return the ``policy_kwargs`` that make SB3's DQN policy build ``model``'s Q-network.

    ``cnn``: :class:`NatureCNN` with ``features_dim=512`` and an empty head, so the Q-network is
    conv stack -> Linear(3136, 512) -> ReLU -> Linear(512, 4). ``mlp``: "the same fully
    connected head without the convolutions", :class:`FlattenExtractor` and ``net_arch=[512]``,
    so Linear(obs_dim, 512) -> ReLU -> Linear(512, 4). A new dict on every call, so a caller
    may add keys (``optimizer_kwargs``) without changing the next model's. ``channels_last``
    (cnn only) takes :class:`ChannelsLastNatureCNN`, the same network in a faster layout.
    """
    _check_model(model)
    if model == "cnn":
        return {
            "features_extractor_class": ChannelsLastNatureCNN if channels_last else NatureCNN,
            "features_extractor_kwargs": {"features_dim": HIDDEN_UNITS},
            "net_arch": [],
        }
    return {"features_extractor_class": FlattenExtractor, "net_arch": [HIDDEN_UNITS]}
