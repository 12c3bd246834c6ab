"""Learning and evaluating agents: MLflow tracking, the evaluation of a policy over a
scenario set, the training run and the Optuna tuning."""
