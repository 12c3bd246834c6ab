# Every knob of the study. Validated by cdr.common.config at the start of every stage: an unknown key,
# a wrong type or an out-of-range value stops the stage with a message naming the key.
# Units: px (canvas pixels), steps (simulation time steps), px/step, degrees.

profile: default              # the study's default profile (`dvc repro` in about an hour)
baselines: [direct, mvp, mvp_turn, planner]   # geometric policies evaluated beside the DQNs

env:
  world:                      # the paper's airspace (section 3.2.1)
    width: 800                # canvas width, px (paper: 800)
    height: 600               # canvas height, px (paper: 600)
    steps_per_action: 8       # simulation steps per decision: nominal flights of 12-22 decisions
    separation_px: 40         # separation minimum R: closer is a loss of separation
    collision_radius_px: 12   # closer is a collision (episode ends)
    d_critical_px: 80         # paper's d_critical: the proximity penalty starts inside it
    target_radius_px: 15      # the target is reached within this distance
    lookahead_steps: 120      # conflict-detection look-ahead (MVP baseline)
    max_episode_factor: 2.0   # truncate after twice the nominal number of decisions
  reward:                     # the paper's terms; magnitudes are this study's choice
    proximity_weight: 3.0     # scale of -(d_critical - d) / d_critical per intruder
    proximity_distance: min   # d = smallest separation during the decision (or `end` of it)
    collision: -10.0
    out_of_bounds: -5.0
    target: 10.0
    time_penalty: 0.1         # per decision past the nominal flight time
    progress_weight: 0.5      # not in the paper: potential-based shaping, 0.5 per decision's
                              # worth of distance flown toward the target (0 turns it off)
    loss_of_separation: -5.0  # not in the paper: per loss of separation (d < R) that starts
                              # in a decision, a step where the metrics have one (0: off)
  actions: heading            # the paper's four heading actions; `heading_speed` adds slow
                              # down / speed up (not the paper's)
  speed:                      # heading_speed only: the speed actions
    step_px_per_step: 0.5     # change per action
    min_px_per_step: 1.5      # slowest; must be <= scenarios.own_speed_min
    max_px_per_step: 3.5      # fastest (the fastest intruders'); >= scenarios.own_speed_max
  observation:
    n_frames: 4               # paper: the current frame and the three before it
    image_height: 84          # Atari-style 84 x 84, drawn directly at this size
    image_width: 84
    marker_half_size: 1       # elements are (2h+1)-pixel squares
    ownship_intensity: 255
    intruder_intensity: 170
    target_intensity: 85
    max_intruders: 8          # slots of the positions observation (absent ones masked)
    positions_frame: absolute # the paper's canvas x-y; `relative`: offsets from the ownship
    ego_view_radius_px: 400     # ego_image: half side of the airspace square drawn around the ownship
    edge_intensity: 40          # ego_image: grey level outside the canvas
    ssd_size_px: 36             # ssd: rows and columns of the solution space diagram
    max_speed_px_per_step: 5.0  # ssd: velocity plane spans +-this; ego_positions velocity scale /2
  vertical: null              # the 2-D world; a 3-D one sets its scale here (docs/vertical.md)

scenarios:                    # the synthetic traffic generator (paper sections 3.2.1 and 4)
  own_speed_min: 2.5          # px/step
  own_speed_max: 2.5
  intruder_speed_min: 2.0
  intruder_speed_max: 3.5
  own_margin_px: 60           # ownship start and target stay this far inside the canvas
  target_distance_min_px: 250
  target_distance_max_px: 450
  outer_band_px: 120          # intruders start in this band along the edges
  p_conflict: 0.8             # paper's p: probability an intruder is aimed at the nominal route
  min_conflicts: 1            # like the paper's data, every scenario has at least one conflict
  conflict_fraction_min: 0.3  # aimed conflicts happen between 30% and 70% of the route
  conflict_fraction_max: 0.7
  miss_distance_max_frac: 0.5 # aimed intruders miss the route by up to 0.5 R
  spawn_max_steps: 90         # latest spawn step (the paper's "time of action")
  min_warning_steps: 48       # aimed intruders appear >= 8 decisions before their conflict
  min_start_separation_px: 120

