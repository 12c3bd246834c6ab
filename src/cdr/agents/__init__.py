"""DQN agents: the paper's CNN and the MLP baseline, the epsilon schedules, the presets."""

from cdr.agents.dqn import EpisodicEpsilonDQN, load_model
from cdr.agents.exploration import (
    EXPLORATION_KINDS,
    PaperEpsilonSchedule,
    linear_schedule,
    paper_epsilon,
)
from cdr.agents.networks import MODELS, policy_kwargs, policy_name
from cdr.agents.presets import PRESETS, AgentConfig, build_model, load_preset

__all__ = [
    "EXPLORATION_KINDS",
    "MODELS",
    "PRESETS",
    "AgentConfig",
    "EpisodicEpsilonDQN",
    "PaperEpsilonSchedule",
    "build_model",
    "linear_schedule",
    "load_model",
    "load_preset",
    "paper_epsilon",
    "policy_kwargs",
    "policy_name",
]
