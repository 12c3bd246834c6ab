# Best parameters of Optuna study cdr-cnn-1i (trial 2, value 0.7201), written by `cdr tune`; read by the tuned preset.
batch_size: 32
buffer_size: 25000
eps_decay: 0.004166317162795764
eps_threshold_episodes: 50
gamma: 0.9679429898053798
learning_rate: 0.0008096384026619582
learning_starts: 1000
n_steps: 1
target_update_interval: 2000
train_freq: 8
