# Reading `threshold_0` (plan.yaml): no pure-exploration episodes; the decay starts with the
# first episode (the study's 50 matched learning_starts).
extends: ../params.yaml

agent:
  eps_threshold_episodes: 0
