"""Reproducibility study of deep reinforcement learning for airborne conflict resolution.

Importing ``cdr`` registers the Gymnasium environment ``cdr/ConflictResolution-v0``.
"""

import gymnasium as gym

__version__ = "0.1.0"

ENV_ID = "cdr/ConflictResolution-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="cdr.sim.env.conflict_env:ConflictEnv")
