# `demonstrations` (plan.yaml): the planner's episodes in the replay buffer with DQfD's
# large-margin loss on them (cdr.learn.demonstrations; docs/traffic.md). Before its first
# decision each run flies the planner on the first 500 scenarios of its own training split, in
# its own environment, observation (the SSD) and reward, and keeps every transition in its
# replay buffer for the whole run, beside its own; a batch draws uniformly over both. Every
# gradient step adds, on the batch's demonstrations, 1.0 x the large-margin loss (margin 0.8:
# the plan's numbers, Hester et al.'s) to the base's n-step TD loss. Before the first decision
# the network takes 1,500 gradient steps on the demonstrations alone (DQfD's pre-training; about
# the run's own 12,000 / 8 updates), the target network synced every 2,000 and at the end. The
# budget, exploration and everything else are the base's; the planner's cost is paid before the
# first decision, outside the budget, and the summary's `demonstrations` entry measures it.
# These numbers were fixed with the option's code, before any of its runs.
extends: ../params.yaml

train:
  demonstrations:
    teacher: planner
    scenarios: 500
    margin: 0.8
    weight: 1.0
    pretrain_updates: 1500
