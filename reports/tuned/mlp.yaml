# Best parameters of Optuna study cdr-mlp-1i (trial 2, value 0.6203), written by `cdr tune`; read by the tuned preset.
batch_size: 64
buffer_size: 10000
eps_decay: 0.000671797623062415
eps_threshold_episodes: 25
gamma: 0.9607924970261148
learning_rate: 2.5778314631972117e-05
learning_starts: 500
n_steps: 1
target_update_interval: 500
train_freq: 4