scenarios_3d:                 # 3-D sets only (docs/vertical.md): the vertical fields
  cruise_level_min_ft: 30000  # the ownship's cruise level: a flight level in FL300-FL380
  cruise_level_max_ft: 38000
  level_offsets: [-2, -1, 0, 1, 2]  # intruder levels, in flight levels from the cruise level
  p_vertical: 0.3             # share of intruders climbing or descending through it
  rate_min_fpm: 1500          # their vertical rates (BlueSky-like)
  rate_max_fpm: 2500

generate:                     # the datasets: one Parquet file per split and intruder count
  intruders: [1, 2, 3, 4]
  test_only_intruders: [6, 8]   # denser traffic, test split only: no agent trains on it
  out_dir: data/scenarios
  splits:
    train: {count: 5000, seed: 1000}
    val: {count: 200, seed: 2000}
    test: {count: 1000, seed: 3000}

traffic:                      # traffic that does not fly straight (issue 25; cdr.sim.traffic's
                              # docstring has the sources): test sets of the test split's traffic
  out_dir: data/scenarios_traffic
  kinds: [manoeuvring, adsb, radar]
  intruders: [1, 4, 8]
  baselines: [direct, mvp, mvp_turn, planner, mvp_erratum, mvp_turn_erratum]  # MVP both ways
  manoeuvres:                 # 8 px per NM and 2.5 s per step (docs/vertical.md)
    share: 0.3                # of the intruders manoeuvre once, within the ownship's flight
    p_turn: 0.5               # a turn, else a speed change
    turn_min_deg: 20.0
    turn_max_deg: 90.0
    turn_rate_deg_per_s: 3.0  # ICAO's standard rate (rate one)
    speed_change_min_frac: 0.1
    speed_change_max_frac: 0.3
    acceleration_kt_per_s: 1.0  # BlueSky's default horizontal acceleration
  noise:                      # on what the ownship sees (agents and baselines), 1 sigma
    adsb: {position_sigma_px: 0.2, track_sigma_deg: 1.0, speed_sigma_frac: 0.01}
    radar: {position_sigma_px: 2.0, track_sigma_deg: 5.0, speed_sigma_frac: 0.05}
  cooperative:                # the third kind: every intruder resolves too, with MVP on the
                              # four heading actions (cdr.sim.traffic, "Cooperative intruders")
    turn_in_conflict: true    # mvp_turn's rule: a 30-degree turn for every detected conflict
    margin_factor: 1.05       # BlueSky's resofach
    erratum: false            # BlueSky's erratum factor (cdr.sim.mvp.mvp_velocity_change)
  cooperative_out_dir: data/scenarios_cooperative  # its own folder: out_dir's readers stay put

