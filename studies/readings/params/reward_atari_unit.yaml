# Reading `reward_atari_unit` (plan.yaml): the paper's reward terms only, at magnitudes within
# [-1, 1], the range of the Atari DQN's clipped rewards (Mnih et al. 2015) that the paper says
# it builds on: target +1, collision -1, out of bounds -1, proximity -(d_c - d)/d_c per
# intruder (weight 1), 0.01 per decision past the nominal flight time.
extends: ../params.yaml

env:
  reward:
    target: 1.0
    collision: -1.0
    out_of_bounds: -1.0
    proximity_weight: 1.0
    time_penalty: 0.01
    progress_weight: 0.0
    loss_of_separation: 0.0
