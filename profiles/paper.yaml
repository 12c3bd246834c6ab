# The paper profile: the paper's training lengths (~3000 episodes per run, figures 3-5 go to
# 1000-2000), 5 seeds, the whole test sets, longer tuning. Expected: 4-5 hours on 2 cores.
# Use: cp profiles/paper.yaml params.yaml && dvc repro   (or dvc exp run after copying)
profile: paper
baselines:
- direct
- mvp
- mvp_turn
- planner
env:
  world:
    width: 800
    height: 600
    steps_per_action: 8
    separation_px: 40
    collision_radius_px: 12
    d_critical_px: 80
    target_radius_px: 15
    lookahead_steps: 120
    max_episode_factor: 2.0
  reward:
    proximity_weight: 3.0
    proximity_distance: min
    collision: -10.0
    out_of_bounds: -5.0
    target: 10.0
    time_penalty: 0.1
    progress_weight: 0.5
    loss_of_separation: -5.0
  actions: heading
  speed:
    step_px_per_step: 0.5
    min_px_per_step: 1.5
    max_px_per_step: 3.5
  observation:
    n_frames: 4
    image_height: 84
    image_width: 84
    marker_half_size: 1
    ownship_intensity: 255
    intruder_intensity: 170
    target_intensity: 85
    max_intruders: 8
    positions_frame: absolute
    ego_view_radius_px: 400.0
    edge_intensity: 40
    ssd_size_px: 36
    max_speed_px_per_step: 5.0
scenarios:
  own_speed_min: 2.5
  own_speed_max: 2.5
  intruder_speed_min: 2.0
  intruder_speed_max: 3.5
  own_margin_px: 60
  target_distance_min_px: 250
  target_distance_max_px: 450
  outer_band_px: 120
  p_conflict: 0.8
  min_conflicts: 1
  conflict_fraction_min: 0.3
  conflict_fraction_max: 0.7
  miss_distance_max_frac: 0.5
  spawn_max_steps: 90
  min_warning_steps: 48
  min_start_separation_px: 120
generate:
  intruders:
  - 1
  - 2
  - 3
  - 4
  test_only_intruders: [6, 8]
  out_dir: data/scenarios
  splits:
    train:
      count: 5000
      seed: 1000
    val:
      count: 200
      seed: 2000
    test:
      count: 1000
      seed: 3000
agent:
  learning_rate: 0.025
  gamma: 0.95
  exploration: paper
  eps0: 0.9
  eps_min: 0.05
  eps_decay: 0.0009
  eps_threshold_episodes: 50
  exploration_fraction: 0.1
  adam_beta1: 0.9
  adam_beta2: 0.999
  adam_eps: 1.0e-05
  buffer_size: 50000
  batch_size: 32
  learning_starts: 1000
  target_update_interval: 1000
  train_freq: 4
  gradient_steps: 1
  optimize_memory_usage: false
  n_steps: 1
  max_grad_norm: 10.0
  algorithm: dqn
  n_quantiles: 200
  double_q: false
  dueling: false
  prioritized_replay: false
  per_alpha: 0.6
  per_beta0: 0.4
  reward_scale: 1.0
  action_change_penalty: 0.0
  augmentation: none
  shift_pad: 4
train:
  models:
  - cnn
  - mlp
  observations: {cnn: image, mlp: positions}
  intruders:
  - 1
  - 2
  - 3
  - 4
  seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  preset: tuned
  best_preset: reports/ablation/best.yaml
  timesteps: 50000
  eval_every_steps: 10000
  eval_episodes: 200
  eval_envs: 32
  eval_bootstrap: 200
  checkpoint_every_steps: 20000
  checkpoint_replay_buffer: true
  rolling_window: 100
  mlflow_episode_every: 1
  mlflow_flush_every: 50
  sb3_log_interval: 20
  torch_threads: 2
  out_dir: runs
  models_dir: models
evaluate:
  n_envs: 32
  n_boot: 1000
  seed: 0
  test_scenarios: null
tune:
  best_params_dir: reports/tuned
  summary_dir: reports/metrics/tune
  storage: sqlite:///optuna.db
  intruders: 1
  seed: 0
  train_seed: 0
  eval_episodes: 100
  n_workers: 1
  enqueue_paper_preset: true
  sampler_startup_trials: 5
  pruner_startup_trials: 3
  n_warmup_evaluations: 1
  tie_break_weight: 0.001
  models:
    cnn:
      n_trials: 12
      timesteps: 20000
      eval_every_steps: 5000
      enqueue:
      - {learning_rate: 1.0e-4, gamma: 0.97, batch_size: 32, buffer_size: 50000,
         learning_starts: 1000, target_update_interval: 1000, train_freq: 4,
         eps_decay: 0.015, eps_threshold_episodes: 25, n_steps: 3}
    mlp:
      n_trials: 40
      timesteps: 50000
      eval_every_steps: 10000
      search_space:
        train_freq: {choices: [2, 4, 8]}
      enqueue:
      - {learning_rate: 3.0e-4, gamma: 0.97, batch_size: 64, buffer_size: 50000,
         learning_starts: 1000, target_update_interval: 500, train_freq: 2,
         eps_decay: 0.015, eps_threshold_episodes: 25, n_steps: 3}
  search_space:
    learning_rate:
      low: 1.0e-05
      high: 0.03
      log: true
    gamma:
      low: 0.9
      high: 0.995
    batch_size:
      choices:
      - 32
      - 64
      - 128
    buffer_size:
      choices:
      - 10000
      - 25000
      - 50000
    learning_starts:
      choices:
      - 500
      - 1000
      - 2000
    target_update_interval:
      choices:
      - 250
      - 500
      - 1000
      - 2000
    train_freq:
      choices:
      - 1
      - 2
      - 4
      - 8
    eps_decay:
      low: 0.001
      high: 0.03
      log: true
    eps_threshold_episodes:
      choices:
      - 0
      - 25
      - 50
      - 100
    n_steps:
      choices:
      - 1
      - 3
      - 5