agent:                        # DQN hyperparameters: the `paper` preset (Table 1 where it has them)
  learning_rate: 0.025        # Table 1
  gamma: 0.95                 # Table 1
  exploration: paper          # per-episode decay after a threshold (section 3.2.1); or `linear`
                              # (SB3's), `linear_episode`, `multiplicative_step` (studies/readings)
  eps0: 0.9                   # Table 1
  eps_min: 0.05               # Table 1
  eps_decay: 0.0009           # Table 1: epsilon *= (1 - eps_decay) per episode
  eps_threshold_episodes: 50  # episodes at eps0 before the decay (not in the paper)
  exploration_fraction: 0.1   # `linear` only (SB3 default)
  adam_beta1: 0.9             # Table 1
  adam_beta2: 0.999           # Table 1
  adam_eps: 1.0e-5            # SB3's DQN value
  buffer_size: 50000          # transitions; 2.8 GB for images (see README, Memory)
  batch_size: 32              # SB3 / rl-baselines3-zoo Atari
  learning_starts: 1000
  target_update_interval: 1000  # rl-baselines3-zoo Atari
  train_freq: 4               # SB3 / rl-baselines3-zoo Atari
  gradient_steps: 1
  optimize_memory_usage: false
  n_steps: 1                  # one-step Q-learning, as in the paper
  max_grad_norm: 10.0         # SB3 default
  # Learning options (issue 12), all off: the paper's DQN. See README, "Learning options".
  algorithm: dqn              # or qrdqn: sb3-contrib's QR-DQN (Dabney et al. 2018)
  n_quantiles: 200            # qrdqn only (sb3-contrib's default)
  double_q: false             # Double DQN targets (van Hasselt et al. 2016)
  dueling: false              # dueling head (Wang et al. 2016)
  prioritized_replay: false   # proportional prioritized replay (Schaul et al. 2016)
  per_alpha: 0.6              # priority exponent (Schaul et al.)
  per_beta0: 0.4              # importance-sampling exponent, annealed to 1 (Schaul et al.)
  reward_scale: 1.0           # learned reward x this, in (0, 1]; 0.1: +-10 -> +-1
  action_change_penalty: 0.0  # <= 0, learned at each change of action (0: off)
  augmentation: none          # or random_shift: DrQ's image shift (Kostrikov et al. 2020)
  shift_pad: 4                # random_shift: padding, px (DrQ: 4)
  cnn_architecture: nature    # the 8/4/3 filters; kernels_20_12_7: the kernel sentence read
                              # literally (studies/readings)

train:                        # the run matrix and its budget
  models: [cnn, mlp]
  observations: {cnn: image, mlp: positions}   # what each model reads (the paper's); cnn:
                              # image | ego_image | ssd, mlp: positions | ego_positions
  intruders: [1, 2, 3, 4]
  seeds: [0, 1, 2]
  traffic: straight           # the traffic runs train in: straight, or a kind of `traffic`
                              #   (manoeuvring | adsb | radar; docs/traffic.md)
  pretrain: null              # behaviour cloning on a baseline's episodes before DQN: {teacher,
                              #   scenarios, epochs, batch_size, learning_rate}
                              #   (cdr.learn.pretrain; the ceiling's pretrain option)
  demonstrations: null        # a baseline's episodes in the replay buffer with DQfD's margin
                              #   loss: {teacher, scenarios, margin, weight, pretrain_updates}
                              #   (cdr.learn.demonstrations; the ceiling's option)
  curriculum: null            # intruder counts in order, the budget in equal parts, the last
                              #   the run's own (cdr.learn.curriculum; the ceiling's option)
  preset: tuned               # the tune stage's best values (reports/tuned/<model>.yaml)
  best_preset: reports/ablation/best.yaml  # `--preset best`: the ablation's combination
  timesteps:                  # environment steps (decisions) per run; the MLP's step costs
    cnn: 12000                #   a tenth of the CNN's: ~550 and ~2,000 episodes
    mlp: 40000
  episodes: null              # episodes per run instead of timesteps (one, or {cnn, mlp});
                              #   the paper study sets it (studies/paper/params.yaml)
  eval_every_steps:           # greedy evaluation on the validation set, 3-4 per run
    cnn: 4000
    mlp: 10000
  eval_episodes: 200
  eval_envs: 32               # validation episodes run side by side: 200 MLP episodes in 0.23 s
  eval_bootstrap: 200
  checkpoint_every_steps: 10000
  checkpoint_replay_buffer: true
  rolling_window: 100         # episodes in the rolling success rate / CRR
  mlflow_episode_every: 1
  mlflow_flush_every: 50
  sb3_log_interval: 20        # episodes between SB3 logger dumps (SB3: 4); ~11 MLflow points each
  torch_threads: 2            # DVC runs one stage at a time: both cores
  device: auto                # auto (CUDA if torch sees a GPU) | cpu | cuda
  channels_last: true         # CNN convolutions in channels-last layout: same net, faster
  out_dir: runs
  models_dir: models  # each run's models/<run>/ (DVC's cache), apart from runs/

