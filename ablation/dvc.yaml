# The ablation of issue 12, apart from the default study so that `make repro` keeps its hour:
# `dvc repro ablation/dvc.yaml` (README, "The ablation"). Paths here are relative to ablation/;
# every command runs from the repository root (`cd ..`: a `wdir: ..` would put these stages
# among the root's, so that `dvc repro` there would run them too) and reads params.yaml there
# extended by ablation/params.yaml. As in the root's dvc.yaml, a stage's deps are every project
# module that its command imports (tests/test_dvc_stages.py derives them from the code and fails
# on a missing one), so that a change to code it does not run (another study's report, say)
# leaves hours of results fresh. Models go to DVC's cache; curves, metrics, the best preset and
# the report are committed to git (cache: false).
vars:
  - params.yaml               # this folder's: the configurations

stages:
  train:
    foreach: ${configs}
    do:
      cmd: cd .. && cdr ablation train --config ${key}
      deps:
        - ../data/scenarios
        - ../reports/tuned/${item.model}.yaml
        - ../src/cdr/__init__.py
        - ../src/cdr/agents
        - ../src/cdr/cli/__init__.py
        - ../src/cdr/cli/app.py
        - ../src/cdr/cli/commands/__init__.py
        - ../src/cdr/cli/commands/ablation/__init__.py
        - ../src/cdr/cli/commands/ablation/train.py
        - ../src/cdr/cli/common.py
        - ../src/cdr/common
        - ../src/cdr/learn/__init__.py
        - ../src/cdr/learn/curriculum.py
        - ../src/cdr/learn/demonstrations.py
        - ../src/cdr/learn/evaluation.py
        - ../src/cdr/learn/pretrain.py
        - ../src/cdr/learn/tracking.py
        - ../src/cdr/learn/training.py
        - ../src/cdr/outputs
        - ../src/cdr/sim/__init__.py
        - ../src/cdr/sim/baselines.py
        - ../src/cdr/sim/env
        - ../src/cdr/sim/geometry.py
        - ../src/cdr/sim/mvp.py
        - ../src/cdr/sim/scenarios.py
        - ../src/cdr/sim/scenarios_3d.py
        - ../src/cdr/sim/traffic.py
        - ../src/cdr/sim/vertical.py
        - ../src/cdr/study/__init__.py
        - ../src/cdr/study/ablation.py
        - ../src/cdr/study/plan.py
      params:
        - ../params.yaml:
            - env
            - scenarios
            - agent
            - train
            - generate.out_dir
            - tune.best_params_dir
        - params.yaml:
            - configs.${key}
            - intruders
            - seeds
            - preset
            - runs_dir
            - models_dir
      outs:
        - runs/configs/${key}:
            cache: false
        - models/configs/${key}

  evaluate:
    foreach: ${configs}
    do:
      cmd: cd .. && cdr ablation evaluate --config ${key}
      deps:
        - ../data/scenarios
        - models/configs/${key}
        - ../src/cdr/__init__.py
        - ../src/cdr/agents
        - ../src/cdr/cli/__init__.py
        - ../src/cdr/cli/app.py
        - ../src/cdr/cli/commands/__init__.py
        - ../src/cdr/cli/commands/ablation/__init__.py
        - ../src/cdr/cli/commands/ablation/evaluate.py
        - ../src/cdr/cli/common.py
        - ../src/cdr/common
        - ../src/cdr/learn/__init__.py
        - ../src/cdr/learn/curriculum.py
        - ../src/cdr/learn/demonstrations.py
        - ../src/cdr/learn/evaluation.py
        - ../src/cdr/learn/pretrain.py
        - ../src/cdr/learn/tracking.py
        - ../src/cdr/learn/training.py
        - ../src/cdr/outputs
        - ../src/cdr/sim/__init__.py
        - ../src/cdr/sim/baselines.py
        - ../src/cdr/sim/env
        - ../src/cdr/sim/geometry.py
        - ../src/cdr/sim/mvp.py
        - ../src/cdr/sim/scenarios.py
        - ../src/cdr/sim/scenarios_3d.py
        - ../src/cdr/sim/traffic.py
        - ../src/cdr/sim/vertical.py
        - ../src/cdr/study/__init__.py
        - ../src/cdr/study/ablation.py
        - ../src/cdr/study/plan.py
      params:
        - ../params.yaml:
            - env
            - scenarios
            - evaluate
            - generate.out_dir
        - params.yaml:
            - configs.${key}
            - intruders
            - seeds
            - test_scenarios
            - reports_dir
      outs:
        - ../reports/ablation/metrics/configs/${key}:
            cache: false

  baselines:
    cmd: cd .. && cdr ablation baselines
    deps:
      - ../data/scenarios
      - ../src/cdr/__init__.py
      - ../src/cdr/agents
      - ../src/cdr/cli/__init__.py
      - ../src/cdr/cli/app.py
      - ../src/cdr/cli/commands/__init__.py
      - ../src/cdr/cli/commands/ablation/__init__.py
      - ../src/cdr/cli/commands/ablation/baselines.py
      - ../src/cdr/cli/common.py
      - ../src/cdr/common
      - ../src/cdr/learn/__init__.py
      - ../src/cdr/learn/curriculum.py
      - ../src/cdr/learn/demonstrations.py
      - ../src/cdr/learn/evaluation.py
      - ../src/cdr/learn/pretrain.py
      - ../src/cdr/learn/tracking.py
      - ../src/cdr/learn/training.py
      - ../src/cdr/outputs
      - ../src/cdr/sim/__init__.py
      - ../src/cdr/sim/baselines.py
      - ../src/cdr/sim/env
      - ../src/cdr/sim/geometry.py
      - ../src/cdr/sim/mvp.py
      - ../src/cdr/sim/scenarios.py
      - ../src/cdr/sim/scenarios_3d.py
      - ../src/cdr/sim/traffic.py
      - ../src/cdr/sim/vertical.py
      - ../src/cdr/study/__init__.py
      - ../src/cdr/study/ablation.py
      - ../src/cdr/study/plan.py
    params:
      - ../params.yaml:
          - env
          - scenarios
          - evaluate
          - generate.out_dir
      - params.yaml:
          - baselines
          - intruders
          - best
          - test_scenarios
          - reports_dir
    outs:
      - ../reports/ablation/baselines:
          cache: false

  select:
    cmd: cd .. && cdr ablation select
    deps:
      - runs/configs
      - ../reports/ablation/metrics/configs
      - ../src/cdr/__init__.py
      - ../src/cdr/agents
      - ../src/cdr/cli/__init__.py
      - ../src/cdr/cli/app.py
      - ../src/cdr/cli/commands/__init__.py
      - ../src/cdr/cli/commands/ablation/__init__.py
      - ../src/cdr/cli/commands/ablation/select.py
      - ../src/cdr/cli/common.py
      - ../src/cdr/common
      - ../src/cdr/learn/__init__.py
      - ../src/cdr/learn/curriculum.py
      - ../src/cdr/learn/demonstrations.py
      - ../src/cdr/learn/evaluation.py
      - ../src/cdr/learn/pretrain.py
      - ../src/cdr/learn/tracking.py
      - ../src/cdr/learn/training.py
      - ../src/cdr/outputs
      - ../src/cdr/sim/__init__.py
      - ../src/cdr/sim/baselines.py
      - ../src/cdr/sim/env
      - ../src/cdr/sim/geometry.py
      - ../src/cdr/sim/mvp.py
      - ../src/cdr/sim/scenarios.py
      - ../src/cdr/sim/scenarios_3d.py
      - ../src/cdr/sim/traffic.py
      - ../src/cdr/sim/vertical.py
      - ../src/cdr/study/__init__.py
      - ../src/cdr/study/ablation.py
      - ../src/cdr/study/plan.py
    params:
      - ../params.yaml:
          - train.rolling_window
          - tune.tie_break_weight
      - params.yaml:
          - configs
          - bases
          - intruders
          - seeds
    outs:
      - ../reports/ablation/best.yaml:
          cache: false

  train_best:
    cmd: cd .. && cdr ablation train --config best
    deps:
      - ../data/scenarios
      - ../reports/tuned
      - ../reports/ablation/best.yaml
      - ../src/cdr/__init__.py
      - ../src/cdr/agents
      - ../src/cdr/cli/__init__.py
      - ../src/cdr/cli/app.py
      - ../src/cdr/cli/commands/__init__.py
      - ../src/cdr/cli/commands/ablation/__init__.py
      - ../src/cdr/cli/commands/ablation/train.py
      - ../src/cdr/cli/common.py
      - ../src/cdr/common
      - ../src/cdr/learn/__init__.py
      - ../src/cdr/learn/curriculum.py
      - ../src/cdr/learn/demonstrations.py
      - ../src/cdr/learn/evaluation.py
      - ../src/cdr/learn/pretrain.py
      - ../src/cdr/learn/tracking.py
      - ../src/cdr/learn/training.py
      - ../src/cdr/outputs
      - ../src/cdr/sim/__init__.py
      - ../src/cdr/sim/baselines.py
      - ../src/cdr/sim/env
      - ../src/cdr/sim/geometry.py
      - ../src/cdr/sim/mvp.py
      - ../src/cdr/sim/scenarios.py
      - ../src/cdr/sim/scenarios_3d.py
      - ../src/cdr/sim/traffic.py
      - ../src/cdr/sim/vertical.py
      - ../src/cdr/study/__init__.py
      - ../src/cdr/study/ablation.py
      - ../src/cdr/study/plan.py
    params:
      - ../params.yaml:
          - env
          - scenarios
          - agent
          - train
          - generate.out_dir
          - tune.best_params_dir
      - params.yaml:
          - best
          - seeds
          - preset
          - runs_dir
          - models_dir
    outs:
      - runs/best:
          cache: false
      - models/best

  evaluate_best:
    cmd: cd .. && cdr ablation evaluate --config best
    deps:
      - ../data/scenarios
      - ../reports/ablation/best.yaml
      - models/best
      - ../src/cdr/__init__.py
      - ../src/cdr/agents
      - ../src/cdr/cli/__init__.py
      - ../src/cdr/cli/app.py
      - ../src/cdr/cli/commands/__init__.py
      - ../src/cdr/cli/commands/ablation/__init__.py
      - ../src/cdr/cli/commands/ablation/evaluate.py
      - ../src/cdr/cli/common.py
      - ../src/cdr/common
      - ../src/cdr/learn/__init__.py
      - ../src/cdr/learn/curriculum.py
      - ../src/cdr/learn/demonstrations.py
      - ../src/cdr/learn/evaluation.py
      - ../src/cdr/learn/pretrain.py
      - ../src/cdr/learn/tracking.py
      - ../src/cdr/learn/training.py
      - ../src/cdr/outputs
      - ../src/cdr/sim/__init__.py
      - ../src/cdr/sim/baselines.py
      - ../src/cdr/sim/env
      - ../src/cdr/sim/geometry.py
      - ../src/cdr/sim/mvp.py
      - ../src/cdr/sim/scenarios.py
      - ../src/cdr/sim/scenarios_3d.py
      - ../src/cdr/sim/traffic.py
      - ../src/cdr/sim/vertical.py
      - ../src/cdr/study/__init__.py
      - ../src/cdr/study/ablation.py
      - ../src/cdr/study/plan.py
    params:
      - ../params.yaml:
          - env
          - scenarios
          - evaluate
          - generate.out_dir
      - params.yaml:
          - best
          - seeds
          - test_scenarios
          - reports_dir
    outs:
      - ../reports/ablation/metrics/best:
          cache: false
      - ../reports/ablation/episodes/best:
          cache: false

  report:
    cmd: cd .. && cdr ablation report
    deps:
      - runs
      - ../reports/ablation/metrics
      - ../reports/ablation/baselines
      - ../reports/ablation/episodes
      - ../reports/ablation/best.yaml
      - ../src/cdr/__init__.py
      - ../src/cdr/agents
      - ../src/cdr/cli/__init__.py
      - ../src/cdr/cli/app.py
      - ../src/cdr/cli/commands/__init__.py
      - ../src/cdr/cli/commands/ablation/__init__.py
      - ../src/cdr/cli/commands/ablation/report.py
      - ../src/cdr/cli/common.py
      - ../src/cdr/common
      - ../src/cdr/learn/__init__.py
      - ../src/cdr/learn/curriculum.py
      - ../src/cdr/learn/demonstrations.py
      - ../src/cdr/learn/evaluation.py
      - ../src/cdr/learn/pretrain.py
      - ../src/cdr/learn/tracking.py
      - ../src/cdr/learn/training.py
      - ../src/cdr/outputs
      - ../src/cdr/sim/__init__.py
      - ../src/cdr/sim/baselines.py
      - ../src/cdr/sim/env
      - ../src/cdr/sim/geometry.py
      - ../src/cdr/sim/mvp.py
      - ../src/cdr/sim/scenarios.py
      - ../src/cdr/sim/scenarios_3d.py
      - ../src/cdr/sim/traffic.py
      - ../src/cdr/sim/vertical.py
      - ../src/cdr/study/__init__.py
      - ../src/cdr/study/ablation.py
      - ../src/cdr/study/plan.py
      - ../src/cdr/study/plots.py
      - ../src/cdr/study/report/__init__.py
      - ../src/cdr/study/report/ablation.py
      - ../src/cdr/study/report/claims.py
      - ../src/cdr/study/report/render.py
      - ../src/cdr/study/report/stability.py
      - ../src/cdr/study/report/text.py
    params:
      - ../params.yaml:
          - train.timesteps
          - train.rolling_window
          - generate.splits
      - params.yaml:
    outs:
      - ../reports/ablation/README.md:
          cache: false
      - ../reports/ablation/summary.json:
          cache: false
      - ../reports/ablation/learning_curves.png:
          cache: false
