"""Two extensions of SB3's DQN networks: a dueling head and DrQ's random-shift augmentation.

Both plug into stable-baselines3 through its extension points rather than copying its code:

| Class               | SB3 extension point                     | Source                           |
|---------------------|-----------------------------------------|----------------------------------|
| DuelingDQNPolicy    | ``DQN(policy=...)``: ``make_q_net``     | Wang et al. 2016, eq. 9          |
| DuelingQNetwork     | subclass of ``QNetwork``                | Wang et al. 2016, figure 1       |
| DrQDQNPolicy        | ``DQN(policy=...)``: training mode      | Kostrikov et al. 2020, section 3 |
| DuelingDrQDQNPolicy | both policies above                     | both papers                      |
| ShiftedNatureCNN    | ``features_extractor_class``            | Kostrikov et al. 2020, section 3 |
| RandomShift         | a plain ``nn.Module`` used by the above | Kostrikov et al. 2020, section 3 |

Dueling (Wang, Schaul, Hessel, van Hasselt, Lanctot and de Freitas, "Dueling Network
Architectures for Deep Reinforcement Learning", ICML 2016): the features are shared, then a value
stream V(s) and an advantage stream A(s, a) are combined as
``Q(s, a) = V(s) + A(s, a) - mean_a' A(s, a')`` (eq. 9), the mean making V and A identifiable.
Each stream is SB3's ``create_mlp(features_dim, out, net_arch)``: with ``net_arch=[]`` (the cnn
model) one Linear, with ``[512]`` (the mlp model, and the paper's two 512-unit streams)
Linear -> ReLU -> Linear.

Random shift (Kostrikov, Yarats and Fergus, "Image Augmentation Is All You Need: Regularizing
Deep Reinforcement Learning from Pixels", 2020; DrQ): pad each frame by 4 pixels by edge
replication, then crop back to H x W at a random integer offset, drawn per sample. DrQ with
K = M = 1 (one augmentation for the target, one for the Q-estimate) needs the target network in
training mode during updates, which SB3's ``DQNPolicy`` does not do: see :class:`ShiftedNatureCNN`
and :class:`DrQDQNPolicy`.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, NatureCNN, create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.dqn.policies import DQNPolicy, QNetwork
from torch import nn

#: Pixels of edge-replicated padding before the random crop (DrQ's Atari and DMC setting).
DRQ_PAD = 4


class DuelingQNetwork(QNetwork):
    """A Q-network whose head is a value stream and an advantage stream (Wang et al. 2016).

    The features extractor is shared by both streams, as in the paper's figure 1. The streams are
    ``value_net = create_mlp(features_dim, 1, net_arch)`` and
    ``advantage_net = create_mlp(features_dim, n_actions, net_arch)``, and :meth:`forward`
    returns ``Q = V + A - mean_a(A)`` (eq. 9). :meth:`_predict` is inherited from
    :class:`QNetwork`, the greedy action ``argmax_a Q``, which equals ``argmax_a A`` since the
    other terms do not depend on the action.

    The parameters are those of :class:`stable_baselines3.dqn.policies.QNetwork`.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor=features_extractor,
            features_dim=features_dim,
            net_arch=net_arch,
            activation_fn=activation_fn,
            normalize_images=normalize_images,
        )
        # QNetwork builds a single head ``q_net``; the two streams replace it.
        del self.q_net
        n_actions = int(self.action_space.n)
        self.value_net = nn.Sequential(
            *create_mlp(self.features_dim, 1, self.net_arch, self.activation_fn)
        )
        self.advantage_net = nn.Sequential(
            *create_mlp(self.features_dim, n_actions, self.net_arch, self.activation_fn)
        )

    def forward(self, obs: PyTorchObs) -> torch.Tensor:
        """Return the Q-values, shape (batch, n_actions): ``V + A - mean_a(A)`` (eq. 9)."""
        features = self.extract_features(obs, self.features_extractor)
        value = self.value_net(features)
        advantage = self.advantage_net(features)
        return value + advantage - advantage.mean(dim=1, keepdim=True)


class DuelingDQNPolicy(DQNPolicy):
    """SB3's DQN policy with :class:`DuelingQNetwork` as both the online and the target network.

    Only :meth:`make_q_net` differs from :class:`DQNPolicy`, so it takes the same
    ``policy_kwargs`` (``features_extractor_class``, ``features_extractor_kwargs``, ``net_arch``)
    and saves and loads through ``DQN.save`` / ``DQN.load`` (the class is pickled by reference, so
    this module must be importable where the model is loaded).
    """

    q_net: DuelingQNetwork
    q_net_target: DuelingQNetwork

    def make_q_net(self) -> DuelingQNetwork:
        """Return a new :class:`DuelingQNetwork` with its own features extractor."""
        # As DQNPolicy.make_q_net: a fresh extractor, so online and target nets share no weights.
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        return DuelingQNetwork(**net_args).to(self.device)


