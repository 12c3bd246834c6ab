# The rule next_best's combined run (studies/ceiling/plan.yaml, option `combined`):
# written by `cdr ceiling select` from the options' tests. Generated; do not edit.
# Improving options, by gain in score over the base: long +0.0318, demonstrations +0.0107, curriculum +0.0037, attention +0.0032.
# Combined, the larger gain first: long + demonstrations + curriculum + attention. Left out: none.
extends: ../params.yaml
train:
  timesteps:
    cnn: 48000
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
  observations:
    cnn: ssd_set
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
