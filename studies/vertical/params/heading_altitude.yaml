# The vertical study's 3-D action set (plan.yaml, `action_sets`): the four heading actions and
# CLIMB, DESCEND (one flight level at env.vertical's climb rate, levelling off there).
extends: ../params.yaml

env:
  actions: heading_altitude
