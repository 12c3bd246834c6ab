# `attention` (plan.yaml): a network over a variable set of intruders beside the diagram. The
# observation is `ssd_set` (cdr.sim.env.observations.SsdSetObservation): the base's solution
# space diagram (its 4 frames of 36 x 36, divided by 255) and then the ego_positions vector (the
# target's distance and bearing, then one slot per intruder, nearest first: present, forward,
# left, distance, bearing, relative velocity), in one flat float32 Box, so that the base's
# n-step returns stay (SB3's n-step buffer refuses Dict observations). The network
# (cdr.agents.networks.SsdSetExtractor) is the base's CNN on the frames beside a transformer
# encoder over the present slots (2 layers, 4 heads, width 64, absent slots masked, no
# dropout), pooled by mean and maximum over the present intruders, all three joined by
# Linear(512 + 128 + 3, 512) and ReLU before the base's Q head. observation.max_intruders is
# the default 8 slots, so that the 4-intruder runs are tested on 6 and 8. Everything else is
# the base's. The observation is float32, so the replay buffer holds about 4 times the base's
# bytes (21 KB a transition against 5 KB). These choices were fixed with the option's code,
# before any of its runs.
extends: ../params.yaml

train:
  observations:
    cnn: ssd_set
