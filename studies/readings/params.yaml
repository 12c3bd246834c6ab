# The readings study (issue 23; README, "Is it the paper or our reading?"): the base of every
# reading. The paper's own agent, Table 1's hyperparameters (the `paper` preset) on the study's
# environment, at the paper study's budget (2,300 episodes per run). It extends the paper
# study's Table 1 group (../paper/table1.yaml -> ../paper/params.yaml -> ../../params.yaml)
# and states only what differs. Each reading in params/ extends this file and departs from it
# in one way; plan.yaml says which, and why.
extends: ../paper/table1.yaml
profile: readings

train:
  models: [cnn, mlp]
  intruders: [1]
  seeds: [0, 1]               # the screen's seeds (plan.yaml); the confirm adds 2-4
  torch_threads: 1            # one core per run: two runs side by side on 2 cores (README, the
                              # measured 76 s for one 2-thread run against 73 s for two 1-thread)
  out_dir: studies/readings/runs/base
  models_dir: studies/readings/models/base
