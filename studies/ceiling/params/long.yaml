# `long` (plan.yaml): four times the base's budget, the control for every other option. The
# validation keeps the base's rate (every 4,000 decisions), so a run picks its best model among
# 12 evaluations instead of 3.
extends: ../params.yaml

train:
  timesteps:
    cnn: 48000                # 4 x the default profile's 12,000
