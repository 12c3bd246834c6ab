# The paper's own agent at the paper's budget: Table 1's hyperparameters (the `paper` preset)
# with one intruder, 3 seeds. Extends this study's params.yaml (2,300 episodes per run, the
# whole test sets).
extends: params.yaml

train:
  preset: paper
  intruders: [1]
  seeds: [0, 1, 2]
  out_dir: studies/paper/runs/table1
  models_dir: studies/paper/models/table1
