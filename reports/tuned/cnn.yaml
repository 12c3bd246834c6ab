# Best parameters of Optuna study cdr-cnn-1i (trial 3, TPE, value 0.9307), written by `cdr tune`; read by the tuned preset.
batch_size: 64
buffer_size: 50000
eps_decay: 0.006654025303200209
eps_threshold_episodes: 25
gamma: 0.9022284040212297
learning_rate: 0.00037440453027640363
learning_starts: 1000
n_steps: 3
target_update_interval: 2000
train_freq: 8
