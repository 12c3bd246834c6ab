"""Every DQN hyperparameter as a typed config, the ``paper`` and ``tuned`` presets, and the model.

``AgentConfig()``'s defaults are the ``paper`` preset: Table 1 of the paper where it gives a
value, and otherwise a default whose source the field's description states (SB3's DQN, the
rl-baselines3-zoo Atari DQN in ``hyperparams/dqn.yml``, or this study's choice with its reason).
Table 1's values are kept even where they train badly (a learning rate of 0.025 is two orders of
magnitude above the usual Adam rates for DQN): reproducing them is the point, and how they
behave is a finding, not a bug to fix here.
"""

from __future__ import annotations

import copy
import logging
from pathlib import Path
from typing import Any

import torch
from gymnasium import spaces
from pydantic import Field, model_validator
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.dqn.policies import DQNPolicy

from cdr.agents.dqn import Agent, EpisodicEpsilonDQN, EpisodicEpsilonQRDQN
from cdr.agents.modules import (
    DrQDQNPolicy,
    DuelingDQNPolicy,
    DuelingDrQDQNPolicy,
    ShiftedNatureCNN,
)
from cdr.agents.networks import MODELS, Model, policy_kwargs, policy_name, set_policy_kwargs
from cdr.agents.replay import DemonstrationReplayBuffer, PrioritizedReplayBuffer
from cdr.common.config import (
    CNN_OBSERVATIONS,
    AgentConfig,
    ConfigError,
    DemonstrationsConfig,
    Params,
    StrictModel,
    flatten,
    merge,
    read_yaml,
    validate,
)
from cdr.common.names import PRESETS, PresetName
from cdr.sim.env.observations import SsdSetSpace

_log = logging.getLogger(__name__)


def _read_tuned(model: Model, tuned_path: Path) -> dict[str, Any]:
    if not tuned_path.is_file():
        raise ConfigError(
            f"the 'tuned' preset reads {tuned_path}, which does not exist: run `cdr tune` "
            "(or `dvc repro tune`) first, or use the 'paper' preset"
        )
    data = read_yaml(tuned_path, "tuned preset", "a mapping of AgentConfig fields")
    keyed = [m for m in MODELS if m in data]
    if not keyed:
        return data
    others = sorted(str(k) for k in data if k not in MODELS)
    if others:
        raise ConfigError(
            f"{tuned_path} mixes per-model sections {keyed} with top-level keys {others}; "
            "put every parameter under its model's section"
        )
    if model not in data:
        raise ConfigError(f"{tuned_path} holds tuned parameters for {keyed}, not for {model!r}")
    section = data[model]
    if section is not None and not isinstance(section, dict):
        raise ConfigError(
            f"{tuned_path}: section {model!r} must be a mapping of AgentConfig fields, "
            f"got {type(section).__name__}"
        )
    return section or {}


def load_preset(
    name: PresetName,
    model: Model,
    tuned_path: str | Path,
    overrides: dict[str, Any] | None = None,
) -> AgentConfig:
    """Return the validated :class:`AgentConfig` of preset ``name`` for ``model``.

    ``paper``: the defaults (Table 1 and the stated defaults) updated by ``overrides``, the
    ``params.yaml`` agent section. ``tuned``: the same, then updated by the best parameters in
    ``tuned_path`` that ``cdr tune`` writes, either one mapping of AgentConfig fields or one
    per model under top-level ``cnn:`` / ``mlp:`` keys. The tuned values win over
    ``overrides``, so a searched parameter is never silently replaced; the overrides still set
    everything the search left alone (buffer size, run length). Raises :class:`ConfigError` for
    an unknown preset or model, a missing or malformed tuned file, or an invalid value.
    """
    if name not in PRESETS:
        raise ConfigError(f"unknown agent preset {name!r}: expected one of {PRESETS}")
    if model not in MODELS:
        raise ConfigError(f"unknown model {model!r}: expected one of {MODELS}")
    data = dict(overrides or {})
    source = "agent parameters"
    # ``best`` is ``tuned`` plus the ablation's departures, which cdr.study.ablation.best_params
    # merges into the params (and so into ``overrides``) before the agent is built.
    if name in ("tuned", "best"):
        path = Path(tuned_path)
        data.update(_read_tuned(model, path))
        source = f"agent parameters (tuned preset from {path})"
    return validate(AgentConfig, data, source=source)


def resolve_device(device: str) -> str:
    """Return the torch device of a ``train.device`` value: ``auto`` is CUDA if torch sees one.

    ``cuda`` on a machine where torch sees no GPU is refused here, by name, rather than deep
    inside the first forward pass.
    """
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise ConfigError(
            "train.device is 'cuda', but torch sees no CUDA device "
            f"(torch {torch.__version__}, torch.cuda.is_available() is False): use 'auto' or 'cpu'"
        )
    if device not in ("cpu", "cuda"):
        raise ConfigError(f"train.device must be one of auto, cpu, cuda; got {device!r}")
    return device


