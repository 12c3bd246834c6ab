# The tiny profile: the whole pipeline in a few minutes, for the end-to-end test.
# Use: cp profiles/tiny.yaml params.yaml && dvc repro   (in a scratch copy of the repository)
profile: tiny
baselines:
- direct
- mvp
- mvp_turn
- planner
env:
  world:
    width: 800
    height: 600
    steps_per_action: 6
    separation_px: 40
    collision_radius_px: 12
    d_critical_px: 80
    target_radius_px: 15
    lookahead_steps: 120
    max_episode_factor: 3.0
  reward:
    proximity_weight: 1.0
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
    image_height: 36
    image_width: 36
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
  vertical: null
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
scenarios_3d:
  cruise_level_min_ft: 30000
  cruise_level_max_ft: 38000
  level_offsets: [-2, -1, 0, 1, 2]
  p_vertical: 0.3
  rate_min_fpm: 1500
  rate_max_fpm: 2500
generate:
  intruders:
  - 1
  - 2
  test_only_intruders: []
  out_dir: data/scenarios
  splits:
    train:
      count: 60
      seed: 1000
    val:
      count: 12
      seed: 2000
    test:
      count: 16
      seed: 3000
traffic:
  out_dir: data/scenarios_traffic
  kinds:
  - manoeuvring
  intruders:
  - 2
  baselines:
  - mvp_erratum
  manoeuvres:
    share: 0.3
    p_turn: 0.5
    turn_min_deg: 20.0
    turn_max_deg: 90.0
    turn_rate_deg_per_s: 3.0
    speed_change_min_frac: 0.1
    speed_change_max_frac: 0.3
    acceleration_kt_per_s: 1.0
  noise:
    adsb:
      position_sigma_px: 0.2
      track_sigma_deg: 1.0
      speed_sigma_frac: 0.01
    radar:
      position_sigma_px: 2.0
      track_sigma_deg: 5.0
      speed_sigma_frac: 0.05
  cooperative:
    turn_in_conflict: true
    margin_factor: 1.05
    erratum: false
  cooperative_out_dir: data/scenarios_cooperative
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
  buffer_size: 2000
  batch_size: 32
  learning_starts: 100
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
  cnn_architecture: nature
train:
  models:
  - cnn
  - mlp
  observations: {cnn: image, mlp: positions}
  intruders:
  - 1
  - 2
  seeds:
  - 0
  traffic: straight
  pretrain: null
  demonstrations: null
  curriculum: null
  preset: tuned
  best_preset: reports/ablation/best.yaml
  timesteps: 300
  episodes: null              # episodes per run instead of timesteps (one, or {cnn, mlp});
                              #   the paper study sets it (studies/paper/params.yaml)
  eval_every_steps: 150
  eval_episodes: 6
  eval_envs: 4
  eval_bootstrap: 200
  checkpoint_every_steps: 1000
  checkpoint_replay_buffer: false
  rolling_window: 10
  mlflow_episode_every: 1
  mlflow_flush_every: 20
  sb3_log_interval: 4
  torch_threads: 1
  device: auto                # auto (CUDA if torch sees a GPU) | cpu | cuda
  channels_last: true         # CNN convolutions in channels-last layout: same net, faster
  out_dir: runs
  models_dir: models
evaluate:
  n_envs: 4
  n_boot: 100
  seed: 0
  test_scenarios: null
tune:
  best_params_dir: reports/tuned
  summary_dir: reports/metrics/tune
  storage: sqlite:///optuna.db
  intruders: 1
  seed: 0
  train_seed: 0
  eval_episodes: 6
  n_workers: 1
  enqueue_paper_preset: true
  sampler_startup_trials: 2
  pruner_startup_trials: 5
  n_warmup_evaluations: 1
  tie_break_weight: 0.001
  models:
    cnn:
      n_trials: 1
      timesteps: 200
      eval_every_steps: 100
    mlp:
      n_trials: 2
      timesteps: 300
      eval_every_steps: 150
      enqueue:
      - {learning_rate: 1.0e-3, train_freq: 4}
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
      - 1000
      - 2000
    learning_starts:
      choices:
      - 50
      - 100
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
      low: 0.0001
      high: 0.02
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
