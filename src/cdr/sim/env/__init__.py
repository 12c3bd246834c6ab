"""The conflict-resolution environment, its observation builders and its rendering."""

from cdr import ENV_ID
from cdr.sim.env.conflict_env import (
    OBSERVATION_MODES,
    REWARD_TERMS,
    TURN_DEG,
    Action,
    ConflictEnv,
    EpisodeAccounting,
    Traffic,
    intruder_tracks,
)

__all__ = [
    "ENV_ID",
    "OBSERVATION_MODES",
    "REWARD_TERMS",
    "TURN_DEG",
    "Action",
    "ConflictEnv",
    "EpisodeAccounting",
    "Traffic",
    "intruder_tracks",
]
