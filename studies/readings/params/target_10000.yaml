# Reading `target_10000` (plan.yaml): the target network copied every 10,000 steps (SB3's
# DQN default and Mnih et al. 2015's), against the study's 1,000 (rl-baselines3-zoo Atari).
extends: ../params.yaml

agent:
  target_update_interval: 10000
