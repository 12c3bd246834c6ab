# Reading `eps_multiplicative_step` (plan.yaml): epsilon multiplied by 1 - 0.0009 per step
# (decision) from learning_starts, eps = max(0.05, 0.9 * 0.9991^(t - 1000)): the floor 3,211
# steps later, about episode 200.
extends: ../params.yaml

agent:
  exploration: multiplicative_step
