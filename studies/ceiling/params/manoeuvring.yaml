# `manoeuvring` (plan.yaml): training and validation in the manoeuvring kind's traffic, its fields drawn on the
# stored training and validation splits from each split's seed (cdr.sim.traffic.draw_traffic;
# docs/traffic.md), with the kind's parameters of params.yaml's `traffic` section.
extends: ../params.yaml

train:
  traffic: manoeuvring
