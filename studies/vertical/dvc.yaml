# The vertical study (issue 24, part 4): what altitude-corrective actions add, in the 3-D world
# of docs/vertical.md. `cdr repro studies/vertical/dvc.yaml` (or `dvc repro`); the report is
# reports/vertical/README.md. plan.yaml holds the agents, the action sets, the rules (committed
# before the runs) and the matrices that the stages below iterate over; params.yaml is the
# study's 3-D world over the default profile, params/<action set>.yaml its two action sets.
#
# Paths are relative to this folder; every command runs from the repository root (`cd ../..`).
# Deps are every module a command imports (tests/test_dvc_stages.py; tools/stage_deps.py
# writes them). The 3-D sets are the study's own (data/scenarios_3d): each the 2-D set of its
# seed plus the vertical fields, so no stage of the other pipelines reads them. Models go to
# DVC's cache; curves, metrics and the report go to git.
vars:
  - plan.yaml:runs,baseline_runs

stages:
  generate:
    cmd: cd ../.. && cdr generate --params studies/vertical/params.yaml
    deps:
      - ../../src/cdr/__init__.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/generate.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common/__init__.py
      - ../../src/cdr/common/atomic.py
      - ../../src/cdr/common/config.py
      - ../../src/cdr/common/names.py
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/geometry.py
      - ../../src/cdr/sim/mvp.py
      - ../../src/cdr/sim/scenarios.py
      - ../../src/cdr/sim/scenarios_3d.py
      - ../../src/cdr/sim/traffic.py
      - ../../src/cdr/sim/vertical.py
    params:
      - ../../params.yaml:
          - env
          - scenarios
          - scenarios_3d
          - generate
      - params.yaml:
    outs:
      - ../../data/scenarios_3d

  train:
    foreach: ${runs}
    do:
      cmd: >-
        cd ../.. && cdr train --model cnn --preset ${item.preset} --intruders ${item.intruders}
        --seed ${item.seed}
        --out studies/vertical/runs/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}
        --models-out studies/vertical/models/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}
        --params studies/vertical/params/${item.actions}.yaml
      deps:
        - ../../data/scenarios_3d/train_${item.intruders}.parquet
        - ../../data/scenarios_3d/val_${item.intruders}.parquet
        - ../../reports/tuned/cnn.yaml
        - ../../reports/ablation/best.yaml
        - ../../src/cdr/__init__.py
        - ../../src/cdr/agents
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/train.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/curriculum.py
        - ../../src/cdr/learn/demonstrations.py
        - ../../src/cdr/learn/evaluation.py
        - ../../src/cdr/learn/pretrain.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/learn/training.py
        - ../../src/cdr/outputs/__init__.py
        - ../../src/cdr/outputs/records.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/baselines.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
      params:
        - ../../params.yaml:
            - env
            - agent
            - tune.best_params_dir
            - train
        - params.yaml:
        - params/${item.actions}.yaml:
      outs:
        - models/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/model_best.zip
        - models/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/model_last.zip
        - models/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/run.json
        - runs/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/evaluations.csv:
            cache: false
        - runs/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/run.json:
            cache: false
        - runs/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/episodes.csv:
            cache: false
      metrics:
        - runs/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/summary.json:
            cache: false

  evaluate:
    foreach: ${runs}
    do:
      cmd: >-
        cd ../.. && cdr evaluate --policy cnn
        --model studies/vertical/models/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/model_best.zip
        --scenarios data/scenarios_3d/test_${item.intruders}.parquet
        --out reports/vertical/metrics/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/test_${item.intruders}.json
        --trajectory reports/vertical/trajectories/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/test_${item.intruders}.json
        --params studies/vertical/params/${item.actions}.yaml
      deps:
        - ../../data/scenarios_3d/test_${item.intruders}.parquet
        - models/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/model_best.zip
        - models/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}/run.json
        - ../../src/cdr/__init__.py
        - ../../src/cdr/agents/__init__.py
        - ../../src/cdr/agents/dqn.py
        - ../../src/cdr/agents/exploration.py
        - ../../src/cdr/agents/modules.py
        - ../../src/cdr/agents/networks.py
        - ../../src/cdr/agents/presets.py
        - ../../src/cdr/agents/replay.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/evaluate.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common/__init__.py
        - ../../src/cdr/common/atomic.py
        - ../../src/cdr/common/config.py
        - ../../src/cdr/common/names.py
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/evaluation.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/outputs/__init__.py
        - ../../src/cdr/outputs/records.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/baselines.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
      params:
        - ../../params.yaml:
            - env
            - evaluate
        - params.yaml:
        - params/${item.actions}.yaml:
      outs:
        - ../../reports/vertical/trajectories/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}:
            cache: false
      metrics:
        - ../../reports/vertical/metrics/${item.agent}/${item.actions}/cnn_${item.intruders}_s${item.seed}:
            cache: false

  baselines:
    foreach: ${baseline_runs}
    do:
      cmd: >-
        cd ../.. && cdr evaluate --policy ${item.policy}
        --all-tests reports/vertical/metrics/baselines/${item.actions}/${item.policy}
        --trajectories-dir reports/vertical/trajectories/baselines/${item.actions}/${item.policy}
        --params studies/vertical/params/${item.actions}.yaml
      deps:
        - ../../data/scenarios_3d
        - ../../src/cdr/__init__.py
        - ../../src/cdr/agents/__init__.py
        - ../../src/cdr/agents/dqn.py
        - ../../src/cdr/agents/exploration.py
        - ../../src/cdr/agents/modules.py
        - ../../src/cdr/agents/networks.py
        - ../../src/cdr/agents/presets.py
        - ../../src/cdr/agents/replay.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/evaluate.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common/__init__.py
        - ../../src/cdr/common/atomic.py
        - ../../src/cdr/common/config.py
        - ../../src/cdr/common/names.py
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/evaluation.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/outputs/__init__.py
        - ../../src/cdr/outputs/records.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/baselines.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
      params:
        - ../../params.yaml:
            - env
            - evaluate
        - params.yaml:
        - params/${item.actions}.yaml:
      outs:
        - ../../reports/vertical/trajectories/baselines/${item.actions}/${item.policy}:
            cache: false
      metrics:
        - ../../reports/vertical/metrics/baselines/${item.actions}/${item.policy}:
            cache: false

  # The trajectories with a side view, and the agents' GIFs, from the recorded test episodes.
  figures:
    cmd: >-
      cd ../.. && cdr vertical figures --plan studies/vertical/plan.yaml
      --trajectories reports/vertical/trajectories --out reports/vertical/figures
    deps:
      - plan.yaml
      - params.yaml
      - ../../reports/vertical/trajectories
      - ../../src/cdr/__init__.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/vertical/__init__.py
      - ../../src/cdr/cli/commands/vertical/figures.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common
      - ../../src/cdr/outputs
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/baselines.py
      - ../../src/cdr/sim/env
      - ../../src/cdr/sim/geometry.py
      - ../../src/cdr/sim/mvp.py
      - ../../src/cdr/sim/scenarios.py
      - ../../src/cdr/sim/scenarios_3d.py
      - ../../src/cdr/sim/traffic.py
      - ../../src/cdr/sim/vertical.py
      - ../../src/cdr/study/__init__.py
      - ../../src/cdr/study/plan.py
      - ../../src/cdr/study/plots.py
      - ../../src/cdr/study/vertical.py
      - ../../src/cdr/study/vertical_figures.py
    outs:
      - ../../reports/vertical/figures:
          cache: false

  # The report: the plan's rules applied to whatever runs have finished (a run not finished
  # shows as "not run").
  report:
    cmd: >-
      cd ../.. && cdr vertical report --plan studies/vertical/plan.yaml
      --out reports/vertical/README.md
    deps:
      - plan.yaml
      - params
      - params.yaml
      - runs
      - ../../reports/vertical/metrics
      - ../../reports/vertical/figures
      - ../../src/cdr/__init__.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/vertical/__init__.py
      - ../../src/cdr/cli/commands/vertical/report.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common
      - ../../src/cdr/learn/__init__.py
      - ../../src/cdr/learn/tracking.py
      - ../../src/cdr/outputs
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/baselines.py
      - ../../src/cdr/sim/env
      - ../../src/cdr/sim/geometry.py
      - ../../src/cdr/sim/mvp.py
      - ../../src/cdr/sim/scenarios.py
      - ../../src/cdr/sim/scenarios_3d.py
      - ../../src/cdr/sim/traffic.py
      - ../../src/cdr/sim/vertical.py
      - ../../src/cdr/study/__init__.py
      - ../../src/cdr/study/plan.py
      - ../../src/cdr/study/report/__init__.py
      - ../../src/cdr/study/report/claims.py
      - ../../src/cdr/study/report/plans.py
      - ../../src/cdr/study/report/render.py
      - ../../src/cdr/study/report/stability.py
      - ../../src/cdr/study/report/text.py
      - ../../src/cdr/study/report/vertical.py
      - ../../src/cdr/study/vertical.py
    outs:
      - ../../reports/vertical/README.md:
          cache: false
