# Reading `eps0_text` (plan.yaml): epsilon starts at 1, as the paper's text says, not at
# Table 1's 0.9.
extends: ../params.yaml

agent:
  eps0: 1.0
