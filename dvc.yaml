# The study, end to end: `dvc repro` (or `make repro`). Every stage is one `cdr` command; its
# deps are every project module that the command imports (tests/test_dvc_stages.py derives them
# from the code and fails on a missing one) and its params name only the keys it reads, so that
# e.g. a new seed in train.seeds runs that seed's stages and redraws, and reruns nothing else.
# Models and scenario data go to DVC's cache (models/, data/); metrics, training curves,
# recorded trajectories, figures and the report are committed to git (cache: false). Figures
# and the report read only git-tracked files, so a fresh clone can redraw them without models.
stages:
  generate:
    cmd: cdr generate --params params.yaml
    deps:
      - src/cdr/__init__.py
      - src/cdr/cli/__init__.py
      - src/cdr/cli/app.py
      - src/cdr/cli/commands/__init__.py
      - src/cdr/cli/commands/generate.py
      - src/cdr/cli/common.py
      - src/cdr/common/__init__.py
      - src/cdr/common/atomic.py
      - src/cdr/common/config.py
      - src/cdr/common/names.py
      - src/cdr/sim/__init__.py
      - src/cdr/sim/geometry.py
      - src/cdr/sim/mvp.py
      - src/cdr/sim/scenarios.py
      - src/cdr/sim/scenarios_3d.py
      - src/cdr/sim/traffic.py
      - src/cdr/sim/vertical.py
    params:
      - env.world  # the scenario files record the whole world they were drawn for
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
        - src/cdr/__init__.py
        - src/cdr/agents
        - src/cdr/cli/__init__.py
        - src/cdr/cli/app.py
        - src/cdr/cli/commands/__init__.py
        - src/cdr/cli/commands/tune.py
        - src/cdr/cli/common.py
        - src/cdr/common
        - src/cdr/learn
        - src/cdr/outputs/__init__.py
        - src/cdr/outputs/records.py
        - src/cdr/sim/__init__.py
        - src/cdr/sim/baselines.py
        - src/cdr/sim/env
        - src/cdr/sim/geometry.py
        - src/cdr/sim/mvp.py
        - src/cdr/sim/scenarios.py
        - src/cdr/sim/scenarios_3d.py
        - src/cdr/sim/traffic.py
        - src/cdr/sim/vertical.py
      params:
        - env
        - agent
        - generate.out_dir
        - tune.storage
        - tune.best_params_dir
        - tune.summary_dir
        - tune.intruders
        - tune.seed
        - tune.train_seed
        - tune.eval_episodes
        - tune.n_workers
        - tune.enqueue_paper_preset
        - tune.sampler_startup_trials
        - tune.pruner_startup_trials
        - tune.n_warmup_evaluations
        - tune.tie_break_weight
        - tune.models.${item}
        - tune.search_space
        - train.observations
        - train.eval_envs
        - train.eval_bootstrap
        - train.rolling_window
        - train.mlflow_episode_every
        - train.mlflow_flush_every
        - train.sb3_log_interval
        - train.torch_threads
        - train.device
        - train.channels_last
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
      --out runs/${item.model}_${item.intruders}_s${item.seed}
      --models-out models/${item.model}_${item.intruders}_s${item.seed} --params params.yaml
    deps:
      - data/scenarios/train_${item.intruders}.parquet
      - data/scenarios/val_${item.intruders}.parquet
      - reports/tuned/${item.model}.yaml
      - src/cdr/__init__.py
      - src/cdr/agents
      - src/cdr/cli/__init__.py
      - src/cdr/cli/app.py
      - src/cdr/cli/commands/__init__.py
      - src/cdr/cli/commands/train.py
      - src/cdr/cli/common.py
      - src/cdr/common
      - src/cdr/learn/__init__.py
      - src/cdr/learn/curriculum.py
      - src/cdr/learn/demonstrations.py
      - src/cdr/learn/evaluation.py
      - src/cdr/learn/pretrain.py
      - src/cdr/learn/tracking.py
      - src/cdr/learn/training.py
      - src/cdr/outputs/__init__.py
      - src/cdr/outputs/records.py
      - src/cdr/sim/__init__.py
      - src/cdr/sim/baselines.py
      - src/cdr/sim/env
      - src/cdr/sim/geometry.py
      - src/cdr/sim/mvp.py
      - src/cdr/sim/scenarios.py
      - src/cdr/sim/scenarios_3d.py
      - src/cdr/sim/traffic.py
      - src/cdr/sim/vertical.py
    params:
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
    outs:
      - models/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - models/${item.model}_${item.intruders}_s${item.seed}/model_last.zip
      - models/${item.model}_${item.intruders}_s${item.seed}/run.json
      - runs/${item.model}_${item.intruders}_s${item.seed}/evaluations.csv:
          cache: false
      - runs/${item.model}_${item.intruders}_s${item.seed}/run.json:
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
      --model models/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      --all-tests reports/metrics/${item.model}_${item.intruders}_s${item.seed}
      --episodes-dir data/episodes/${item.model}_${item.intruders}_s${item.seed}
      --trajectories-dir reports/trajectories/${item.model}_${item.intruders}_s${item.seed}
      --params params.yaml
    deps:
      - data/scenarios
      - models/${item.model}_${item.intruders}_s${item.seed}/model_best.zip
      - models/${item.model}_${item.intruders}_s${item.seed}/run.json
      - src/cdr/__init__.py
      - src/cdr/agents/__init__.py
      - src/cdr/agents/dqn.py
      - src/cdr/agents/exploration.py
      - src/cdr/agents/modules.py
      - src/cdr/agents/networks.py
      - src/cdr/agents/presets.py
      - src/cdr/agents/replay.py
      - src/cdr/cli/__init__.py
      - src/cdr/cli/app.py
      - src/cdr/cli/commands/__init__.py
      - src/cdr/cli/commands/evaluate.py
      - src/cdr/cli/common.py
      - src/cdr/common/__init__.py
      - src/cdr/common/atomic.py
      - src/cdr/common/config.py
      - src/cdr/common/names.py
      - src/cdr/learn/__init__.py
      - src/cdr/learn/evaluation.py
      - src/cdr/learn/tracking.py
      - src/cdr/outputs/__init__.py
      - src/cdr/outputs/records.py
      - src/cdr/sim/__init__.py
      - src/cdr/sim/baselines.py
      - src/cdr/sim/env
      - src/cdr/sim/geometry.py
      - src/cdr/sim/mvp.py
      - src/cdr/sim/scenarios.py
      - src/cdr/sim/scenarios_3d.py
      - src/cdr/sim/traffic.py
      - src/cdr/sim/vertical.py
    params:
      - env
      - evaluate
      - generate.intruders
      - generate.test_only_intruders
      - generate.out_dir
    outs:
      - data/episodes/${item.model}_${item.intruders}_s${item.seed}
      - reports/trajectories/${item.model}_${item.intruders}_s${item.seed}:
          cache: false
    metrics:
      - reports/metrics/${item.model}_${item.intruders}_s${item.seed}:
          cache: false

  baselines:
    foreach: ${baselines}
    do:
      cmd: >-
        cdr evaluate --policy ${item} --all-tests reports/metrics/${item}
        --episodes-dir data/episodes/${item} --trajectories-dir reports/trajectories/${item}
        --params params.yaml
      deps:
        - data/scenarios
        - src/cdr/__init__.py
        - src/cdr/agents/__init__.py
        - src/cdr/agents/dqn.py
        - src/cdr/agents/exploration.py
        - src/cdr/agents/modules.py
        - src/cdr/agents/networks.py
        - src/cdr/agents/presets.py
        - src/cdr/agents/replay.py
        - src/cdr/cli/__init__.py
        - src/cdr/cli/app.py
        - src/cdr/cli/commands/__init__.py
        - src/cdr/cli/commands/evaluate.py
        - src/cdr/cli/common.py
        - src/cdr/common/__init__.py
        - src/cdr/common/atomic.py
        - src/cdr/common/config.py
        - src/cdr/common/names.py
        - src/cdr/learn/__init__.py
        - src/cdr/learn/evaluation.py
        - src/cdr/learn/tracking.py
        - src/cdr/outputs/__init__.py
        - src/cdr/outputs/records.py
        - src/cdr/sim/__init__.py
        - src/cdr/sim/baselines.py
        - src/cdr/sim/env
        - src/cdr/sim/geometry.py
        - src/cdr/sim/mvp.py
        - src/cdr/sim/scenarios.py
        - src/cdr/sim/scenarios_3d.py
        - src/cdr/sim/traffic.py
        - src/cdr/sim/vertical.py
      params:
        - env
        - evaluate
        - generate.intruders
        - generate.test_only_intruders
        - generate.out_dir
      outs:
        - data/episodes/${item}
        - reports/trajectories/${item}:
            cache: false
      metrics:
        - reports/metrics/${item}:
            cache: false

  # Traffic that does not fly straight (issue 25; cdr.sim.traffic): the test split's traffic
  # with manoeuvring intruders, or seen with ADS-B- or radar-like noise, in its own folder, and
  # every baseline flown on each kind (the planner keeps predicting straight lines from what it
  # sees: that is the point).
  generate_traffic:
    cmd: cdr generate --traffic --params params.yaml
    deps:
      - src/cdr/__init__.py
      - src/cdr/cli/__init__.py
      - src/cdr/cli/app.py
      - src/cdr/cli/commands/__init__.py
      - src/cdr/cli/commands/generate.py
      - src/cdr/cli/common.py
      - src/cdr/common/__init__.py
      - src/cdr/common/atomic.py
      - src/cdr/common/config.py
      - src/cdr/common/names.py
      - src/cdr/sim/__init__.py
      - src/cdr/sim/geometry.py
      - src/cdr/sim/mvp.py
      - src/cdr/sim/scenarios.py
      - src/cdr/sim/scenarios_3d.py
      - src/cdr/sim/traffic.py
      - src/cdr/sim/vertical.py
    params:
      - env.world
      - scenarios
      - generate.splits
      - traffic.out_dir
      - traffic.kinds
      - traffic.intruders
      - traffic.manoeuvres
      - traffic.noise
    outs:
      - data/scenarios_traffic

  baselines_traffic:
    matrix:
      kind: ${traffic.kinds}
      policy: ${traffic.baselines}
    cmd: >-
      cdr evaluate --policy ${item.policy} --traffic ${item.kind}
      --all-tests reports/traffic/metrics/${item.kind}/${item.policy}
      --episodes-dir data/episodes_traffic/${item.kind}/${item.policy} --params params.yaml
    deps:
      - data/scenarios_traffic
      - src/cdr/__init__.py
      - src/cdr/agents/__init__.py
      - src/cdr/agents/dqn.py
      - src/cdr/agents/exploration.py
      - src/cdr/agents/modules.py
      - src/cdr/agents/networks.py
      - src/cdr/agents/presets.py
      - src/cdr/agents/replay.py
      - src/cdr/cli/__init__.py
      - src/cdr/cli/app.py
      - src/cdr/cli/commands/__init__.py
      - src/cdr/cli/commands/evaluate.py
      - src/cdr/cli/common.py
      - src/cdr/common/__init__.py
      - src/cdr/common/atomic.py
      - src/cdr/common/config.py
      - src/cdr/common/names.py
      - src/cdr/learn/__init__.py
      - src/cdr/learn/evaluation.py
      - src/cdr/learn/tracking.py
      - src/cdr/outputs/__init__.py
      - src/cdr/outputs/records.py
      - src/cdr/sim/__init__.py
      - src/cdr/sim/baselines.py
      - src/cdr/sim/env
      - src/cdr/sim/geometry.py
      - src/cdr/sim/mvp.py
      - src/cdr/sim/scenarios.py
      - src/cdr/sim/scenarios_3d.py
      - src/cdr/sim/traffic.py
      - src/cdr/sim/vertical.py
    params:
      - env
      - evaluate
      - traffic.out_dir
      - traffic.intruders
    outs:
      - data/episodes_traffic/${item.kind}/${item.policy}
    metrics:
      - reports/traffic/metrics/${item.kind}/${item.policy}:
          cache: false

  # The third kind (cdr.sim.traffic, "Cooperative intruders"): every intruder resolves too, with
  # MVP on the four heading actions, and returns to its route when clear. Its sets go to a folder
  # of their own, so that the stages that read data/scenarios_traffic keep their inputs.
  generate_cooperative:
    cmd: cdr generate --cooperative --params params.yaml
    deps:
      - src/cdr/__init__.py
      - src/cdr/cli/__init__.py
      - src/cdr/cli/app.py
      - src/cdr/cli/commands/__init__.py
      - src/cdr/cli/commands/generate.py
      - src/cdr/cli/common.py
      - src/cdr/common/__init__.py
      - src/cdr/common/atomic.py
      - src/cdr/common/config.py
      - src/cdr/common/names.py
      - src/cdr/sim/__init__.py
      - src/cdr/sim/geometry.py
      - src/cdr/sim/mvp.py
      - src/cdr/sim/scenarios.py
      - src/cdr/sim/scenarios_3d.py
      - src/cdr/sim/traffic.py
      - src/cdr/sim/vertical.py
    params:
      - env.world
      - scenarios
      - generate.splits
      - traffic.cooperative
      - traffic.cooperative_out_dir
      - traffic.intruders
      - traffic.manoeuvres
    outs:
      - data/scenarios_cooperative

  baselines_cooperative:
    foreach: ${traffic.baselines}
    do:
      cmd: >-
        cdr evaluate --policy ${item} --traffic cooperative
        --all-tests reports/traffic/metrics/cooperative/${item}
        --episodes-dir data/episodes_traffic/cooperative/${item} --params params.yaml
      deps:
        - data/scenarios_cooperative
        - src/cdr/__init__.py
        - src/cdr/agents/__init__.py
        - src/cdr/agents/dqn.py
        - src/cdr/agents/exploration.py
        - src/cdr/agents/modules.py
        - src/cdr/agents/networks.py
        - src/cdr/agents/presets.py
        - src/cdr/agents/replay.py
        - src/cdr/cli/__init__.py
        - src/cdr/cli/app.py
        - src/cdr/cli/commands/__init__.py
        - src/cdr/cli/commands/evaluate.py
        - src/cdr/cli/common.py
        - src/cdr/common/__init__.py
        - src/cdr/common/atomic.py
        - src/cdr/common/config.py
        - src/cdr/common/names.py
        - src/cdr/learn/__init__.py
        - src/cdr/learn/evaluation.py
        - src/cdr/learn/tracking.py
        - src/cdr/outputs/__init__.py
        - src/cdr/outputs/records.py
        - src/cdr/sim/__init__.py
        - src/cdr/sim/baselines.py
        - src/cdr/sim/env
        - src/cdr/sim/geometry.py
        - src/cdr/sim/mvp.py
        - src/cdr/sim/scenarios.py
        - src/cdr/sim/scenarios_3d.py
        - src/cdr/sim/traffic.py
        - src/cdr/sim/vertical.py
      params:
        - env
        - evaluate
        - traffic.cooperative_out_dir
        - traffic.intruders
      outs:
        - data/episodes_traffic/cooperative/${item}
      metrics:
        - reports/traffic/metrics/cooperative/${item}:
            cache: false

  figures:
    cmd: cdr figures --params params.yaml
    deps:
      - runs
      - reports/metrics
      - reports/trajectories
      - src/cdr/__init__.py
      - src/cdr/cli/__init__.py
      - src/cdr/cli/app.py
      - src/cdr/cli/commands/__init__.py
      - src/cdr/cli/commands/figures.py
      - src/cdr/cli/common.py
      - src/cdr/common
      - src/cdr/outputs
      - src/cdr/sim/__init__.py
      - src/cdr/sim/env
      - src/cdr/sim/geometry.py
      - src/cdr/sim/mvp.py
      - src/cdr/sim/scenarios.py
      - src/cdr/sim/scenarios_3d.py
      - src/cdr/sim/traffic.py
      - src/cdr/sim/vertical.py
      - src/cdr/study/__init__.py
      - src/cdr/study/plots.py
    params:
      - env.world
      - train.intruders
      - train.seeds
      - train.rolling_window
      - train.out_dir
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
      - src/cdr/claims.yaml
      - src/cdr/__init__.py
      - src/cdr/cli/__init__.py
      - src/cdr/cli/app.py
      - src/cdr/cli/commands/__init__.py
      - src/cdr/cli/commands/report.py
      - src/cdr/cli/common.py
      - src/cdr/common
      - src/cdr/learn/__init__.py
      - src/cdr/learn/tracking.py
      - src/cdr/outputs
      - src/cdr/sim/__init__.py
      - src/cdr/sim/geometry.py
      - src/cdr/sim/mvp.py
      - src/cdr/sim/scenarios.py
      - src/cdr/sim/scenarios_3d.py
      - src/cdr/sim/traffic.py
      - src/cdr/sim/vertical.py
      - src/cdr/study/__init__.py
      - src/cdr/study/report/__init__.py
      - src/cdr/study/report/claims.py
      - src/cdr/study/report/render.py
      - src/cdr/study/report/stability.py
      - src/cdr/study/report/text.py
    params:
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
    outs:
      - reports/README.md:
          cache: false

