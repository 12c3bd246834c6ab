# The ceiling ablation (issue 25, parts 2 and 3; docs/traffic.md, "The ceiling ablation"):
# `cdr repro studies/ceiling/dvc.yaml` (or `dvc repro`). plan.yaml holds the base, the options,
# the rules (committed before the runs) and the matrices that the stages below iterate over
# (derived from the plan's arms by cdr.study.ceiling, which refuses any other); params.yaml is
# what every arm shares over the default profile, params/<arm>.yaml each arm's departure.
#
# Paths are relative to this folder; every command runs from the repository root (`cd ../..`).
# Deps are every module a command imports (tests/test_dvc_stages.py; tools/stage_deps.py
# writes them). The tests fly the default pipeline's test sets (data/scenarios and
# data/scenarios_traffic, which its stages generate and this pipeline only reads), so that
# every arm and baseline is judged on the same frozen episodes. Models and the per-episode
# tables go to DVC's cache; curves, summaries and the failures counted from the tables to git.
vars:
  - plan.yaml:runs,tests,straight_baselines,traffic_baselines

stages:
  # The `dense` option's 8-intruder training and validation sets (and a test set no stage reads).
  generate_dense:
    cmd: cd ../.. && cdr generate --params studies/ceiling/params/dense.yaml
    deps:
      - ../../src/cdr/__init__.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/generate.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common/__init__.py
      - ../../src/cdr/common/atomic.py
      - ../../src/cdr/common/config.py
      - ../../src/cdr/common/names.py
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/geometry.py
      - ../../src/cdr/sim/mvp.py
      - ../../src/cdr/sim/scenarios.py
      - ../../src/cdr/sim/scenarios_3d.py
      - ../../src/cdr/sim/traffic.py
      - ../../src/cdr/sim/vertical.py
    params:
      - ../../params.yaml:
          - env
          - scenarios
          - generate
      - params.yaml:
      - params/dense.yaml:
    outs:
      - ../../data/scenarios_dense

  # The `curriculum` option's training and validation sets at each of its counts (and test sets
  # no stage reads).
  generate_curriculum:
    cmd: cd ../.. && cdr generate --params studies/ceiling/params/curriculum.yaml
    deps:
      - ../../src/cdr/__init__.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/generate.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common/__init__.py
      - ../../src/cdr/common/atomic.py
      - ../../src/cdr/common/config.py
      - ../../src/cdr/common/names.py
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/geometry.py
      - ../../src/cdr/sim/mvp.py
      - ../../src/cdr/sim/scenarios.py
      - ../../src/cdr/sim/scenarios_3d.py
      - ../../src/cdr/sim/traffic.py
      - ../../src/cdr/sim/vertical.py
    params:
      - ../../params.yaml:
          - env
          - scenarios
          - generate
      - params.yaml:
      - params/curriculum.yaml:
    outs:
      - ../../data/scenarios_curriculum

  train:
    foreach: ${runs}
    do:
      cmd: >-
        cd ../.. && cdr train --model cnn --preset best --intruders ${item.intruders}
        --seed ${item.seed}
        --out studies/ceiling/runs/${item.option}/cnn_${item.intruders}_s${item.seed}
        --models-out studies/ceiling/models/${item.option}/cnn_${item.intruders}_s${item.seed}
        --params studies/ceiling/params/${item.option}.yaml
      deps:
        - ../../${item.train_data}
        - ../../${item.data}/val_${item.intruders}.parquet
        - ../../reports/tuned/cnn.yaml
        - ../../reports/ablation/best.yaml
        - ../../src/cdr/__init__.py
        - ../../src/cdr/agents
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/train.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/curriculum.py
        - ../../src/cdr/learn/demonstrations.py
        - ../../src/cdr/learn/evaluation.py
        - ../../src/cdr/learn/pretrain.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/learn/training.py
        - ../../src/cdr/outputs/__init__.py
        - ../../src/cdr/outputs/records.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/baselines.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
      params:
        - ../../params.yaml:
            - env
            - agent
            - tune.best_params_dir
            - train
            - traffic
        - params.yaml:
        - params/${item.option}.yaml:
      outs:
        - models/${item.option}/cnn_${item.intruders}_s${item.seed}/model_best.zip
        - models/${item.option}/cnn_${item.intruders}_s${item.seed}/model_last.zip
        - models/${item.option}/cnn_${item.intruders}_s${item.seed}/run.json
        - runs/${item.option}/cnn_${item.intruders}_s${item.seed}/evaluations.csv:
            cache: false
        - runs/${item.option}/cnn_${item.intruders}_s${item.seed}/run.json:
            cache: false
        - runs/${item.option}/cnn_${item.intruders}_s${item.seed}/episodes.csv:
            cache: false
      metrics:
        - runs/${item.option}/cnn_${item.intruders}_s${item.seed}/summary.json:
            cache: false

  # Each run greedily on each of its test sets (cdr.study.ceiling.sets_of), all 1,000 scenarios.
  test:
    foreach: ${tests}
    do:
      cmd: >-
        cd ../.. && cdr evaluate --policy cnn
        --model studies/ceiling/models/${item.option}/cnn_${item.intruders}_s${item.seed}/model_best.zip
        --scenarios ${item.scenarios}
        --out reports/ceiling/metrics/${item.set}/${item.option}/cnn_${item.intruders}_s${item.seed}/test_${item.n}.json
        --episodes-csv studies/ceiling/episodes/${item.set}/${item.option}/cnn_${item.intruders}_s${item.seed}/test_${item.n}.csv
        --params studies/ceiling/params/${item.option}.yaml
      deps:
        - ../../${item.scenarios}
        - models/${item.option}/cnn_${item.intruders}_s${item.seed}/model_best.zip
        - models/${item.option}/cnn_${item.intruders}_s${item.seed}/run.json
        - ../../src/cdr/__init__.py
        - ../../src/cdr/agents/__init__.py
        - ../../src/cdr/agents/dqn.py
        - ../../src/cdr/agents/exploration.py
        - ../../src/cdr/agents/modules.py
        - ../../src/cdr/agents/networks.py
        - ../../src/cdr/agents/presets.py
        - ../../src/cdr/agents/replay.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/evaluate.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common/__init__.py
        - ../../src/cdr/common/atomic.py
        - ../../src/cdr/common/config.py
        - ../../src/cdr/common/names.py
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/evaluation.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/outputs/__init__.py
        - ../../src/cdr/outputs/records.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/baselines.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
      params:
        - ../../params.yaml:
            - env
            - evaluate
        - params.yaml:
        - params/${item.option}.yaml:
      outs:
        - episodes/${item.set}/${item.option}/cnn_${item.intruders}_s${item.seed}/test_${item.n}.csv
      metrics:
        - ../../reports/ceiling/metrics/${item.set}/${item.option}/cnn_${item.intruders}_s${item.seed}/test_${item.n}.json:
            cache: false

  # The baselines on every straight test set (1-8 intruders), all 1,000 scenarios each.
  baselines:
    foreach: ${straight_baselines}
    do:
      cmd: >-
        cd ../.. && cdr evaluate --policy ${item.policy}
        --all-tests reports/ceiling/metrics/straight/baselines/${item.policy}
        --episodes-dir studies/ceiling/episodes/straight/baselines/${item.policy}
        --params studies/ceiling/params.yaml
      deps:
        - ../../data/scenarios
        - ../../src/cdr/__init__.py
        - ../../src/cdr/agents/__init__.py
        - ../../src/cdr/agents/dqn.py
        - ../../src/cdr/agents/exploration.py
        - ../../src/cdr/agents/modules.py
        - ../../src/cdr/agents/networks.py
        - ../../src/cdr/agents/presets.py
        - ../../src/cdr/agents/replay.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/evaluate.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common/__init__.py
        - ../../src/cdr/common/atomic.py
        - ../../src/cdr/common/config.py
        - ../../src/cdr/common/names.py
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/evaluation.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/outputs/__init__.py
        - ../../src/cdr/outputs/records.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/baselines.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
      params:
        - ../../params.yaml:
            - env
            - evaluate
            - generate.out_dir
            - generate.intruders
            - generate.test_only_intruders
        - params.yaml:
      outs:
        - episodes/straight/baselines/${item.policy}
      metrics:
        - ../../reports/ceiling/metrics/straight/baselines/${item.policy}:
            cache: false

  # The baselines on each traffic kind's sets (1, 4 and 8 intruders), all 1,000 scenarios each.
  baselines_traffic:
    foreach: ${traffic_baselines}
    do:
      cmd: >-
        cd ../.. && cdr evaluate --policy ${item.policy} --traffic ${item.set}
        --all-tests reports/ceiling/metrics/${item.set}/baselines/${item.policy}
        --episodes-dir studies/ceiling/episodes/${item.set}/baselines/${item.policy}
        --params studies/ceiling/params.yaml
      deps:
        - ../../data/scenarios_traffic
        - ../../src/cdr/__init__.py
        - ../../src/cdr/agents/__init__.py
        - ../../src/cdr/agents/dqn.py
        - ../../src/cdr/agents/exploration.py
        - ../../src/cdr/agents/modules.py
        - ../../src/cdr/agents/networks.py
        - ../../src/cdr/agents/presets.py
        - ../../src/cdr/agents/replay.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/evaluate.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common/__init__.py
        - ../../src/cdr/common/atomic.py
        - ../../src/cdr/common/config.py
        - ../../src/cdr/common/names.py
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/evaluation.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/outputs/__init__.py
        - ../../src/cdr/outputs/records.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/baselines.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
      params:
        - ../../params.yaml:
            - env
            - evaluate
            - traffic.out_dir
            - traffic.intruders
        - params.yaml:
      outs:
        - episodes/${item.set}/baselines/${item.policy}
      metrics:
        - ../../reports/ceiling/metrics/${item.set}/baselines/${item.policy}:
            cache: false

  # The failures by encounter class (the plan's failures rule; cdr.study.failures), in three
  # steps whose outputs all go to git, so that the last reads no episode table and reruns on any
  # machine. First each test scenario's class at its first conflict's detection (a direct
  # replay, seconds per set).
  encounters:
    cmd: >-
      cd ../.. && cdr ceiling encounters --plan studies/ceiling/plan.yaml
      --out reports/ceiling/encounters
    deps:
      - plan.yaml
      - params.yaml
      - ../../data/scenarios
      - ../../data/scenarios_traffic
      - ../../src/cdr/__init__.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/ceiling/__init__.py
      - ../../src/cdr/cli/commands/ceiling/encounters.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common/__init__.py
      - ../../src/cdr/common/atomic.py
      - ../../src/cdr/common/config.py
      - ../../src/cdr/common/names.py
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/baselines.py
      - ../../src/cdr/sim/encounters.py
      - ../../src/cdr/sim/env
      - ../../src/cdr/sim/geometry.py
      - ../../src/cdr/sim/mvp.py
      - ../../src/cdr/sim/scenarios.py
      - ../../src/cdr/sim/scenarios_3d.py
      - ../../src/cdr/sim/traffic.py
      - ../../src/cdr/sim/vertical.py
      - ../../src/cdr/study/__init__.py
      - ../../src/cdr/study/ceiling.py
      - ../../src/cdr/study/encounter_classes.py
      - ../../src/cdr/study/failures.py
      - ../../src/cdr/study/plan.py
    outs:
      - ../../reports/ceiling/encounters:
          cache: false

  # Then each test's episodes counted per class (a few hundred bytes, to git), beside its test.
  counts:
    foreach: ${tests}
    do:
      cmd: >-
        cd ../.. && cdr ceiling counts
        studies/ceiling/episodes/${item.set}/${item.option}/cnn_${item.intruders}_s${item.seed}/test_${item.n}.csv
        --encounters reports/ceiling/encounters/${item.set}
        --out reports/ceiling/counts/${item.set}/${item.option}/cnn_${item.intruders}_s${item.seed}
      deps:
        - episodes/${item.set}/${item.option}/cnn_${item.intruders}_s${item.seed}/test_${item.n}.csv
        - ../../reports/ceiling/encounters/${item.set}/test_${item.n}.csv
        - ../../src/cdr/__init__.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/ceiling/__init__.py
        - ../../src/cdr/cli/commands/ceiling/counts.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common/__init__.py
        - ../../src/cdr/common/atomic.py
        - ../../src/cdr/common/config.py
        - ../../src/cdr/common/names.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/encounters.py
        - ../../src/cdr/study/__init__.py
        - ../../src/cdr/study/ceiling.py
        - ../../src/cdr/study/failures.py
        - ../../src/cdr/study/plan.py
      outs:
        - ../../reports/ceiling/counts/${item.set}/${item.option}/cnn_${item.intruders}_s${item.seed}/test_${item.n}.json:
            cache: false

  # Each baseline's, on the straight sets and on each kind's.
  counts_baselines:
    foreach: ${straight_baselines}
    do:
      cmd: >-
        cd ../.. && cdr ceiling counts studies/ceiling/episodes/${item.set}/baselines/${item.policy}
        --encounters reports/ceiling/encounters/${item.set}
        --out reports/ceiling/counts/${item.set}/baselines/${item.policy}
      deps:
        - episodes/${item.set}/baselines/${item.policy}
        - ../../reports/ceiling/encounters/${item.set}
        - ../../src/cdr/__init__.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/ceiling/__init__.py
        - ../../src/cdr/cli/commands/ceiling/counts.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common/__init__.py
        - ../../src/cdr/common/atomic.py
        - ../../src/cdr/common/config.py
        - ../../src/cdr/common/names.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/encounters.py
        - ../../src/cdr/study/__init__.py
        - ../../src/cdr/study/ceiling.py
        - ../../src/cdr/study/failures.py
        - ../../src/cdr/study/plan.py
      outs:
        - ../../reports/ceiling/counts/${item.set}/baselines/${item.policy}:
            cache: false

  counts_baselines_traffic:
    foreach: ${traffic_baselines}
    do:
      cmd: >-
        cd ../.. && cdr ceiling counts studies/ceiling/episodes/${item.set}/baselines/${item.policy}
        --encounters reports/ceiling/encounters/${item.set}
        --out reports/ceiling/counts/${item.set}/baselines/${item.policy}
      deps:
        - episodes/${item.set}/baselines/${item.policy}
        - ../../reports/ceiling/encounters/${item.set}
        - ../../src/cdr/__init__.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/ceiling/__init__.py
        - ../../src/cdr/cli/commands/ceiling/counts.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common/__init__.py
        - ../../src/cdr/common/atomic.py
        - ../../src/cdr/common/config.py
        - ../../src/cdr/common/names.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/encounters.py
        - ../../src/cdr/study/__init__.py
        - ../../src/cdr/study/ceiling.py
        - ../../src/cdr/study/failures.py
        - ../../src/cdr/study/plan.py
      outs:
        - ../../reports/ceiling/counts/${item.set}/baselines/${item.policy}:
            cache: false

  # Last, every finished test's counts gathered in one file with each set's classes (a test not
  # run yet is left out), which the report reads.
  failures:
    cmd: >-
      cd ../.. && cdr ceiling failures --plan studies/ceiling/plan.yaml
      --out reports/ceiling/failures.json
    deps:
      - plan.yaml
      - ../../reports/ceiling/encounters
      - ../../reports/ceiling/counts
      - ../../src/cdr/__init__.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/ceiling/__init__.py
      - ../../src/cdr/cli/commands/ceiling/failures.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common/__init__.py
      - ../../src/cdr/common/atomic.py
      - ../../src/cdr/common/config.py
      - ../../src/cdr/common/names.py
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/encounters.py
      - ../../src/cdr/study/__init__.py
      - ../../src/cdr/study/ceiling.py
      - ../../src/cdr/study/failures.py
      - ../../src/cdr/study/plan.py
    outs:
      - ../../reports/ceiling/failures.json:
          cache: false

  # The decision time (the plan's decision_time rule), one item per network, named by the
  # observation that feeds it: a 4-intruder seed-0 run of an arm that flies it, against the
  # planner and the strongest MVP, on the same 100 test scenarios per count, one torch thread.
  # `ssd` is the SSD CNN of every built arm but `attention`, timed on `long`'s run (the base's
  # model is only in the DVC cache of the machine that trained it; `long`'s was trained here);
  # `ssd_set` is `attention`'s network (added with that option). A measurement of the machine
  # that runs it (its CPU is written beside it); the rule compares within one item's run.
  decision_time:
    foreach:
      ssd: long/cnn_4_s0
      ssd_set: attention/cnn_4_s0
    do:
      cmd: >-
        cd ../.. && cdr bench decision
        --model studies/ceiling/models/${item}/model_best.zip
        --params studies/ceiling/params.yaml --intruders 1 --intruders 4 --intruders 8
        --baseline planner --baseline mvp_turn_erratum --episodes 100 --torch-threads 1
        --out reports/ceiling/decision_time/${key}.json
      deps:
        - models/${item}/model_best.zip
        - models/${item}/run.json
        - params.yaml
        - ../../data/scenarios
        - ../../src/cdr/__init__.py
        - ../../src/cdr/agents
        - ../../src/cdr/bench.py
        - ../../src/cdr/cli/__init__.py
        - ../../src/cdr/cli/app.py
        - ../../src/cdr/cli/commands/__init__.py
        - ../../src/cdr/cli/commands/bench/__init__.py
        - ../../src/cdr/cli/commands/bench/decision.py
        - ../../src/cdr/cli/common.py
        - ../../src/cdr/common
        - ../../src/cdr/learn/__init__.py
        - ../../src/cdr/learn/curriculum.py
        - ../../src/cdr/learn/demonstrations.py
        - ../../src/cdr/learn/evaluation.py
        - ../../src/cdr/learn/pretrain.py
        - ../../src/cdr/learn/tracking.py
        - ../../src/cdr/learn/training.py
        - ../../src/cdr/outputs/__init__.py
        - ../../src/cdr/outputs/records.py
        - ../../src/cdr/sim/__init__.py
        - ../../src/cdr/sim/baselines.py
        - ../../src/cdr/sim/env
        - ../../src/cdr/sim/geometry.py
        - ../../src/cdr/sim/mvp.py
        - ../../src/cdr/sim/scenarios.py
        - ../../src/cdr/sim/scenarios_3d.py
        - ../../src/cdr/sim/traffic.py
        - ../../src/cdr/sim/vertical.py
      outs:
        - ../../reports/ceiling/decision_time/${key}.json:
            cache: false

  # The rule next_best's combination (added after data, with the option `combined`): the
  # options that improve on the base (rule improves, from the base's and the options' straight
  # tests), merged the larger gain first, into the params the option `combined` trains with.
  # Refused while an option has not finished, or when plan.yaml's `combined` does not train
  # and test as the selection says.
  select:
    cmd: >-
      cd ../.. && cdr ceiling select --plan studies/ceiling/plan.yaml
      --metrics reports/ceiling/metrics --out studies/ceiling/params/combined.yaml
    deps:
      - plan.yaml
      - params.yaml
      - params/base.yaml
      - params/long.yaml
      - params/dense.yaml
      - params/curriculum.yaml
      - params/attention.yaml
      - params/demonstrations.yaml
      - params/pretrain.yaml
      - params/manoeuvring.yaml
      - params/radar.yaml
      - runs/base
      - runs/long
      - runs/dense
      - runs/curriculum
      - runs/attention
      - runs/demonstrations
      - runs/pretrain
      - runs/manoeuvring
      - runs/radar
      - ../../reports/ceiling/metrics/straight/base
      - ../../reports/ceiling/metrics/straight/long
      - ../../reports/ceiling/metrics/straight/dense
      - ../../reports/ceiling/metrics/straight/curriculum
      - ../../reports/ceiling/metrics/straight/attention
      - ../../reports/ceiling/metrics/straight/demonstrations
      - ../../reports/ceiling/metrics/straight/pretrain
      - ../../reports/ceiling/metrics/straight/manoeuvring
      - ../../reports/ceiling/metrics/straight/radar
      - ../../src/cdr/__init__.py
      - ../../src/cdr/agents/__init__.py
      - ../../src/cdr/agents/dqn.py
      - ../../src/cdr/agents/exploration.py
      - ../../src/cdr/agents/modules.py
      - ../../src/cdr/agents/networks.py
      - ../../src/cdr/agents/presets.py
      - ../../src/cdr/agents/replay.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/ceiling/__init__.py
      - ../../src/cdr/cli/commands/ceiling/select.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common
      - ../../src/cdr/learn/__init__.py
      - ../../src/cdr/learn/tracking.py
      - ../../src/cdr/outputs
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/encounters.py
      - ../../src/cdr/sim/env
      - ../../src/cdr/sim/geometry.py
      - ../../src/cdr/sim/mvp.py
      - ../../src/cdr/sim/scenarios.py
      - ../../src/cdr/sim/scenarios_3d.py
      - ../../src/cdr/sim/traffic.py
      - ../../src/cdr/sim/vertical.py
      - ../../src/cdr/study/__init__.py
      - ../../src/cdr/study/ceiling.py
      - ../../src/cdr/study/failures.py
      - ../../src/cdr/study/plan.py
      - ../../src/cdr/study/report/__init__.py
      - ../../src/cdr/study/report/ceiling.py
      - ../../src/cdr/study/report/claims.py
      - ../../src/cdr/study/report/plans.py
      - ../../src/cdr/study/report/render.py
      - ../../src/cdr/study/report/stability.py
      - ../../src/cdr/study/report/text.py
    params:
      - ../../params.yaml:
          - tune.tie_break_weight
    outs:
      - params/combined.yaml:
          cache: false

  # The report: the plan's rules applied to whatever tests have finished (a cell whose tests
  # have not all finished shows as not run).
  report:
    cmd: >-
      cd ../.. && cdr ceiling report --plan studies/ceiling/plan.yaml
      --out reports/ceiling/README.md
    deps:
      - plan.yaml
      - params
      - params.yaml
      - runs
      - ../../reports/ceiling/metrics
      - ../../reports/ceiling/failures.json
      - ../../reports/ceiling/decision_time
      - ../../reports/ablation/best.yaml
      - ../../src/cdr/__init__.py
      - ../../src/cdr/agents/__init__.py
      - ../../src/cdr/agents/dqn.py
      - ../../src/cdr/agents/exploration.py
      - ../../src/cdr/agents/modules.py
      - ../../src/cdr/agents/networks.py
      - ../../src/cdr/agents/presets.py
      - ../../src/cdr/agents/replay.py
      - ../../src/cdr/cli/__init__.py
      - ../../src/cdr/cli/app.py
      - ../../src/cdr/cli/commands/__init__.py
      - ../../src/cdr/cli/commands/ceiling/__init__.py
      - ../../src/cdr/cli/commands/ceiling/report.py
      - ../../src/cdr/cli/common.py
      - ../../src/cdr/common
      - ../../src/cdr/learn/__init__.py
      - ../../src/cdr/learn/tracking.py
      - ../../src/cdr/outputs
      - ../../src/cdr/sim/__init__.py
      - ../../src/cdr/sim/encounters.py
      - ../../src/cdr/sim/env
      - ../../src/cdr/sim/geometry.py
      - ../../src/cdr/sim/mvp.py
      - ../../src/cdr/sim/scenarios.py
      - ../../src/cdr/sim/scenarios_3d.py
      - ../../src/cdr/sim/traffic.py
      - ../../src/cdr/sim/vertical.py
      - ../../src/cdr/study/__init__.py
      - ../../src/cdr/study/ceiling.py
      - ../../src/cdr/study/failures.py
      - ../../src/cdr/study/plan.py
      - ../../src/cdr/study/report/__init__.py
      - ../../src/cdr/study/report/ceiling.py
      - ../../src/cdr/study/report/claims.py
      - ../../src/cdr/study/report/plans.py
      - ../../src/cdr/study/report/render.py
      - ../../src/cdr/study/report/stability.py
      - ../../src/cdr/study/report/text.py
    params:
      - ../../params.yaml:
          - tune.tie_break_weight
    outs:
      - ../../reports/ceiling/README.md:
          cache: false
