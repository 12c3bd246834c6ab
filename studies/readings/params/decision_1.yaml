# Reading `decision_1` (plan.yaml): one decision per simulation step (per frame), against the
# study's 8. About 8 times the steps per episode; the 50,000-transition replay buffer binds here
# (about 300,000 transitions per run).
extends: ../params.yaml

env:
  world:
    steps_per_action: 1
