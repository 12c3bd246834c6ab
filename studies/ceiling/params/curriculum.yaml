# `curriculum` (plan.yaml): a curriculum over intruder counts, 1, 2, 3, 4, 6 and 8 in six equal
# parts of the base's budget (cdr.learn.curriculum: 2,000 decisions each of the 12,000), moving
# on at the first episode start after each part's end. Each count's training set is this
# option's own folder (stage generate_curriculum; data/scenarios_curriculum), drawn as every
# set is, from its split's seed for that count: its 1-4 sets are the default pipeline's, byte
# for byte. A run is named, validated (the 8-intruder validation set picks its best model) and
# tested as an 8-intruder run, on every test set.
extends: ../params.yaml

generate:
  intruders: [1, 2, 3, 4, 6, 8]
  test_only_intruders: []
  out_dir: data/scenarios_curriculum

train:
  intruders: [8]
  curriculum: [1, 2, 3, 4, 6, 8]
