# Best parameters of Optuna study cdr-cnn-1i (trial 1, enqueued #1, value 0.9408), written by `cdr tune`; read by the tuned preset.
batch_size: 64
buffer_size: 50000
eps_decay: 0.015
eps_threshold_episodes: 25
gamma: 0.97
learning_rate: 0.0002
learning_starts: 1000
n_steps: 3
target_update_interval: 2000
train_freq: 8
