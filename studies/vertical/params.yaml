# The vertical study (issue 24, part 4; docs/vertical.md, "The study"; its report:
# reports/vertical/README.md): what do altitude-corrective actions add? The study's 3-D world
# at docs/vertical.md's scale, the default profile's budget, on 3-D sets of its own. This file
# states only what differs from the default profile (`extends`: ../../params.yaml); each
# action set in params/ extends it and sets env.actions. plan.yaml holds the agents, the run
# matrix and the rules (committed before the runs); dvc.yaml reads the matrix from there.
extends: ../../params.yaml
profile: vertical

env:
  vertical: {}                # the 3-D world: VerticalConfig's defaults (docs/vertical.md, the scale)
  actions: heading            # the 2-D action set here; params/heading_altitude.yaml adds CLIMB, DESCEND

generate:                     # 3-D sets: each the 2-D set of its seed plus the vertical fields
  intruders: [1, 2, 3, 4]
  test_only_intruders: []     # the study tests on the counts it trains on
  out_dir: data/scenarios_3d

train:
  intruders: [1, 2, 3, 4]
  seeds: [0, 1, 2]
  torch_threads: 1            # one core per run: two runs side by side on 2 cores (as the
                              # readings study measured: 76 s for one 2-thread run, 73 s for two)

evaluate:
  test_scenarios: null        # all 1,000 scenarios of each test set