def build_model(
    model: Model,
    env: GymEnv,
    agent: AgentConfig,
    seed: int,
    device: str = "cpu",
    verbose: int = 0,
    channels_last: bool = False,
    demonstrations: DemonstrationsConfig | None = None,
) -> Agent:
    """Return an untrained DQN of ``model`` (``"cnn"`` or ``"mlp"``) on ``env`` set up by ``agent``.

    ``cnn`` needs an image observation (``uint8`` ``(frames, H, W)``); ``mlp`` takes any Box,
    normally a positions observation. ``seed`` seeds SB3 (Python, numpy, torch, the action
    space and the environment). The learning options of ``agent`` choose the class
    (``algorithm``), the policy (``dueling``), the features extractor (``augmentation``), the
    replay buffer (``prioritized_replay``) and the targets (``double_q``); the reward options
    are the training environment's (:mod:`cdr.agents.wrappers`). ``channels_last`` runs the
    CNN's convolutions in channels-last format (the same network; see ``train.channels_last``).
    ``demonstrations`` (``train.demonstrations``) gives the DQN a
    :class:`~cdr.agents.replay.DemonstrationReplayBuffer` with its loss's margin and weight, for
    a teacher's transitions to be added before the first step (:mod:`cdr.learn.demonstrations`);
    it needs ``algorithm`` dqn without prioritized replay.
    """
    kwargs = policy_kwargs(model, channels_last=channels_last, architecture=agent.cnn_architecture)
    space = env.observation_space
    if model == "cnn" and isinstance(space, SsdSetSpace):
        if agent.cnn_architecture != "nature":
            raise ValueError(
                f"the ssd_set observation's network is the ssd CNN beside a set encoder: "
                f"cnn_architecture {agent.cnn_architecture!r} has no such variant, use nature"
            )
        kwargs = set_policy_kwargs()
    elif model == "cnn" and not is_image_space(space):
        raise ValueError(
            f"model 'cnn' needs an image observation (uint8 Box of shape (frames, H, W)) or "
            f"the ssd_set one, got {space}; use one of {', '.join(CNN_OBSERVATIONS)}"
        )
    if model == "mlp" and not isinstance(space, spaces.Box):
        raise ValueError(f"model 'mlp' needs a Box observation, got {space}")
    if agent.augmentation == "random_shift":
        if not is_image_space(space):
            raise ValueError(
                f"augmentation 'random_shift' shifts image observations, got {space}: "
                "use augmentation: none"
            )
        kwargs["features_extractor_class"] = ShiftedNatureCNN
        kwargs["features_extractor_kwargs"] = {
            **kwargs["features_extractor_kwargs"],
            "pad": agent.shift_pad,
            "channels_last": channels_last,
        }
    kwargs["optimizer_kwargs"] = {
        "betas": (agent.adam_beta1, agent.adam_beta2),
        "eps": agent.adam_eps,
    }
    # SB3 refuses timeout handling with optimize_memory_usage (its issue #934); see
    # AgentConfig.optimize_memory_usage.
    buffer_kwargs: dict[str, Any] = {"handle_timeout_termination": not agent.optimize_memory_usage}
    common: dict[str, Any] = {
        "exploration": agent.exploration,
        "exploration_decay": agent.eps_decay,
        "exploration_threshold_episodes": agent.eps_threshold_episodes,
        "learning_rate": agent.learning_rate,
        "buffer_size": agent.buffer_size,
        "learning_starts": agent.learning_starts,
        "batch_size": agent.batch_size,
        "gamma": agent.gamma,
        "train_freq": agent.train_freq,
        "gradient_steps": agent.gradient_steps,
        "optimize_memory_usage": agent.optimize_memory_usage,
        "target_update_interval": agent.target_update_interval,
        "exploration_fraction": agent.exploration_fraction,
        "exploration_initial_eps": agent.eps0,
        "exploration_final_eps": agent.eps_min,
        "max_grad_norm": agent.max_grad_norm,
        "n_steps": agent.n_steps,
        "seed": seed,
        "device": device,
        "verbose": verbose,
    }
    if demonstrations is not None and (agent.algorithm != "dqn" or agent.prioritized_replay):
        raise ValueError(
            "train.demonstrations keeps a teacher's transitions in DQN's replay buffer with "
            "DQfD's large-margin loss: it needs agent.algorithm dqn without "
            f"agent.prioritized_replay (got {agent.algorithm!r}, prioritized_replay "
            f"{agent.prioritized_replay})"
        )
    if agent.algorithm == "qrdqn":
        kwargs["n_quantiles"] = agent.n_quantiles
        return EpisodicEpsilonQRDQN(
            policy_name(model),
            env,
            replay_buffer_kwargs=buffer_kwargs,
            policy_kwargs=kwargs,
            **common,
        )
    buffer_class: type[PrioritizedReplayBuffer | DemonstrationReplayBuffer] | None = None
    if agent.prioritized_replay:
        buffer_class = PrioritizedReplayBuffer
        buffer_kwargs.update(
            n_steps=agent.n_steps, gamma=agent.gamma, alpha=agent.per_alpha, beta=agent.per_beta0
        )
    if demonstrations is not None:
        buffer_class = DemonstrationReplayBuffer
        buffer_kwargs.update(
            n_steps=agent.n_steps,
            gamma=agent.gamma,
            margin=demonstrations.margin,
            weight=demonstrations.weight,
        )
    return EpisodicEpsilonDQN(
        _dqn_policy(model, agent),
        env,
        double_q=agent.double_q,
        per_beta0=agent.per_beta0,
        replay_buffer_class=buffer_class,
        replay_buffer_kwargs=buffer_kwargs,
        policy_kwargs=kwargs,
        **common,
    )


