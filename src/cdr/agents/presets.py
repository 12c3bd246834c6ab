"""Every DQN hyperparameter as a typed config, the ``paper`` and ``tuned`` presets, and the model.

``AgentConfig()``'s defaults are the ``paper`` preset: Table 1 of the paper where it gives a
value, and otherwise a default whose source the field's description states (SB3's DQN, the
rl-baselines3-zoo Atari DQN in ``hyperparams/dqn.yml``, or this study's choice with its reason).
Table 1's values are kept even where they train badly (a learning rate of 0.025 is two orders of
magnitude above the usual Adam rates for DQN): reproducing them is the point, and how they
behave is a finding, not a bug to fix here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import yaml
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.type_aliases import GymEnv

from cdr.agents.dqn import EpisodicEpsilonDQN
from cdr.agents.networks import MODELS, Model, policy_kwargs, policy_name
from cdr.config import AgentConfig, ConfigError, validate

PresetName = Literal["paper", "tuned"]
PRESETS: tuple[PresetName, ...] = ("paper", "tuned")


def _read_tuned(model: Model, tuned_path: Path) -> dict[str, Any]:
    if not tuned_path.is_file():
        raise ConfigError(
            f"the 'tuned' preset reads {tuned_path}, which does not exist: run `cdr tune` "
            "(or `dvc repro tune`) first, or use the 'paper' preset"
        )
    try:
        data = yaml.safe_load(tuned_path.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{tuned_path} is not valid YAML: {err}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{tuned_path} must hold a mapping of AgentConfig fields, got {type(data).__name__}"
        )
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
    if name == "tuned":
        path = Path(tuned_path)
        data.update(_read_tuned(model, path))
        source = f"agent parameters (tuned preset from {path})"
    return validate(AgentConfig, data, source=source)


def build_model(
    model: Model,
    env: GymEnv,
    agent: AgentConfig,
    seed: int,
    device: str = "cpu",
    verbose: int = 0,
) -> EpisodicEpsilonDQN:
    """Return an untrained DQN of ``model`` (``"cnn"`` or ``"mlp"``) on ``env`` set up by ``agent``.

    ``cnn`` needs the image observation (``uint8`` ``(frames, H, W)``); ``mlp`` takes any Box,
    normally the positions observation. ``seed`` seeds SB3 (Python, numpy, torch, the action
    space and the environment).
    """
    kwargs = policy_kwargs(model)
    space = env.observation_space
    if model == "cnn" and not is_image_space(space):
        raise ValueError(
            f"model 'cnn' needs an image observation (uint8 Box of shape (frames, H, W)), "
            f"got {space}; use observation='image'"
        )
    if model == "mlp" and not isinstance(space, spaces.Box):
        raise ValueError(f"model 'mlp' needs a Box observation, got {space}")
    kwargs["optimizer_kwargs"] = {
        "betas": (agent.adam_beta1, agent.adam_beta2),
        "eps": agent.adam_eps,
    }
    return EpisodicEpsilonDQN(
        policy_name(model),
        env,
        exploration=agent.exploration,
        exploration_decay=agent.eps_decay,
        exploration_threshold_episodes=agent.eps_threshold_episodes,
        learning_rate=agent.learning_rate,
        buffer_size=agent.buffer_size,
        learning_starts=agent.learning_starts,
        batch_size=agent.batch_size,
        gamma=agent.gamma,
        train_freq=agent.train_freq,
        gradient_steps=agent.gradient_steps,
        optimize_memory_usage=agent.optimize_memory_usage,
        # SB3 refuses the two together (its issue #934); see AgentConfig.optimize_memory_usage.
        replay_buffer_kwargs={"handle_timeout_termination": not agent.optimize_memory_usage},
        target_update_interval=agent.target_update_interval,
        exploration_fraction=agent.exploration_fraction,
        exploration_initial_eps=agent.eps0,
        exploration_final_eps=agent.eps_min,
        max_grad_norm=agent.max_grad_norm,
        n_steps=agent.n_steps,
        policy_kwargs=kwargs,
        seed=seed,
        device=device,
        verbose=verbose,
    )
