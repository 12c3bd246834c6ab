# `pretrain` (plan.yaml): behaviour-cloning pre-training on the planner's episodes, then DQN
# (cdr.learn.pretrain; docs/traffic.md). Before its first decision each run flies the planner
# on the first 500 scenarios of its own training split, in its own environment and observation
# (the SSD), and fits its Q-network to the planner's decisions as a classifier (cross-entropy on
# the Q-values, 10 passes, mini-batches of 64, a fresh Adam at 0.001), then sets the target
# network to it. The DQN that follows is the base's: the same budget of decisions, exploration
# schedule and replay buffer (the demonstrations are not in it). The planner's cost is paid
# before the first decision, outside the budget; the summary's `pretrain` entry measures it.
# These numbers were fixed with the option's code, before any of its runs.
extends: ../params.yaml

train:
  pretrain:
    teacher: planner
    scenarios: 500
    epochs: 10
    batch_size: 64
    learning_rate: 0.001
