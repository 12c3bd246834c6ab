# The study, end to end: `dvc repro` (or `make repro`). Every stage is one `cdr` command and
# lists exactly the params it reads. Models and scenario data go to DVC's cache; metrics,
# training curves, figures and the report are committed to git (cache: false).
stages:
  generate:
    cmd: cdr generate --params params.yaml
    deps:
      - src/cdr/scenarios.py
      - src/cdr/geometry.py
    params:
      - env.world.width
      - env.world.height
      - env.world.separation_px
      - env.world.target_radius_px
      - scenarios
      - generate
    outs:
      - data/scenarios

  tune:
    foreach: ${train.models}
    do:
      cmd: cdr tune --model ${item} --fresh --params params.yaml
      deps:
        - data/scenarios
        - src/cdr/env
        - src/cdr/agents
        - src/cdr/training.py
        - src/cdr/tuning.py
      params:
        - env
        - agent
        - tune
        - train.eval_envs
        - train.eval_bootstrap
        - train.rolling_window
        - train.torch_threads
      outs:
        - reports/tuned/${item}.yaml:
            cache: false
      metrics:
        - reports/metrics/tune/${item}.json:
            cache: false

  train:
    matrix:
      model: ${train.models}
      intruders: ${train.intruders}
      seed: ${train.seeds}
    cmd: >-
      cdr train --model ${item.model} --intruders ${item.intruders} --seed ${item.seed}
      --out runs/${item.model}_${item.intruders}_s${item.seed} --params params.yaml
    deps:
      - data/scenarios/train_${item.intruders}.parquet
      - data/scenarios/val_${item.intruders}.parquet
      - reports/tuned/${item.model}.yaml
      - src/cdr/env
      - src/cdr/agents
      - src/cdr/training.py
    params:
      - env
      - agent
      - train
      - tune.best_params_dir
    outs:
      - runs/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - runs/${item.model}_${item.intruders}_s${item.seed}/model_last.zip
      - runs/${item.model}_${item.intruders}_s${item.seed}/evaluations.csv:
          cache: false
    plots:
      - runs/${item.model}_${item.intruders}_s${item.seed}/episodes.csv:
          cache: false
          x: episode
          y: success_rate
    metrics:
      - runs/${item.model}_${item.intruders}_s${item.seed}/summary.json:
          cache: false

  evaluate:
    matrix:
      model: ${train.models}
      intruders: ${train.intruders}
      seed: ${train.seeds}
    cmd: >-
      cdr evaluate --policy ${item.model}
      --model runs/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      --all-tests reports/metrics/${item.model}_${item.intruders}_s${item.seed}
      --episodes-dir data/episodes/${item.model}_${item.intruders}_s${item.seed}
      --params params.yaml
    deps:
      - data/scenarios
      - runs/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - src/cdr/env
      - src/cdr/evaluation.py
    params:
      - env
      - evaluate
      - generate.intruders
    outs:
      - data/episodes/${item.model}_${item.intruders}_s${item.seed}
    metrics:
      - reports/metrics/${item.model}_${item.intruders}_s${item.seed}:
          cache: false

  baselines:
    foreach: ${baselines}
    do:
      cmd: >-
        cdr evaluate --policy ${item} --all-tests reports/metrics/${item}
        --episodes-dir data/episodes/${item} --params params.yaml
      deps:
        - data/scenarios
        - src/cdr/env
        - src/cdr/baselines.py
        - src/cdr/evaluation.py
      params:
        - env
        - evaluate
        - generate.intruders
      outs:
        - data/episodes/${item}
      metrics:
        - reports/metrics/${item}:
            cache: false

  figures:
    cmd: cdr figures --params params.yaml
    deps:
      - runs
      - reports/metrics
      - data/scenarios
      - src/cdr/plots.py
      - src/cdr/evaluation.py
      - src/cdr/baselines.py
      - src/cdr/env
    params:
      - train
      - env
      - generate
    outs:
      - reports/figures:
          cache: false

  report:
    cmd: cdr report --params params.yaml
    deps:
      - runs
      - reports/metrics
      - reports/figures
      - reports/tuned
      - src/cdr/report.py
    params:
      - env.reward
      - env.world.d_critical_px
      - env.observation.positions_frame
      - env.observation.n_frames
      - train
      - agent
      - tune
      - evaluate
      - profile
    outs:
      - reports/README.md:
          cache: false

plots:
  - training_crr:
      template: linear
      x: episode
      y:
        runs/cnn_1_s0/episodes.csv: crr
        runs/mlp_1_s0/episodes.csv: crr
