# The paper-budget study (issue 13): the study's agents at the paper's training length, so that
# every claim of the paper gets a verdict. Apart from the default pipeline (`make repro` keeps
# its hour): `dvc repro studies/paper/dvc.yaml` (README, "The paper-budget study", also for
# running it in parts and continuing on another machine with --allow-missing).
#
# Three groups of runs, each with its parameter file here (each states only what differs):
#   tuned   params.yaml   the study's tuned agents, both models, 1-4 intruders, 5 seeds
#   table1  table1.yaml   Table 1's hyperparameters (the paper preset), 1 intruder, 3 seeds
#   best    best.yaml     the ablation's best preset, 1 and 4 intruders, 3 seeds
# Each group is trained and tested (all 1,000 scenarios of every test set), its baselines are
# flown on the same scenarios, and its figures and report are drawn. The tuned group's matrix
# is params.yaml's train.models x intruders x seeds; the other two are written out below
# (DVC's vars cannot hold two files' `train`): tests/test_studies.py checks that they agree.
#
# Paths are relative to this folder; every command runs from the repository root (`cd ../..`)
# with the root's `cdr` commands, as in ../../dvc.yaml. Deps are every module a command imports
# (tests/test_dvc_stages.py). It reuses the default pipeline's scenario data and tuning
# (../../data/scenarios, ../../reports/tuned): no re-tuning at this budget. Models and episode
# tables go to DVC's cache; curves, metrics, trajectories, figures and reports go to git.
vars:
  - params.yaml               # this folder's: the tuned group's run matrix
  - groups:
      tuned: {params: params.yaml, reports: reports/paper}
      table1: {params: table1.yaml, reports: reports/paper_table1}
      best: {params: best.yaml, reports: reports/paper_best}