def _dqn_policy(model: Model, agent: AgentConfig) -> str | type[DQNPolicy]:
    """Return the DQN policy of ``agent``'s options: SB3's alias, or a dueling / DrQ class.

    With ``random_shift`` the target network must shift its batches too (DrQ, K = M = 1), which
    SB3's own policies do not do: they keep the target in eval mode (cdr.agents.modules).
    """
    shifted = agent.augmentation == "random_shift"
    if agent.dueling:
        return DuelingDrQDQNPolicy if shifted else DuelingDQNPolicy
    return DrQDQNPolicy if shifted else policy_name(model)


# --- the best preset: the ablation's combination (cdr.study.ablation writes it) ---------------


class Departure(StrictModel):
    """One configuration: a model and the parameters in which it departs from the study's."""

    model: Model = Field(description="The network: cnn or mlp.")
    about: str = Field("", description="One line: what departs, and its source.")
    params: dict[str, Any] = Field(
        default_factory=dict,
        description="Overrides of params.yaml, nested like it (e.g. {agent: {double_q: true}}).",
    )

    @model_validator(mode="after")
    def _known_sections(self) -> Departure:
        allowed = {"env", "agent", "train"}
        unknown = sorted(set(self.params) - allowed)
        if unknown:
            raise ValueError(
                f"params may override {sorted(allowed)} only (the data and the test sets are "
                f"the study's), got {unknown}"
            )
        return self


def read_best(path: str | Path) -> Departure:
    """Return the ``best`` preset (written by :func:`cdr.study.ablation.select_best`), or refuse."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(
            f"the 'best' preset reads {path}, which does not exist: run the ablation's "
            "selection first (`dvc repro ablation/dvc.yaml:select`), or use another preset"
        )
    data = read_yaml(path, "best preset", "a mapping (model, about, params)")
    keys = {k: data[k] for k in ("model", "about", "params") if k in data}
    return validate(Departure, keys, source=str(path))


def best_params(params: Params, best_file: str | Path, model: str) -> Params:
    """Return ``params`` with the ``best`` preset's overrides; refuse another model.

    The preset's overrides are departures from the project's ``params.yaml`` (the ablation's
    base, which ``Params()``'s defaults equal). Where ``params`` itself departs from that base at
    a key the preset sets, the params' value is kept: a run of ``best`` plus one departure (an
    option of the ceiling study, ``train.observations.cnn: ssd_set`` over the preset's ``ssd``)
    flies its departure, not the preset's value. Elsewhere the preset's value is merged in. To
    fly the preset without one of its values, use the ``tuned`` preset with the params wanted.
    """
    best = read_best(best_file)
    if best.model != model:
        raise ConfigError(
            f"the 'best' preset in {best_file} is a {best.model} ({best.about}); "
            f"train it with --model {best.model}, not {model}"
        )
    data = params.model_dump(mode="json")
    mine, base = flatten(data), flatten(Params().model_dump(mode="json"))
    overrides = copy.deepcopy(best.params)
    for key, value in flatten(best.params).items():
        if key in mine and mine[key] != base.get(key):
            _log.info(
                "best preset: the params set %s to %r, the preset %r: the params' value is kept",
                key,
                mine[key],
                value,
            )
            _drop(overrides, key)
    return validate(Params, merge(data, overrides), source=str(best_file))


def _drop(data: dict[str, Any], dotted: str) -> None:
    """Remove one dotted key (``a.b``) from nested mappings; what holds it stays, if empty (a
    preset's empty mapping, ``{vertical: {}}``, still sets what :func:`merge` sets with it)."""
    *parents, leaf = dotted.split(".")
    for part in parents:
        data = data[part]
    del data[leaf]