class DrQDQNPolicy(DQNPolicy):
    """SB3's DQN policy that puts the target network in training mode with the online one.

    ``DQNPolicy.set_training_mode`` switches only ``q_net``, so a training-mode augmentation
    (:class:`ShiftedNatureCNN`) would never reach the target's ``next_observations``. DrQ
    (Kostrikov et al. 2020, section 3, with K = M = 1) augments both with independent draws;
    here both nets follow the mode that ``DQN.train`` (True) and ``predict`` (False) set. The
    target is still computed under ``torch.no_grad`` and updated only by ``polyak_update``; with
    no dropout or batch norm in the extractors, the mode changes nothing but the shift.
    """

    def set_training_mode(self, mode: bool) -> None:
        """Put the online and the target network in training (``True``) or eval mode."""
        super().set_training_mode(mode)
        self.q_net_target.set_training_mode(mode)


class DuelingDrQDQNPolicy(DrQDQNPolicy, DuelingDQNPolicy):
    """The dueling policy (:class:`DuelingDQNPolicy`) whose target also trains in DrQ's mode."""


class RandomShift(nn.Module):
    """Returns each image of a batch shifted by a random integer offset (DrQ's random shift).

    In training mode, a (B, C, H, W) batch is padded by ``pad`` pixels on every side by edge
    replication, then each sample is cropped back to H x W at its own offset ``(dy, dx)``, each
    drawn uniformly from ``{0, ..., 2 * pad}``; all channels (stacked frames) of a sample share
    the offset. The crop is one gather, with no loop over the batch, and exact: it equals DrQ's
    reference ``grid_sample`` with integer-aligned shifts. The offsets come from torch's global
    CPU generator (then move to the batch's device), so ``torch.manual_seed`` and a saved
    ``torch.get_rng_state()`` reproduce them on any device. In eval mode, and with ``pad=0``, the
    batch is returned unchanged.

    :param pad: pixels of replicate padding on each side, so the largest shift; 4 as in DrQ's
        Atari and DeepMind Control experiments (Kostrikov et al. 2020, section 3).
    """

    def __init__(self, pad: int = DRQ_PAD) -> None:
        super().__init__()
        if pad < 0:
            raise ValueError(f"pad must be a non-negative number of pixels, got {pad!r}")
        self.pad = pad

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """Return ``images`` shifted per sample in training mode, ``images`` itself otherwise."""
        if images.ndim != 4:
            raise ValueError(
                f"images must be a (batch, channels, height, width) tensor, "
                f"got shape {tuple(images.shape)}"
            )
        if not self.training or self.pad == 0:
            return images
        batch, channels, height, width = images.shape
        padded = F.pad(images, (self.pad,) * 4, mode="replicate")
        offsets = torch.randint(0, 2 * self.pad + 1, (batch, 2)).to(images.device)
        rows = offsets[:, 0, None] + torch.arange(height, device=images.device)  # (B, H)
        cols = offsets[:, 1, None] + torch.arange(width, device=images.device)  # (B, W)
        sample = torch.arange(batch, device=images.device)[:, None, None, None]
        channel = torch.arange(channels, device=images.device)[None, :, None, None]
        return padded[sample, channel, rows[:, None, :, None], cols[:, None, None, :]]

    def extra_repr(self) -> str:
        return f"pad={self.pad}"


class ShiftedNatureCNN(NatureCNN):
    """Returns NatureCNN's features of randomly shifted images: DrQ's augmentation, K = M = 1.

    The observations reach the extractor already divided by 255 (SB3's ``preprocess_obs``), are
    shifted by :class:`RandomShift`, then go through :class:`NatureCNN` unchanged; the shift has
    no parameters, so the state dict is NatureCNN's. When the module is in eval mode it is
    exactly NatureCNN.

    Which batches are shifted, read from stable-baselines3 2.9.2's source: ``DQN.train`` begins
    with ``self.policy.set_training_mode(True)``, but ``DQNPolicy.set_training_mode`` switches only
    ``q_net``; ``q_net_target`` is put in eval mode once, in ``DQNPolicy._build``, and stays
    there. So with SB3's own policies the Q-estimate sees shifted ``observations`` while the
    target sees raw ``next_observations``. DrQ (K = M = 1) shifts both, independently: use
    :class:`DrQDQNPolicy` (or :class:`DuelingDrQDQNPolicy`), which switches the target with the
    online net. Acting goes through ``BasePolicy.predict``, which calls
    ``set_training_mode(False)`` first, so the agent always acts on unshifted frames
    (epsilon-random actions do not run the network at all).

    :param observation_space: the image observation space, channels first.
    :param features_dim: units of the last layer, 512 as in Mnih et al. 2015.
    :param normalized_image: as in :class:`NatureCNN`.
    :param pad: pixels of replicate padding, the largest shift (:class:`RandomShift`).
    :param channels_last: run the convolutions in channels-last format, as
        :class:`cdr.agents.networks.ChannelsLastNatureCNN` does (the same function, faster).
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        features_dim: int = 512,
        normalized_image: bool = False,
        pad: int = DRQ_PAD,
        channels_last: bool = False,
    ) -> None:
        super().__init__(observation_space, features_dim, normalized_image)
        self.shift = RandomShift(pad)
        self.memory_format = torch.channels_last if channels_last else torch.contiguous_format
        self.cnn.to(memory_format=self.memory_format)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Return the features of ``observations``, shifted first when in training mode."""
        shifted = self.shift(observations).contiguous(memory_format=self.memory_format)
        return self.linear(self.cnn(shifted))