stages:
  train:
    matrix:
      model: ${train.models}
      intruders: ${train.intruders}
      seed: ${train.seeds}
    cmd: >-
      cd ../.. && cdr train --model ${item.model} --intruders ${item.intruders}
      --seed ${item.seed} --out studies/paper/runs/tuned/${item.model}_${item.intruders}_s${item.seed}
      --models-out studies/paper/models/tuned/${item.model}_${item.intruders}_s${item.seed} --params studies/paper/params.yaml
    deps:
      - ../../data/scenarios/train_${item.intruders}.parquet
      - ../../data/scenarios/val_${item.intruders}.parquet
      - ../../reports/tuned/${item.model}.yaml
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
          - generate.out_dir
          - tune.best_params_dir
          - train.preset
          - train.best_preset
          - train.observations
          - train.timesteps
          - train.episodes
          - train.eval_every_steps
          - train.eval_episodes
          - train.eval_envs
          - train.eval_bootstrap
          - train.checkpoint_every_steps
          - train.checkpoint_replay_buffer
          - train.rolling_window
          - train.mlflow_episode_every
          - train.mlflow_flush_every
          - train.sb3_log_interval
          - train.torch_threads
          - train.device
          - train.channels_last
      - params.yaml:
          - train
    outs:
      - models/tuned/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - models/tuned/${item.model}_${item.intruders}_s${item.seed}/model_last.zip
      - models/tuned/${item.model}_${item.intruders}_s${item.seed}/run.json
      - runs/tuned/${item.model}_${item.intruders}_s${item.seed}/evaluations.csv:
          cache: false
      - runs/tuned/${item.model}_${item.intruders}_s${item.seed}/run.json:
          cache: false
      - runs/tuned/${item.model}_${item.intruders}_s${item.seed}/episodes.csv:
          cache: false
    metrics:
      - runs/tuned/${item.model}_${item.intruders}_s${item.seed}/summary.json:
          cache: false

  evaluate:
    matrix:
      model: ${train.models}
      intruders: ${train.intruders}
      seed: ${train.seeds}
    cmd: >-
      cd ../.. && cdr evaluate --policy ${item.model}
      --model studies/paper/models/tuned/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      --all-tests reports/paper/metrics/${item.model}_${item.intruders}_s${item.seed}
      --episodes-dir studies/paper/episodes/tuned/${item.model}_${item.intruders}_s${item.seed}
      --trajectories-dir reports/paper/trajectories/${item.model}_${item.intruders}_s${item.seed}
      --params studies/paper/params.yaml
    deps:
      - ../../data/scenarios
      - models/tuned/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - models/tuned/${item.model}_${item.intruders}_s${item.seed}/run.json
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
          - generate.intruders
          - generate.test_only_intruders
          - generate.out_dir
      - params.yaml:
          - evaluate
    outs:
      - episodes/tuned/${item.model}_${item.intruders}_s${item.seed}
      - ../../reports/paper/trajectories/${item.model}_${item.intruders}_s${item.seed}:
          cache: false
    metrics:
      - ../../reports/paper/metrics/${item.model}_${item.intruders}_s${item.seed}:
          cache: false

  train_table1:
    matrix:
      model: [cnn, mlp]
      intruders: [1]
      seed: [0, 1, 2]
    cmd: >-
      cd ../.. && cdr train --model ${item.model} --intruders ${item.intruders}
      --seed ${item.seed} --out studies/paper/runs/table1/${item.model}_${item.intruders}_s${item.seed}
      --models-out studies/paper/models/table1/${item.model}_${item.intruders}_s${item.seed} --params
      studies/paper/table1.yaml
    deps:
      - ../../data/scenarios/train_${item.intruders}.parquet
      - ../../data/scenarios/val_${item.intruders}.parquet
      - ../../reports/tuned/${item.model}.yaml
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
          - generate.out_dir
          - tune.best_params_dir
          - train.preset
          - train.best_preset
          - train.observations
          - train.timesteps
          - train.episodes
          - train.eval_every_steps
          - train.eval_episodes
          - train.eval_envs
          - train.eval_bootstrap
          - train.checkpoint_every_steps
          - train.checkpoint_replay_buffer
          - train.rolling_window
          - train.mlflow_episode_every
          - train.mlflow_flush_every
          - train.sb3_log_interval
          - train.torch_threads
          - train.device
          - train.channels_last
      - params.yaml:
          - train
      - table1.yaml:
          - train
    outs:
      - models/table1/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - models/table1/${item.model}_${item.intruders}_s${item.seed}/model_last.zip
      - models/table1/${item.model}_${item.intruders}_s${item.seed}/run.json
      - runs/table1/${item.model}_${item.intruders}_s${item.seed}/evaluations.csv:
          cache: false
      - runs/table1/${item.model}_${item.intruders}_s${item.seed}/run.json:
          cache: false
      - runs/table1/${item.model}_${item.intruders}_s${item.seed}/episodes.csv:
          cache: false
    metrics:
      - runs/table1/${item.model}_${item.intruders}_s${item.seed}/summary.json:
          cache: false

  evaluate_table1:
    matrix:
      model: [cnn, mlp]
      intruders: [1]
      seed: [0, 1, 2]
    cmd: >-
      cd ../.. && cdr evaluate --policy ${item.model}
      --model studies/paper/models/table1/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      --all-tests reports/paper_table1/metrics/${item.model}_${item.intruders}_s${item.seed}
      --episodes-dir studies/paper/episodes/table1/${item.model}_${item.intruders}_s${item.seed}
      --trajectories-dir reports/paper_table1/trajectories/${item.model}_${item.intruders}_s${item.seed}
      --params studies/paper/table1.yaml
    deps:
      - ../../data/scenarios
      - models/table1/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - models/table1/${item.model}_${item.intruders}_s${item.seed}/run.json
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
          - generate.intruders
          - generate.test_only_intruders
          - generate.out_dir
      - params.yaml:
          - evaluate
    outs:
      - episodes/table1/${item.model}_${item.intruders}_s${item.seed}
      - ../../reports/paper_table1/trajectories/${item.model}_${item.intruders}_s${item.seed}:
          cache: false
    metrics:
      - ../../reports/paper_table1/metrics/${item.model}_${item.intruders}_s${item.seed}:
          cache: false

  train_best:
    matrix:
      model: [cnn]
      intruders: [1, 4]
      seed: [0, 1, 2]
    cmd: >-
      cd ../.. && cdr train --model ${item.model} --intruders ${item.intruders}
      --seed ${item.seed} --out studies/paper/runs/best/${item.model}_${item.intruders}_s${item.seed}
      --models-out studies/paper/models/best/${item.model}_${item.intruders}_s${item.seed} --params studies/paper/best.yaml
    deps:
      - ../../data/scenarios/train_${item.intruders}.parquet
      - ../../data/scenarios/val_${item.intruders}.parquet
      - ../../reports/tuned/${item.model}.yaml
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
          - generate.out_dir
          - tune.best_params_dir
          - train.preset
          - train.best_preset
          - train.observations
          - train.timesteps
          - train.episodes
          - train.eval_every_steps
          - train.eval_episodes
          - train.eval_envs
          - train.eval_bootstrap
          - train.checkpoint_every_steps
          - train.checkpoint_replay_buffer
          - train.rolling_window
          - train.mlflow_episode_every
          - train.mlflow_flush_every
          - train.sb3_log_interval
          - train.torch_threads
          - train.device
          - train.channels_last
      - params.yaml:
          - train
      - best.yaml:
          - train
    outs:
      - models/best/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - models/best/${item.model}_${item.intruders}_s${item.seed}/model_last.zip
      - models/best/${item.model}_${item.intruders}_s${item.seed}/run.json
      - runs/best/${item.model}_${item.intruders}_s${item.seed}/evaluations.csv:
          cache: false
      - runs/best/${item.model}_${item.intruders}_s${item.seed}/run.json:
          cache: false
      - runs/best/${item.model}_${item.intruders}_s${item.seed}/episodes.csv:
          cache: false
    metrics:
      - runs/best/${item.model}_${item.intruders}_s${item.seed}/summary.json:
          cache: false

  evaluate_best:
    matrix:
      model: [cnn]
      intruders: [1, 4]
      seed: [0, 1, 2]
    cmd: >-
      cd ../.. && cdr evaluate --policy ${item.model}
      --model studies/paper/models/best/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      --all-tests reports/paper_best/metrics/${item.model}_${item.intruders}_s${item.seed}
      --episodes-dir studies/paper/episodes/best/${item.model}_${item.intruders}_s${item.seed}
      --trajectories-dir reports/paper_best/trajectories/${item.model}_${item.intruders}_s${item.seed}
      --params studies/paper/best.yaml
    deps:
      - ../../data/scenarios
      - models/best/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - models/best/${item.model}_${item.intruders}_s${item.seed}/run.json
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
          - generate.intruders
          - generate.test_only_intruders
          - generate.out_dir
      - params.yaml:
          - evaluate
    outs:
      - episodes/best/${item.model}_${item.intruders}_s${item.seed}
      - ../../reports/paper_best/trajectories/${item.model}_${item.intruders}_s${item.seed}:
          cache: false
    metrics:
      - ../../reports/paper_best/metrics/${item.model}_${item.intruders}_s${item.seed}:
          cache: false

  # The geometric baselines on the same 1,000 scenarios per count, into each group's metrics
  # (the groups differ only in train: every baseline reads this study's params.yaml).
  baselines:
    matrix:
      reports: [paper, paper_table1, paper_best]   # the groups' report folders
      policy: [direct, mvp, mvp_turn, planner]
    cmd: >-
      cd ../.. && cdr evaluate --policy ${item.policy}
      --all-tests reports/${item.reports}/metrics/${item.policy}
      --episodes-dir studies/paper/episodes/${item.reports}/${item.policy}
      --trajectories-dir reports/${item.reports}/trajectories/${item.policy}
      --params studies/paper/params.yaml
    deps:
      - ../../data/scenarios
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
          - generate.intruders
          - generate.test_only_intruders
          - generate.out_dir
      - params.yaml:
          - evaluate
    outs:
      - episodes/${item.reports}/${item.policy}
      - ../../reports/${item.reports}/trajectories/${item.policy}:
          cache: false
    metrics:
      - ../../reports/${item.reports}/metrics/${item.policy}:
          cache: false

  figures:
    foreach: ${groups}
    do:
      cmd: >-
        cd ../.. && cdr figures --params studies/paper/${item.params}
        --metrics-dir ${item.reports}/metrics --trajectories-dir ${item.reports}/trajectories
        --out-dir ${item.reports}/figures
      deps:
        - runs/${key}
        - ../../${item.reports}/metrics
        - ../../${item.reports}/trajectories
        - ../../src/cdr/__init__.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/figures.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common
        - ../../src/cdr/outputs
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
        - ../../src/cdr/study/__init__.py
        - ../../src/cdr/study/plots.py
      params:
        - ../../params.yaml:
            - env.world
            - train.intruders
            - train.seeds
            - train.rolling_window
            - train.out_dir
        - params.yaml:
            - train
      outs:
        - ../../${item.reports}/figures:
            cache: false

  report:
    foreach: ${groups}
    do:
      cmd: >-
        cd ../.. && cdr report --params studies/paper/${item.params}
        --metrics-dir ${item.reports}/metrics --figures-dir ${item.reports}/figures
        --out ${item.reports}/README.md
      deps:
        - runs/${key}
        - ../../${item.reports}/metrics
        - ../../${item.reports}/figures
        - ../../reports/tuned
        - ../../src/cdr/claims.yaml
        - ../../src/cdr/__init__.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/report.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/outputs
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
        - ../../src/cdr/study/__init__.py
        - ../../src/cdr/study/report/__init__.py
        - ../../src/cdr/study/report/claims.py
        - ../../src/cdr/study/report/render.py
        - ../../src/cdr/study/report/stability.py
        - ../../src/cdr/study/report/text.py
      params:
        - ../../params.yaml:
            - profile
            - env.reward
            - env.world.d_critical_px
            - env.observation.positions_frame
            - env.observation.n_frames
            - generate.splits
            - train
            - agent
            - tune
            - evaluate
        - params.yaml:
            - profile
            - train
            - evaluate
      outs:
        - ../../${item.reports}/README.md:
            cache: false
