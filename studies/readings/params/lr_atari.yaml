# Reading `lr_atari` (plan.yaml): Table 1's 0.025 read as a misprint of the Atari DQN's
# 0.00025 (Mnih et al. 2015; rl-baselines3-zoo's Atari DQN uses 1e-4).
extends: ../params.yaml

agent:
  learning_rate: 0.00025
