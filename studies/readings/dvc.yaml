# The readings study (issue 23): the paper's claims under every plausible reading of what the
# paper leaves open. `cdr repro studies/readings/dvc.yaml` (or `dvc repro`); README, "Is it the
# paper or our reading?". plan.yaml holds the points, the readings, the rules (committed before
# the runs) and the run list that the stages below iterate over; params/<reading>.yaml holds
# each reading's one departure from the base (params.yaml: Table 1 on the study's environment,
# 2,300 episodes per run, extending ../paper/table1.yaml).
#
# Paths are relative to this folder; every command runs from the repository root (`cd ../..`).
# Deps are every module a command imports (tests/test_dvc_stages.py). It reuses the default
# pipeline's scenario data. Each run is tested on all 1,000 scenarios of its own intruder count.
# Models go to DVC's cache; curves, metrics and the report go to git.
vars:
  - plan.yaml:runs

stages:
  train:
    foreach: ${runs}
    do:
      cmd: >-
        cd ../.. && cdr train --model ${item.model} --intruders ${item.intruders}
        --seed ${item.seed}
        --out studies/readings/runs/${item.reading}/${item.model}_${item.intruders}_s${item.seed}
        --models-out studies/readings/models/${item.reading}/${item.model}_${item.intruders}_s${item.seed}
        --params studies/readings/params/${item.reading}.yaml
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
        - ../paper/params.yaml:
            - train
        - ../paper/table1.yaml:
            - train
        - params.yaml:
            - train
        - params/${item.reading}.yaml:
      outs:
        - models/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
        - models/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/model_last.zip
        - models/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/run.json
        - runs/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/evaluations.csv:
            cache: false
        - runs/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/run.json:
            cache: false
        - runs/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/episodes.csv:
            cache: false
      metrics:
        - runs/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/summary.json:
            cache: false

  evaluate:
    foreach: ${runs}
    do:
      cmd: >-
        cd ../.. && cdr evaluate --policy ${item.model}
        --model studies/readings/models/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
        --scenarios data/scenarios/test_${item.intruders}.parquet
        --out reports/readings/metrics/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/test_${item.intruders}.json
        --params studies/readings/params/${item.reading}.yaml
      deps:
        - ../../data/scenarios/test_${item.intruders}.parquet
        - models/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
        - models/${item.reading}/${item.model}_${item.intruders}_s${item.seed}/run.json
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
        - ../paper/params.yaml:
            - evaluate
        - params/${item.reading}.yaml:
      metrics:
        - ../../reports/readings/metrics/${item.reading}/${item.model}_${item.intruders}_s${item.seed}:
            cache: false

  # The report: every reading's verdicts on the paper's claims, the plan's rules applied, and
  # the answer. It reads whatever runs have finished (a run not finished shows as "not run").
  report:
    cmd: >-
      cd ../.. && cdr readings report --plan studies/readings/plan.yaml
      --out reports/readings/README.md
    deps:
      - plan.yaml
      - params
      - params.yaml
      - ../paper/params.yaml
      - ../paper/table1.yaml
      - ../../params.yaml
      - runs
      - ../../reports/readings/metrics
      - ../paper/runs/tuned
      - ../../reports/paper/metrics
      - ../../src/cdr/claims.yaml
      - ../../src/cdr/__init__.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/readings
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
      - ../../src/cdr/study/readings.py
      - ../../src/cdr/study/report/__init__.py
      - ../../src/cdr/study/report/claims.py
      - ../../src/cdr/study/report/readings.py
      - ../../src/cdr/study/report/render.py
      - ../../src/cdr/study/report/stability.py
      - ../../src/cdr/study/report/text.py
    outs:
      - ../../reports/readings/README.md:
          cache: false
