# Reading `reward_paper_terms` (plan.yaml): the paper's reward terms only, at the study's
# magnitudes: no progress shaping and no loss-of-separation penalty.
extends: ../params.yaml

env:
  reward:
    progress_weight: 0.0
    loss_of_separation: 0.0
