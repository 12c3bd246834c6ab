# The rule next_best's combined run (studies/ceiling/plan.yaml, option `combined`):
# written by `cdr ceiling select` from the options' tests. Generated; do not edit.
# Improving options, by gain in score over the base: long +0.0318, attention +0.0166, demonstrations +0.0107, curriculum +0.0037.
# Combined, the larger gain first: long + attention + demonstrations + curriculum. Left out: none.
extends: ../params.yaml
train:
  timesteps:
    cnn: 48000
  observations:
    cnn: ssd_set
  demonstrations:
    teacher: planner
    scenarios: 500
    margin: 0.8
    weight: 1.0
    pretrain_updates: 1500
  intruders:
  - 8
  curriculum:
  - 1
  - 2
  - 3
  - 4
  - 6
  - 8
generate:
  intruders:
  - 1
  - 2
  - 3
  - 4
  - 6
  - 8
  test_only_intruders: []
  out_dir: data/scenarios_curriculum
