# `dense` (plan.yaml): training denser than testing, on 8 intruders. The 8-intruder training and
# validation sets are this option's own (stage generate_dense; data/scenarios_dense), drawn as
# every set is, from their split's seed for 8 intruders; the runs are tested on the default
# pipeline's test sets at every count.
extends: ../params.yaml

generate:
  intruders: [8]
  test_only_intruders: []
  out_dir: data/scenarios_dense

train:
  intruders: [8]
