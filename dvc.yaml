stages:
  generate:
    cmd: cdr generate --params params.yaml
    deps:
      - src/cdr/scenarios.py
      - src/cdr/geometry.py
    params:
      - env.world.width
      - env.world.height
      - env.world.separation_px
      - env.world.target_radius_px
      - scenarios
      - generate
    outs:
      - data/scenarios