plots:
  # Drawn offline by `make plots` into dvc_plots/index.html: every run on one figure per source,
  # a panel per field and intruder count, a line per run coloured by model and dashed by seed
  # (template .dvc/plots/runs.json). DVC's top-level plots take no matrix, so the files are
  # listed; tests/test_ui.py checks they are train.models x train.intruders x train.seeds. A
  # plain `dvc plots show` adds the train stages' own per-file plots.
  - training_curves:
      title: Training curves of every run (rolling over ${train.rolling_window} episodes)
      template: runs
      x: episode
      x_label: training episode
      y_label: rolling rate
      y:
        runs/cnn_1_s0/episodes.csv: [success_rate, crr]
        runs/cnn_1_s1/episodes.csv: [success_rate, crr]
        runs/cnn_1_s2/episodes.csv: [success_rate, crr]
        runs/cnn_2_s0/episodes.csv: [success_rate, crr]
        runs/cnn_2_s1/episodes.csv: [success_rate, crr]
        runs/cnn_2_s2/episodes.csv: [success_rate, crr]
        runs/cnn_3_s0/episodes.csv: [success_rate, crr]
        runs/cnn_3_s1/episodes.csv: [success_rate, crr]
        runs/cnn_3_s2/episodes.csv: [success_rate, crr]
        runs/cnn_4_s0/episodes.csv: [success_rate, crr]
        runs/cnn_4_s1/episodes.csv: [success_rate, crr]
        runs/cnn_4_s2/episodes.csv: [success_rate, crr]
        runs/mlp_1_s0/episodes.csv: [success_rate, crr]
        runs/mlp_1_s1/episodes.csv: [success_rate, crr]
        runs/mlp_1_s2/episodes.csv: [success_rate, crr]
        runs/mlp_2_s0/episodes.csv: [success_rate, crr]
        runs/mlp_2_s1/episodes.csv: [success_rate, crr]
        runs/mlp_2_s2/episodes.csv: [success_rate, crr]
        runs/mlp_3_s0/episodes.csv: [success_rate, crr]
        runs/mlp_3_s1/episodes.csv: [success_rate, crr]
        runs/mlp_3_s2/episodes.csv: [success_rate, crr]
        runs/mlp_4_s0/episodes.csv: [success_rate, crr]
        runs/mlp_4_s1/episodes.csv: [success_rate, crr]
        runs/mlp_4_s2/episodes.csv: [success_rate, crr]
  - validation_curves:
      title: Validation during training (${train.eval_episodes} validation scenarios per evaluation)
      template: runs
      x: timesteps
      x_label: training steps
      y_label: rate
      y:
        runs/cnn_1_s0/evaluations.csv: [success_rate, crr]
        runs/cnn_1_s1/evaluations.csv: [success_rate, crr]
        runs/cnn_1_s2/evaluations.csv: [success_rate, crr]
        runs/cnn_2_s0/evaluations.csv: [success_rate, crr]
        runs/cnn_2_s1/evaluations.csv: [success_rate, crr]
        runs/cnn_2_s2/evaluations.csv: [success_rate, crr]
        runs/cnn_3_s0/evaluations.csv: [success_rate, crr]
        runs/cnn_3_s1/evaluations.csv: [success_rate, crr]
        runs/cnn_3_s2/evaluations.csv: [success_rate, crr]
        runs/cnn_4_s0/evaluations.csv: [success_rate, crr]
        runs/cnn_4_s1/evaluations.csv: [success_rate, crr]
        runs/cnn_4_s2/evaluations.csv: [success_rate, crr]
        runs/mlp_1_s0/evaluations.csv: [success_rate, crr]
        runs/mlp_1_s1/evaluations.csv: [success_rate, crr]
        runs/mlp_1_s2/evaluations.csv: [success_rate, crr]
        runs/mlp_2_s0/evaluations.csv: [success_rate, crr]
        runs/mlp_2_s1/evaluations.csv: [success_rate, crr]
        runs/mlp_2_s2/evaluations.csv: [success_rate, crr]
        runs/mlp_3_s0/evaluations.csv: [success_rate, crr]
        runs/mlp_3_s1/evaluations.csv: [success_rate, crr]
        runs/mlp_3_s2/evaluations.csv: [success_rate, crr]
        runs/mlp_4_s0/evaluations.csv: [success_rate, crr]
        runs/mlp_4_s1/evaluations.csv: [success_rate, crr]
        runs/mlp_4_s2/evaluations.csv: [success_rate, crr]
