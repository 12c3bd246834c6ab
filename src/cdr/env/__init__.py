"""The conflict-resolution environment, its observation builders and its rendering."""

from cdr import ENV_ID
from cdr.env.conflict_env import (
    OBSERVATION_MODES,
    REWARD_TERMS,
    ConflictEnv,
    EpisodeAccounting,
    Traffic,
)

__all__ = [
    "ENV_ID",
    "OBSERVATION_MODES",
    "REWARD_TERMS",
    "ConflictEnv",
    "EpisodeAccounting",
    "Traffic",
]
