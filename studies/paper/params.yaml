# The paper-budget study (issue 13; README, "The paper-budget study"): the study's agents trained
# long enough for every claim of the paper to get a verdict. `dvc repro studies/paper/dvc.yaml`.
# This file states only what differs from the default profile; every other key is
# ../../params.yaml's (`extends`, resolved by cdr.common.config.load_params), except the run matrix,
# which dvc.yaml reads from here (DVC's vars do not follow `extends`).
extends: ../../params.yaml
profile: paper

train:
  models: [cnn, mlp]          # the run matrix (the default's models and intruder counts)
  intruders: [1, 2, 3, 4]
  seeds: [0, 1, 2, 3, 4]      # the paper profile's 5 seeds
  episodes: 2300              # per run: past claim 2's horizon (1.5 x 1,500 = 2,250 episodes)
  out_dir: studies/paper/runs/tuned
  models_dir: studies/paper/models/tuned

evaluate:
  test_scenarios: null        # all 1,000 scenarios of every test set
