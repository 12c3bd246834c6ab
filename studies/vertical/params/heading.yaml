# The vertical study's 2-D action set (plan.yaml, `action_sets`): the paper's four heading
# actions, flown in the same 3-D world, on the same traffic, seeing the same observation.
extends: ../params.yaml
