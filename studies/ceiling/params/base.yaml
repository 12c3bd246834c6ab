# The base (plan.yaml, `base`): the ablation's `best` as the ablation trained it, no departure.
extends: ../params.yaml
