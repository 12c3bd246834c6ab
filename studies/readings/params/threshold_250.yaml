# Reading `threshold_250` (plan.yaml): 250 pure-exploration episodes (about 5,000 steps)
# before the decay starts.
extends: ../params.yaml

agent:
  eps_threshold_episodes: 250
