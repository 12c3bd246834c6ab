# The ablation's `best` preset (reports/ablation/best.yaml) at the paper's budget, with 1 and 4
# intruders, 3 seeds. `best` is a combination for one model: train.models must be that model
# (cdr train refuses the other).
extends: params.yaml

train:
  models: [cnn]
  preset: best
  intruders: [1, 4]
  seeds: [0, 1, 2]
  out_dir: studies/paper/runs/best
  models_dir: studies/paper/models/best
