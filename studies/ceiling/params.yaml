# The ceiling ablation (issue 25, parts 2 and 3; docs/traffic.md, "The ceiling ablation"; its
# rules and matrices: plan.yaml). What every arm shares, over the default profile (`extends`):
# the ablation's `best` (the train stages pass --preset best), the default budget, and tests on
# all 1,000 scenarios of each set. Each arm's own file, params/<arm>.yaml, extends this one and
# states only its departure (params/base.yaml: none).
extends: ../../params.yaml
profile: ceiling

train:
  models: [cnn]               # every arm is the CNN-DQN of `best`
  seeds: [0, 1, 2]
  torch_threads: 1            # one core per run: two runs side by side on 2 cores (as the
                              # readings study measured: 76 s for one 2-thread run, 73 s for two)

evaluate:
  test_scenarios: null        # all 1,000 scenarios of each test set (plan.yaml, test.scenarios)
