# Reading `eps_linear_episode` (plan.yaml): Table 1's decay 0.0009 subtracted per episode,
# eps = max(0.05, 0.9 - 0.0009 (e - 50)): the floor at episode 995.
extends: ../params.yaml

agent:
  exploration: linear_episode