evaluate:                     # test-set evaluation (every policy, every intruder count)
  n_envs: 32
  n_boot: 1000                # bootstrap resamples of each evaluation's 95% intervals (per run;
                              #   the report's intervals over seeds draw a fixed 1000)
  seed: 0
  test_scenarios: 300         # the first 300 of each test set (null: all 1000)

tune:                         # one Optuna study per model; best values -> the `tuned` preset
  best_params_dir: reports/tuned
  summary_dir: reports/metrics/tune
  storage: sqlite:///optuna.db  # or journal:optuna.journal, or postgresql://user@host/db
  intruders: 1                # trials train with 1 intruder; the tuned values serve all counts
  seed: 0                     # multivariate TPE sampler (worker i: seed + i)
  train_seed: 0
  eval_episodes: 100          # validation scenarios per pruning evaluation
  n_workers: 1
  enqueue_paper_preset: true  # trial 0 = the agent section above (Table 1): the paper's values
  sampler_startup_trials: 2   # TPE samples at random until 2 trials finished (the two
                              # enqueued ones count), then models them: trial 2 on is TPE's
  pruner_startup_trials: 3    # median pruner: no pruning before 3 trials completed
  n_warmup_evaluations: 1
  tie_break_weight: 0.001     # objective = success_rate + 0.001 * crr
  models:                     # trial 0 = Table 1; then `enqueue` (values that learned in this
                              # study's probes, see README); then TPE
    cnn:
      n_trials: 5             # Table 1, the enqueued point, 3 of TPE's (~85 s each, README)
      timesteps: 10000        # 5,000-step trials ranked the probes' values the wrong way round
      eval_every_steps: 5000
      search_space:           # 64 transitions per 8 decisions: the gradient work of SB3's
        batch_size: {choices: [64]}        # Atari default (32 per 4), in fewer, less noisy
        train_freq: {choices: [8]}         # steps, which learned best in the probes (README)
      enqueue:
        - {learning_rate: 2.0e-4, gamma: 0.97, batch_size: 64, buffer_size: 50000,
           learning_starts: 1000, target_update_interval: 2000, train_freq: 8,
           eps_decay: 0.015, eps_threshold_episodes: 25, n_steps: 3}
    mlp:
      n_trials: 8             # Table 1, the enqueued point, 6 of TPE's (~10-25 s each)
      timesteps: 15000
      eval_every_steps: 5000
      search_space:           # the MLP's gradient step is cheap: it may afford more of them,
        train_freq: {choices: [2, 4, 8]}   # and larger batches (README, probes)
        batch_size: {choices: [64, 128]}
      enqueue:
        - {learning_rate: 3.0e-4, gamma: 0.97, batch_size: 128, buffer_size: 50000,
           learning_starts: 1000, target_update_interval: 1000, train_freq: 2,
           eps_decay: 0.015, eps_threshold_episodes: 25, n_steps: 3}
  search_space:               # AgentConfig fields and their ranges. batch_size / train_freq
                              # is bounded (<= 2x the default's gradient work; the MLP's step
                              # is cheap and may take more) so that no trial, and no tuned
                              # run, breaks the hour's budget.
    learning_rate: {low: 1.0e-5, high: 3.0e-2, log: true}   # includes Table 1's 0.025
    gamma: {low: 0.9, high: 0.995}
    batch_size: {choices: [32, 64]}
    buffer_size: {choices: [10000, 25000, 50000]}
    learning_starts: {choices: [500, 1000, 2000]}
    target_update_interval: {choices: [250, 500, 1000, 2000]}
    train_freq: {choices: [4, 8]}
    eps_decay: {low: 4.0e-3, high: 3.0e-2, log: true}   # epsilon reaches eps_min after
    eps_threshold_episodes: {choices: [0, 25, 50]}      # ~100-750 episodes: inside a run
    n_steps: {choices: [1, 3, 5]}
