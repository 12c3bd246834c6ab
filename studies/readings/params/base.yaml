# The base: Table 1 on the study's environment (no departure; plan.yaml, readings.base).
extends: ../params.yaml

