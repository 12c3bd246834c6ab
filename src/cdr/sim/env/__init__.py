"""The conflict-resolution environment, its observation builders and its rendering."""

from cdr import ENV_ID
from cdr.sim.env.conflict_env import (
    ACTIONS_OF,
    OBSERVATION_MODES,
    REWARD_TERMS,
    TURN_DEG,
    Action,
    ConflictEnv,
    EpisodeAccounting,
    EpisodeAccounting3D,
    Traffic,
    action_index,
    intruder_tracks,
)

__all__ = [
    "ACTIONS_OF",
    "ENV_ID",
    "OBSERVATION_MODES",
    "REWARD_TERMS",
    "TURN_DEG",
    "Action",
    "ConflictEnv",
    "EpisodeAccounting",
    "EpisodeAccounting3D",
    "Traffic",
    "action_index",
    "intruder_tracks",
]
