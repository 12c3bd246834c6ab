# The ceiling ablation (issue 25, parts 2 and 3; docs/traffic.md, "The ceiling ablation"): a
# learned resolver as safe as the planner in dense traffic, and safer than it where traffic does
# not fly straight. This file was committed, with the targets and rules below, before any of
# the ablation's runs and before its options were built (git log studies/ceiling/plan.yaml), so
# that the rules are fixed before the data they judge. A rule added or changed later is marked
# `added_after_data: true` and the report labels it so; an option's params key may be renamed
# when it is built (the rename is said in the commit that builds it), its meaning may not.
#
# Read by cdr.study.ceiling and studies/ceiling/dvc.yaml. When the pipeline was built (before
# its first run), each arm got the keys that the pipeline reads, which restate its text as data
# and change no rule: `train_intruders` (its training counts; default 1-4), `tests_on` (`own`:
# the base's rule in base.test; `every`: every set), `data` (its training sets' folder; default
# data/scenarios) and `built` (an option whose code is not written yet has no stages); and the
# list `baselines` (the four named in the test rule below); the rules' numbers as data beside
# their texts (`counts`, `least`, `path_factor`, `growth`: the same numbers). The matrices at the
# end are derived from them (`python -m cdr.study.ceiling` prints them; the plan is refused when
# they differ). The report (`cdr ceiling report`: reports/ceiling/README.md) applies improves,
# straight_target, traffic_target, decision_time (`cdr bench decision`, stage decision_time),
# failures (`cdr ceiling failures`, stage failures) and stability. next_best's combined run is
# the option `combined` (added after data; `cdr ceiling select`, stage select, writes its
# params).

# What every option departs from: the ablation's `best` (reports/ablation/best.yaml), the CNN-DQN
# on the solution space diagram, trained and tested as the ablation trained and tested it.
base:
  preset: best
  train: one run per intruder count in 1-4, on that count's training set
  test: each run on its own count's test set; the 4-intruder runs on the 6 and 8 sets too
  train_intruders: [1, 2, 3, 4]
  tests_on: own
  built: true

seeds: [0, 1, 2]
# Every run of every option gets the base's budget: the default profile's train.timesteps.cnn
# decisions. An option that reorders the training (a curriculum) spends the same budget; one
# that adds demonstrations pays the planner's cost once, at data generation, outside it.
# `long` is the budget's own departure: whether any gain is only more training.
budget: params.yaml train.timesteps.cnn, the same for the base and every option

# Every policy (each option's runs, the base's, and the baselines direct, mvp_turn, mvp_turn_erratum
# and planner) is tested greedily on all 1,000 scenarios of each test set: the straight sets
# at 1, 2, 3, 4, 6 and 8 intruders, and each traffic kind's (manoeuvring, adsb, radar) at 1, 4
# and 8 (the default pipeline's traffic stages fly the first 300 only).
test:
  straight: [1, 2, 3, 4, 6, 8]
  kinds: [manoeuvring, adsb, radar]
  kind_intruders: [1, 4, 8]
  scenarios: 1000
baselines: [direct, mvp_turn, mvp_turn_erratum, planner]

# The options, each a params key, off by default; one departure at a time from the base.
options:
  long:
    about: four times the base's budget (the control for every other option)
    trains_on: each count in 1-4, as the base
    built: true
  dense:
    about: training denser than testing, on 8 intruders
    trains_on: one run per seed on the 8-intruder training set, tested on every count
    train_intruders: [8]
    tests_on: every
    data: data/scenarios_dense
    built: true
  curriculum:
    about: >-
      a curriculum over intruder counts: 1, 2, 3, 4, 6, 8 in six equal parts of the budget,
      moving on at each part's end
    trains_on: one run per seed, tested on every count
    train_intruders: [8]   # the last part's count; it trains on all six in turn
    tests_on: every
    # Added when the option was built (before any of its runs): the counts as data, and its
    # training sets, every count's in one folder (stage generate_curriculum).
    curriculum: [1, 2, 3, 4, 6, 8]
    data: data/scenarios_curriculum
    built: true
  attention:
    about: >-
      a network over a variable set of intruders: a small transformer encoder (2 layers, 4
      heads, masked) over ego-centric intruder features beside the SSD image's CNN, one flat
      Box observation so that n-step returns stay
    trains_on: each count in 1-4, as the base
    built: true
  demonstrations:
    about: >-
      learning from the planner: its episodes on the training split in the replay buffer with
      DQfD's large-margin loss (margin 0.8, weight 1.0) on them
    trains_on: each count in 1-4, as the base
    built: true
  pretrain:
    about: behaviour-cloning pre-training on the planner's episodes, then DQN
    trains_on: each count in 1-4, as the base
    built: true
  manoeuvring:
    about: training on the manoeuvring kind's traffic (drawn on the training split)
    trains_on: each count in 1-4, as the base
    built: true
  radar:
    about: training on the radar-noise kind's traffic (drawn on the training split)
    trains_on: each count in 1-4, as the base
    built: true
  # Added after data (2026-12-24, session 28), when every built option had run: the rule
  # next_best's combined run, trained and tested as the base. Not a departure: `improves` does
  # not score it; the targets judge it, and next_best's verdict compares its cells with the
  # base's. Its params (params/combined.yaml) are written by `cdr ceiling select` (stage
  # select) from the options' tests by the rule's selection, and that command refuses this
  # entry unless its fields are the selection's: the curriculum's counts, data and tests on
  # every set, since `curriculum` is among the chosen; `about` names the chosen options.
  # Built before `attention`: were that option to improve, the selection (and this entry)
  # would change, and DVC would call the combined run stale. It did (session 30: `attention`
  # gains 0.0032 over the base's 0.9603, the smallest of the four gains), so `about` named it
  # last, as `cdr ceiling select` requires. But that gain was void: the `best` preset's merge
  # overwrote the option's observation, so its runs flew `ssd` (docs/traffic.md, "What has
  # run"). Session 31 fixed the merge and reran the arm on its network: it now has the second
  # gain, after `long`'s, so `about` names it second; the combined runs are to be rerun on it.
  combined:
    about: >-
      the rule next_best's combination of the improving options, the larger gain first:
      long + attention + demonstrations + curriculum
    trains_on: one run per seed, through the curriculum's counts to 8, tested on every count
    train_intruders: [8]
    tests_on: every
    curriculum: [1, 2, 3, 4, 6, 8]
    data: data/scenarios_curriculum
    built: true

rules:
  improves:
    text: >-
      An option improves on the base when its seed-mean test score (success rate +
      tune.tie_break_weight x CRR, the ablation's and the tune stage's objective) beats the
      base's on the straight test sets, averaged over 1-4 intruders, the counts both train for.
    counts: [1, 2, 3, 4]            # the straight counts scored (added with the pipeline)
  next_best:
    text: >-
      The improving options are combined into the next `best` by the ablation's selection
      (cdr.study.ablation.select_best: the larger gain first, one left out that sets a key a
      larger gain set or that the params refuse), trained and tested as the base. It replaces
      `best` only if it meets more of the targets' cells below than `best` does; otherwise
      the report says that no option did, with the measurements.
  straight_target:
    text: >-
      Straight, exactly seen traffic, per test count: met when the seed mean of the success
      rate and of CRR are both at least 0.99 at 1, 2, 3 and 4 intruders, and at least 0.95 at
      6 and 8; and the seed mean of the extra path (%) is at most 1.5 times the planner's on
      the same test set. Each count's safety and each count's path is a cell: 12 cells.
    least: {1: 0.99, 2: 0.99, 3: 0.99, 4: 0.99, 6: 0.95, 8: 0.95}  # (added with the pipeline)
    path_factor: 1.5                # x the planner's extra path (added with the pipeline)
  traffic_target:
    text: >-
      Manoeuvring and noisy traffic, per kind and count (4 and 8 intruders): met when the 95%
      stratified bootstrap interval of the policy's seed mean (rliable; the main report's
      intervals) lies entirely above the planner's 95% bootstrap interval over its test
      episodes, on success rate and on CRR both (the main report's rule). Six cells.
    counts: [4, 8]                  # each kind's counts judged (added with the pipeline)
  decision_time:
    text: >-
      Measured in one run on one machine (`cdr bench`, the CPU model beside it): the median
      wall time of one greedy decision (batch 1, one torch thread) of the policy and of the
      planner, on the same episodes at 1, 4 and 8 intruders. Met when the policy's median at
      8 intruders is at most 1.5 times its median at 1 and below the planner's at 8. One cell
      per network, an arm's cell being that of the network its observation feeds, timed on
      one run of an arm that flies it (the stage decision_time names the runs; one cell per
      network added with the option `attention`, the first arm on another network than the
      SSD CNN, before any of its timings; until then one cell stood for every arm).
    counts: [1, 4, 8]               # the counts measured (added with the report's cell)
    growth: 1.5                     # x its median at 1, at most, at 8 (added with the cell)
  failures:
    text: >-
      For every policy and test set: the ablation report's failures table (collision, loss of
      separation, timeout, out of bounds, each a rate with its interval), and the failure rate
      by encounter class (cdr.sim.encounters: head-on, crossing from the left, crossing from
      the right, converging, overtaking). An episode's class is its scenario's: the class of
      the intruder of its first nominal conflict, taken at that conflict's first detection
      (the first decision at which the straight-line detector, env.lookahead_steps ahead,
      predicts it from what the ownship sees), so that every policy is classed on the same
      episodes; scenarios without a nominal conflict are a row of their own. A policy is
      marked one-sided when its failure rates crossing from the left and from the right have
      disjoint 95% Wilson intervals. Described, no cell.
  stability:
    text: >-
      Every cell is recomputed with each seed left out in turn; a cell that any one left-out
      seed changes is marked fragile.

# The matrices that studies/ceiling/dvc.yaml iterates over, derived from the arms above
# (`python -m cdr.study.ceiling`; cdr.study.ceiling.Plan refuses any other): each built arm's
# runs (arm x train_intruders x seeds), each run's tests (cdr.study.ceiling.sets_of), and each
# baseline on the straight sets and on each kind's.
runs:
  base-1-s0: {option: base, intruders: 1, seed: 0, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  base-1-s1: {option: base, intruders: 1, seed: 1, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  base-1-s2: {option: base, intruders: 1, seed: 2, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  base-2-s0: {option: base, intruders: 2, seed: 0, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  base-2-s1: {option: base, intruders: 2, seed: 1, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  base-2-s2: {option: base, intruders: 2, seed: 2, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  base-3-s0: {option: base, intruders: 3, seed: 0, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  base-3-s1: {option: base, intruders: 3, seed: 1, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  base-3-s2: {option: base, intruders: 3, seed: 2, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  base-4-s0: {option: base, intruders: 4, seed: 0, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  base-4-s1: {option: base, intruders: 4, seed: 1, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  base-4-s2: {option: base, intruders: 4, seed: 2, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  long-1-s0: {option: long, intruders: 1, seed: 0, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  long-1-s1: {option: long, intruders: 1, seed: 1, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  long-1-s2: {option: long, intruders: 1, seed: 2, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  long-2-s0: {option: long, intruders: 2, seed: 0, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  long-2-s1: {option: long, intruders: 2, seed: 1, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  long-2-s2: {option: long, intruders: 2, seed: 2, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  long-3-s0: {option: long, intruders: 3, seed: 0, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  long-3-s1: {option: long, intruders: 3, seed: 1, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  long-3-s2: {option: long, intruders: 3, seed: 2, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  long-4-s0: {option: long, intruders: 4, seed: 0, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  long-4-s1: {option: long, intruders: 4, seed: 1, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  long-4-s2: {option: long, intruders: 4, seed: 2, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  dense-8-s0: {option: dense, intruders: 8, seed: 0, data: data/scenarios_dense, train_data: data/scenarios_dense/train_8.parquet}
  dense-8-s1: {option: dense, intruders: 8, seed: 1, data: data/scenarios_dense, train_data: data/scenarios_dense/train_8.parquet}
  dense-8-s2: {option: dense, intruders: 8, seed: 2, data: data/scenarios_dense, train_data: data/scenarios_dense/train_8.parquet}
  curriculum-8-s0: {option: curriculum, intruders: 8, seed: 0, data: data/scenarios_curriculum, train_data: data/scenarios_curriculum}
  curriculum-8-s1: {option: curriculum, intruders: 8, seed: 1, data: data/scenarios_curriculum, train_data: data/scenarios_curriculum}
  curriculum-8-s2: {option: curriculum, intruders: 8, seed: 2, data: data/scenarios_curriculum, train_data: data/scenarios_curriculum}
  attention-1-s0: {option: attention, intruders: 1, seed: 0, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  attention-1-s1: {option: attention, intruders: 1, seed: 1, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  attention-1-s2: {option: attention, intruders: 1, seed: 2, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  attention-2-s0: {option: attention, intruders: 2, seed: 0, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  attention-2-s1: {option: attention, intruders: 2, seed: 1, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  attention-2-s2: {option: attention, intruders: 2, seed: 2, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  attention-3-s0: {option: attention, intruders: 3, seed: 0, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  attention-3-s1: {option: attention, intruders: 3, seed: 1, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  attention-3-s2: {option: attention, intruders: 3, seed: 2, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  attention-4-s0: {option: attention, intruders: 4, seed: 0, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  attention-4-s1: {option: attention, intruders: 4, seed: 1, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  attention-4-s2: {option: attention, intruders: 4, seed: 2, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  demonstrations-1-s0: {option: demonstrations, intruders: 1, seed: 0, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  demonstrations-1-s1: {option: demonstrations, intruders: 1, seed: 1, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  demonstrations-1-s2: {option: demonstrations, intruders: 1, seed: 2, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  demonstrations-2-s0: {option: demonstrations, intruders: 2, seed: 0, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  demonstrations-2-s1: {option: demonstrations, intruders: 2, seed: 1, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  demonstrations-2-s2: {option: demonstrations, intruders: 2, seed: 2, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  demonstrations-3-s0: {option: demonstrations, intruders: 3, seed: 0, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  demonstrations-3-s1: {option: demonstrations, intruders: 3, seed: 1, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  demonstrations-3-s2: {option: demonstrations, intruders: 3, seed: 2, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  demonstrations-4-s0: {option: demonstrations, intruders: 4, seed: 0, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  demonstrations-4-s1: {option: demonstrations, intruders: 4, seed: 1, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  demonstrations-4-s2: {option: demonstrations, intruders: 4, seed: 2, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  pretrain-1-s0: {option: pretrain, intruders: 1, seed: 0, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  pretrain-1-s1: {option: pretrain, intruders: 1, seed: 1, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  pretrain-1-s2: {option: pretrain, intruders: 1, seed: 2, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  pretrain-2-s0: {option: pretrain, intruders: 2, seed: 0, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  pretrain-2-s1: {option: pretrain, intruders: 2, seed: 1, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  pretrain-2-s2: {option: pretrain, intruders: 2, seed: 2, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  pretrain-3-s0: {option: pretrain, intruders: 3, seed: 0, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  pretrain-3-s1: {option: pretrain, intruders: 3, seed: 1, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  pretrain-3-s2: {option: pretrain, intruders: 3, seed: 2, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  pretrain-4-s0: {option: pretrain, intruders: 4, seed: 0, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  pretrain-4-s1: {option: pretrain, intruders: 4, seed: 1, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  pretrain-4-s2: {option: pretrain, intruders: 4, seed: 2, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  manoeuvring-1-s0: {option: manoeuvring, intruders: 1, seed: 0, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  manoeuvring-1-s1: {option: manoeuvring, intruders: 1, seed: 1, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  manoeuvring-1-s2: {option: manoeuvring, intruders: 1, seed: 2, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  manoeuvring-2-s0: {option: manoeuvring, intruders: 2, seed: 0, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  manoeuvring-2-s1: {option: manoeuvring, intruders: 2, seed: 1, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  manoeuvring-2-s2: {option: manoeuvring, intruders: 2, seed: 2, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  manoeuvring-3-s0: {option: manoeuvring, intruders: 3, seed: 0, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  manoeuvring-3-s1: {option: manoeuvring, intruders: 3, seed: 1, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  manoeuvring-3-s2: {option: manoeuvring, intruders: 3, seed: 2, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  manoeuvring-4-s0: {option: manoeuvring, intruders: 4, seed: 0, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  manoeuvring-4-s1: {option: manoeuvring, intruders: 4, seed: 1, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  manoeuvring-4-s2: {option: manoeuvring, intruders: 4, seed: 2, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  radar-1-s0: {option: radar, intruders: 1, seed: 0, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  radar-1-s1: {option: radar, intruders: 1, seed: 1, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  radar-1-s2: {option: radar, intruders: 1, seed: 2, data: data/scenarios, train_data: data/scenarios/train_1.parquet}
  radar-2-s0: {option: radar, intruders: 2, seed: 0, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  radar-2-s1: {option: radar, intruders: 2, seed: 1, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  radar-2-s2: {option: radar, intruders: 2, seed: 2, data: data/scenarios, train_data: data/scenarios/train_2.parquet}
  radar-3-s0: {option: radar, intruders: 3, seed: 0, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  radar-3-s1: {option: radar, intruders: 3, seed: 1, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  radar-3-s2: {option: radar, intruders: 3, seed: 2, data: data/scenarios, train_data: data/scenarios/train_3.parquet}
  radar-4-s0: {option: radar, intruders: 4, seed: 0, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  radar-4-s1: {option: radar, intruders: 4, seed: 1, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  radar-4-s2: {option: radar, intruders: 4, seed: 2, data: data/scenarios, train_data: data/scenarios/train_4.parquet}
  combined-8-s0: {option: combined, intruders: 8, seed: 0, data: data/scenarios_curriculum, train_data: data/scenarios_curriculum}
  combined-8-s1: {option: combined, intruders: 8, seed: 1, data: data/scenarios_curriculum, train_data: data/scenarios_curriculum}
  combined-8-s2: {option: combined, intruders: 8, seed: 2, data: data/scenarios_curriculum, train_data: data/scenarios_curriculum}
tests:
  base-1-s0-straight-1: {option: base, intruders: 1, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  base-1-s0-manoeuvring-1: {option: base, intruders: 1, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  base-1-s0-adsb-1: {option: base, intruders: 1, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  base-1-s0-radar-1: {option: base, intruders: 1, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  base-1-s1-straight-1: {option: base, intruders: 1, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  base-1-s1-manoeuvring-1: {option: base, intruders: 1, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  base-1-s1-adsb-1: {option: base, intruders: 1, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  base-1-s1-radar-1: {option: base, intruders: 1, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  base-1-s2-straight-1: {option: base, intruders: 1, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  base-1-s2-manoeuvring-1: {option: base, intruders: 1, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  base-1-s2-adsb-1: {option: base, intruders: 1, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  base-1-s2-radar-1: {option: base, intruders: 1, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  base-2-s0-straight-2: {option: base, intruders: 2, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  base-2-s1-straight-2: {option: base, intruders: 2, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  base-2-s2-straight-2: {option: base, intruders: 2, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  base-3-s0-straight-3: {option: base, intruders: 3, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  base-3-s1-straight-3: {option: base, intruders: 3, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  base-3-s2-straight-3: {option: base, intruders: 3, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  base-4-s0-straight-4: {option: base, intruders: 4, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  base-4-s0-straight-6: {option: base, intruders: 4, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  base-4-s0-straight-8: {option: base, intruders: 4, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  base-4-s0-manoeuvring-4: {option: base, intruders: 4, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  base-4-s0-manoeuvring-8: {option: base, intruders: 4, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  base-4-s0-adsb-4: {option: base, intruders: 4, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  base-4-s0-adsb-8: {option: base, intruders: 4, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  base-4-s0-radar-4: {option: base, intruders: 4, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  base-4-s0-radar-8: {option: base, intruders: 4, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  base-4-s1-straight-4: {option: base, intruders: 4, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  base-4-s1-straight-6: {option: base, intruders: 4, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  base-4-s1-straight-8: {option: base, intruders: 4, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  base-4-s1-manoeuvring-4: {option: base, intruders: 4, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  base-4-s1-manoeuvring-8: {option: base, intruders: 4, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  base-4-s1-adsb-4: {option: base, intruders: 4, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  base-4-s1-adsb-8: {option: base, intruders: 4, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  base-4-s1-radar-4: {option: base, intruders: 4, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  base-4-s1-radar-8: {option: base, intruders: 4, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  base-4-s2-straight-4: {option: base, intruders: 4, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  base-4-s2-straight-6: {option: base, intruders: 4, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  base-4-s2-straight-8: {option: base, intruders: 4, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  base-4-s2-manoeuvring-4: {option: base, intruders: 4, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  base-4-s2-manoeuvring-8: {option: base, intruders: 4, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  base-4-s2-adsb-4: {option: base, intruders: 4, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  base-4-s2-adsb-8: {option: base, intruders: 4, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  base-4-s2-radar-4: {option: base, intruders: 4, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  base-4-s2-radar-8: {option: base, intruders: 4, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  long-1-s0-straight-1: {option: long, intruders: 1, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  long-1-s0-manoeuvring-1: {option: long, intruders: 1, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  long-1-s0-adsb-1: {option: long, intruders: 1, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  long-1-s0-radar-1: {option: long, intruders: 1, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  long-1-s1-straight-1: {option: long, intruders: 1, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  long-1-s1-manoeuvring-1: {option: long, intruders: 1, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  long-1-s1-adsb-1: {option: long, intruders: 1, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  long-1-s1-radar-1: {option: long, intruders: 1, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  long-1-s2-straight-1: {option: long, intruders: 1, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  long-1-s2-manoeuvring-1: {option: long, intruders: 1, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  long-1-s2-adsb-1: {option: long, intruders: 1, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  long-1-s2-radar-1: {option: long, intruders: 1, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  long-2-s0-straight-2: {option: long, intruders: 2, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  long-2-s1-straight-2: {option: long, intruders: 2, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  long-2-s2-straight-2: {option: long, intruders: 2, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  long-3-s0-straight-3: {option: long, intruders: 3, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  long-3-s1-straight-3: {option: long, intruders: 3, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  long-3-s2-straight-3: {option: long, intruders: 3, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  long-4-s0-straight-4: {option: long, intruders: 4, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  long-4-s0-straight-6: {option: long, intruders: 4, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  long-4-s0-straight-8: {option: long, intruders: 4, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  long-4-s0-manoeuvring-4: {option: long, intruders: 4, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  long-4-s0-manoeuvring-8: {option: long, intruders: 4, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  long-4-s0-adsb-4: {option: long, intruders: 4, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  long-4-s0-adsb-8: {option: long, intruders: 4, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  long-4-s0-radar-4: {option: long, intruders: 4, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  long-4-s0-radar-8: {option: long, intruders: 4, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  long-4-s1-straight-4: {option: long, intruders: 4, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  long-4-s1-straight-6: {option: long, intruders: 4, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  long-4-s1-straight-8: {option: long, intruders: 4, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  long-4-s1-manoeuvring-4: {option: long, intruders: 4, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  long-4-s1-manoeuvring-8: {option: long, intruders: 4, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  long-4-s1-adsb-4: {option: long, intruders: 4, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  long-4-s1-adsb-8: {option: long, intruders: 4, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  long-4-s1-radar-4: {option: long, intruders: 4, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  long-4-s1-radar-8: {option: long, intruders: 4, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  long-4-s2-straight-4: {option: long, intruders: 4, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  long-4-s2-straight-6: {option: long, intruders: 4, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  long-4-s2-straight-8: {option: long, intruders: 4, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  long-4-s2-manoeuvring-4: {option: long, intruders: 4, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  long-4-s2-manoeuvring-8: {option: long, intruders: 4, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  long-4-s2-adsb-4: {option: long, intruders: 4, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  long-4-s2-adsb-8: {option: long, intruders: 4, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  long-4-s2-radar-4: {option: long, intruders: 4, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  long-4-s2-radar-8: {option: long, intruders: 4, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  dense-8-s0-straight-1: {option: dense, intruders: 8, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  dense-8-s0-straight-2: {option: dense, intruders: 8, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  dense-8-s0-straight-3: {option: dense, intruders: 8, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  dense-8-s0-straight-4: {option: dense, intruders: 8, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  dense-8-s0-straight-6: {option: dense, intruders: 8, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  dense-8-s0-straight-8: {option: dense, intruders: 8, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  dense-8-s0-manoeuvring-1: {option: dense, intruders: 8, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  dense-8-s0-manoeuvring-4: {option: dense, intruders: 8, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  dense-8-s0-manoeuvring-8: {option: dense, intruders: 8, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  dense-8-s0-adsb-1: {option: dense, intruders: 8, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  dense-8-s0-adsb-4: {option: dense, intruders: 8, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  dense-8-s0-adsb-8: {option: dense, intruders: 8, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  dense-8-s0-radar-1: {option: dense, intruders: 8, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  dense-8-s0-radar-4: {option: dense, intruders: 8, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  dense-8-s0-radar-8: {option: dense, intruders: 8, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  dense-8-s1-straight-1: {option: dense, intruders: 8, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  dense-8-s1-straight-2: {option: dense, intruders: 8, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  dense-8-s1-straight-3: {option: dense, intruders: 8, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  dense-8-s1-straight-4: {option: dense, intruders: 8, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  dense-8-s1-straight-6: {option: dense, intruders: 8, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  dense-8-s1-straight-8: {option: dense, intruders: 8, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  dense-8-s1-manoeuvring-1: {option: dense, intruders: 8, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  dense-8-s1-manoeuvring-4: {option: dense, intruders: 8, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  dense-8-s1-manoeuvring-8: {option: dense, intruders: 8, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  dense-8-s1-adsb-1: {option: dense, intruders: 8, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  dense-8-s1-adsb-4: {option: dense, intruders: 8, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  dense-8-s1-adsb-8: {option: dense, intruders: 8, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  dense-8-s1-radar-1: {option: dense, intruders: 8, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  dense-8-s1-radar-4: {option: dense, intruders: 8, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  dense-8-s1-radar-8: {option: dense, intruders: 8, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  dense-8-s2-straight-1: {option: dense, intruders: 8, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  dense-8-s2-straight-2: {option: dense, intruders: 8, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  dense-8-s2-straight-3: {option: dense, intruders: 8, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  dense-8-s2-straight-4: {option: dense, intruders: 8, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  dense-8-s2-straight-6: {option: dense, intruders: 8, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  dense-8-s2-straight-8: {option: dense, intruders: 8, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  dense-8-s2-manoeuvring-1: {option: dense, intruders: 8, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  dense-8-s2-manoeuvring-4: {option: dense, intruders: 8, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  dense-8-s2-manoeuvring-8: {option: dense, intruders: 8, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  dense-8-s2-adsb-1: {option: dense, intruders: 8, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  dense-8-s2-adsb-4: {option: dense, intruders: 8, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  dense-8-s2-adsb-8: {option: dense, intruders: 8, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  dense-8-s2-radar-1: {option: dense, intruders: 8, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  dense-8-s2-radar-4: {option: dense, intruders: 8, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  dense-8-s2-radar-8: {option: dense, intruders: 8, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  curriculum-8-s0-straight-1: {option: curriculum, intruders: 8, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  curriculum-8-s0-straight-2: {option: curriculum, intruders: 8, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  curriculum-8-s0-straight-3: {option: curriculum, intruders: 8, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  curriculum-8-s0-straight-4: {option: curriculum, intruders: 8, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  curriculum-8-s0-straight-6: {option: curriculum, intruders: 8, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  curriculum-8-s0-straight-8: {option: curriculum, intruders: 8, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  curriculum-8-s0-manoeuvring-1: {option: curriculum, intruders: 8, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  curriculum-8-s0-manoeuvring-4: {option: curriculum, intruders: 8, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  curriculum-8-s0-manoeuvring-8: {option: curriculum, intruders: 8, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  curriculum-8-s0-adsb-1: {option: curriculum, intruders: 8, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  curriculum-8-s0-adsb-4: {option: curriculum, intruders: 8, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  curriculum-8-s0-adsb-8: {option: curriculum, intruders: 8, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  curriculum-8-s0-radar-1: {option: curriculum, intruders: 8, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  curriculum-8-s0-radar-4: {option: curriculum, intruders: 8, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  curriculum-8-s0-radar-8: {option: curriculum, intruders: 8, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  curriculum-8-s1-straight-1: {option: curriculum, intruders: 8, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  curriculum-8-s1-straight-2: {option: curriculum, intruders: 8, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  curriculum-8-s1-straight-3: {option: curriculum, intruders: 8, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  curriculum-8-s1-straight-4: {option: curriculum, intruders: 8, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  curriculum-8-s1-straight-6: {option: curriculum, intruders: 8, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  curriculum-8-s1-straight-8: {option: curriculum, intruders: 8, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  curriculum-8-s1-manoeuvring-1: {option: curriculum, intruders: 8, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  curriculum-8-s1-manoeuvring-4: {option: curriculum, intruders: 8, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  curriculum-8-s1-manoeuvring-8: {option: curriculum, intruders: 8, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  curriculum-8-s1-adsb-1: {option: curriculum, intruders: 8, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  curriculum-8-s1-adsb-4: {option: curriculum, intruders: 8, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  curriculum-8-s1-adsb-8: {option: curriculum, intruders: 8, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  curriculum-8-s1-radar-1: {option: curriculum, intruders: 8, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  curriculum-8-s1-radar-4: {option: curriculum, intruders: 8, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  curriculum-8-s1-radar-8: {option: curriculum, intruders: 8, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  curriculum-8-s2-straight-1: {option: curriculum, intruders: 8, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  curriculum-8-s2-straight-2: {option: curriculum, intruders: 8, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  curriculum-8-s2-straight-3: {option: curriculum, intruders: 8, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  curriculum-8-s2-straight-4: {option: curriculum, intruders: 8, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  curriculum-8-s2-straight-6: {option: curriculum, intruders: 8, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  curriculum-8-s2-straight-8: {option: curriculum, intruders: 8, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  curriculum-8-s2-manoeuvring-1: {option: curriculum, intruders: 8, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  curriculum-8-s2-manoeuvring-4: {option: curriculum, intruders: 8, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  curriculum-8-s2-manoeuvring-8: {option: curriculum, intruders: 8, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  curriculum-8-s2-adsb-1: {option: curriculum, intruders: 8, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  curriculum-8-s2-adsb-4: {option: curriculum, intruders: 8, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  curriculum-8-s2-adsb-8: {option: curriculum, intruders: 8, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  curriculum-8-s2-radar-1: {option: curriculum, intruders: 8, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  curriculum-8-s2-radar-4: {option: curriculum, intruders: 8, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  curriculum-8-s2-radar-8: {option: curriculum, intruders: 8, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  attention-1-s0-straight-1: {option: attention, intruders: 1, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  attention-1-s0-manoeuvring-1: {option: attention, intruders: 1, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  attention-1-s0-adsb-1: {option: attention, intruders: 1, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  attention-1-s0-radar-1: {option: attention, intruders: 1, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  attention-1-s1-straight-1: {option: attention, intruders: 1, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  attention-1-s1-manoeuvring-1: {option: attention, intruders: 1, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  attention-1-s1-adsb-1: {option: attention, intruders: 1, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  attention-1-s1-radar-1: {option: attention, intruders: 1, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  attention-1-s2-straight-1: {option: attention, intruders: 1, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  attention-1-s2-manoeuvring-1: {option: attention, intruders: 1, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  attention-1-s2-adsb-1: {option: attention, intruders: 1, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  attention-1-s2-radar-1: {option: attention, intruders: 1, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  attention-2-s0-straight-2: {option: attention, intruders: 2, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  attention-2-s1-straight-2: {option: attention, intruders: 2, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  attention-2-s2-straight-2: {option: attention, intruders: 2, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  attention-3-s0-straight-3: {option: attention, intruders: 3, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  attention-3-s1-straight-3: {option: attention, intruders: 3, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  attention-3-s2-straight-3: {option: attention, intruders: 3, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  attention-4-s0-straight-4: {option: attention, intruders: 4, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  attention-4-s0-straight-6: {option: attention, intruders: 4, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  attention-4-s0-straight-8: {option: attention, intruders: 4, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  attention-4-s0-manoeuvring-4: {option: attention, intruders: 4, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  attention-4-s0-manoeuvring-8: {option: attention, intruders: 4, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  attention-4-s0-adsb-4: {option: attention, intruders: 4, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  attention-4-s0-adsb-8: {option: attention, intruders: 4, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  attention-4-s0-radar-4: {option: attention, intruders: 4, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  attention-4-s0-radar-8: {option: attention, intruders: 4, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  attention-4-s1-straight-4: {option: attention, intruders: 4, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  attention-4-s1-straight-6: {option: attention, intruders: 4, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  attention-4-s1-straight-8: {option: attention, intruders: 4, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  attention-4-s1-manoeuvring-4: {option: attention, intruders: 4, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  attention-4-s1-manoeuvring-8: {option: attention, intruders: 4, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  attention-4-s1-adsb-4: {option: attention, intruders: 4, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  attention-4-s1-adsb-8: {option: attention, intruders: 4, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  attention-4-s1-radar-4: {option: attention, intruders: 4, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  attention-4-s1-radar-8: {option: attention, intruders: 4, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  attention-4-s2-straight-4: {option: attention, intruders: 4, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  attention-4-s2-straight-6: {option: attention, intruders: 4, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  attention-4-s2-straight-8: {option: attention, intruders: 4, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  attention-4-s2-manoeuvring-4: {option: attention, intruders: 4, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  attention-4-s2-manoeuvring-8: {option: attention, intruders: 4, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  attention-4-s2-adsb-4: {option: attention, intruders: 4, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  attention-4-s2-adsb-8: {option: attention, intruders: 4, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  attention-4-s2-radar-4: {option: attention, intruders: 4, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  attention-4-s2-radar-8: {option: attention, intruders: 4, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  demonstrations-1-s0-straight-1: {option: demonstrations, intruders: 1, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  demonstrations-1-s0-manoeuvring-1: {option: demonstrations, intruders: 1, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  demonstrations-1-s0-adsb-1: {option: demonstrations, intruders: 1, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  demonstrations-1-s0-radar-1: {option: demonstrations, intruders: 1, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  demonstrations-1-s1-straight-1: {option: demonstrations, intruders: 1, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  demonstrations-1-s1-manoeuvring-1: {option: demonstrations, intruders: 1, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  demonstrations-1-s1-adsb-1: {option: demonstrations, intruders: 1, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  demonstrations-1-s1-radar-1: {option: demonstrations, intruders: 1, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  demonstrations-1-s2-straight-1: {option: demonstrations, intruders: 1, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  demonstrations-1-s2-manoeuvring-1: {option: demonstrations, intruders: 1, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  demonstrations-1-s2-adsb-1: {option: demonstrations, intruders: 1, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  demonstrations-1-s2-radar-1: {option: demonstrations, intruders: 1, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  demonstrations-2-s0-straight-2: {option: demonstrations, intruders: 2, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  demonstrations-2-s1-straight-2: {option: demonstrations, intruders: 2, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  demonstrations-2-s2-straight-2: {option: demonstrations, intruders: 2, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  demonstrations-3-s0-straight-3: {option: demonstrations, intruders: 3, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  demonstrations-3-s1-straight-3: {option: demonstrations, intruders: 3, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  demonstrations-3-s2-straight-3: {option: demonstrations, intruders: 3, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  demonstrations-4-s0-straight-4: {option: demonstrations, intruders: 4, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  demonstrations-4-s0-straight-6: {option: demonstrations, intruders: 4, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  demonstrations-4-s0-straight-8: {option: demonstrations, intruders: 4, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  demonstrations-4-s0-manoeuvring-4: {option: demonstrations, intruders: 4, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  demonstrations-4-s0-manoeuvring-8: {option: demonstrations, intruders: 4, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  demonstrations-4-s0-adsb-4: {option: demonstrations, intruders: 4, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  demonstrations-4-s0-adsb-8: {option: demonstrations, intruders: 4, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  demonstrations-4-s0-radar-4: {option: demonstrations, intruders: 4, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  demonstrations-4-s0-radar-8: {option: demonstrations, intruders: 4, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  demonstrations-4-s1-straight-4: {option: demonstrations, intruders: 4, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  demonstrations-4-s1-straight-6: {option: demonstrations, intruders: 4, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  demonstrations-4-s1-straight-8: {option: demonstrations, intruders: 4, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  demonstrations-4-s1-manoeuvring-4: {option: demonstrations, intruders: 4, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  demonstrations-4-s1-manoeuvring-8: {option: demonstrations, intruders: 4, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  demonstrations-4-s1-adsb-4: {option: demonstrations, intruders: 4, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  demonstrations-4-s1-adsb-8: {option: demonstrations, intruders: 4, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  demonstrations-4-s1-radar-4: {option: demonstrations, intruders: 4, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  demonstrations-4-s1-radar-8: {option: demonstrations, intruders: 4, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  demonstrations-4-s2-straight-4: {option: demonstrations, intruders: 4, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  demonstrations-4-s2-straight-6: {option: demonstrations, intruders: 4, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  demonstrations-4-s2-straight-8: {option: demonstrations, intruders: 4, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  demonstrations-4-s2-manoeuvring-4: {option: demonstrations, intruders: 4, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  demonstrations-4-s2-manoeuvring-8: {option: demonstrations, intruders: 4, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  demonstrations-4-s2-adsb-4: {option: demonstrations, intruders: 4, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  demonstrations-4-s2-adsb-8: {option: demonstrations, intruders: 4, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  demonstrations-4-s2-radar-4: {option: demonstrations, intruders: 4, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  demonstrations-4-s2-radar-8: {option: demonstrations, intruders: 4, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  pretrain-1-s0-straight-1: {option: pretrain, intruders: 1, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  pretrain-1-s0-manoeuvring-1: {option: pretrain, intruders: 1, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  pretrain-1-s0-adsb-1: {option: pretrain, intruders: 1, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  pretrain-1-s0-radar-1: {option: pretrain, intruders: 1, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  pretrain-1-s1-straight-1: {option: pretrain, intruders: 1, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  pretrain-1-s1-manoeuvring-1: {option: pretrain, intruders: 1, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  pretrain-1-s1-adsb-1: {option: pretrain, intruders: 1, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  pretrain-1-s1-radar-1: {option: pretrain, intruders: 1, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  pretrain-1-s2-straight-1: {option: pretrain, intruders: 1, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  pretrain-1-s2-manoeuvring-1: {option: pretrain, intruders: 1, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  pretrain-1-s2-adsb-1: {option: pretrain, intruders: 1, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  pretrain-1-s2-radar-1: {option: pretrain, intruders: 1, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  pretrain-2-s0-straight-2: {option: pretrain, intruders: 2, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  pretrain-2-s1-straight-2: {option: pretrain, intruders: 2, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  pretrain-2-s2-straight-2: {option: pretrain, intruders: 2, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  pretrain-3-s0-straight-3: {option: pretrain, intruders: 3, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  pretrain-3-s1-straight-3: {option: pretrain, intruders: 3, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  pretrain-3-s2-straight-3: {option: pretrain, intruders: 3, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  pretrain-4-s0-straight-4: {option: pretrain, intruders: 4, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  pretrain-4-s0-straight-6: {option: pretrain, intruders: 4, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  pretrain-4-s0-straight-8: {option: pretrain, intruders: 4, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  pretrain-4-s0-manoeuvring-4: {option: pretrain, intruders: 4, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  pretrain-4-s0-manoeuvring-8: {option: pretrain, intruders: 4, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  pretrain-4-s0-adsb-4: {option: pretrain, intruders: 4, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  pretrain-4-s0-adsb-8: {option: pretrain, intruders: 4, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  pretrain-4-s0-radar-4: {option: pretrain, intruders: 4, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  pretrain-4-s0-radar-8: {option: pretrain, intruders: 4, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  pretrain-4-s1-straight-4: {option: pretrain, intruders: 4, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  pretrain-4-s1-straight-6: {option: pretrain, intruders: 4, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  pretrain-4-s1-straight-8: {option: pretrain, intruders: 4, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  pretrain-4-s1-manoeuvring-4: {option: pretrain, intruders: 4, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  pretrain-4-s1-manoeuvring-8: {option: pretrain, intruders: 4, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  pretrain-4-s1-adsb-4: {option: pretrain, intruders: 4, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  pretrain-4-s1-adsb-8: {option: pretrain, intruders: 4, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  pretrain-4-s1-radar-4: {option: pretrain, intruders: 4, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  pretrain-4-s1-radar-8: {option: pretrain, intruders: 4, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  pretrain-4-s2-straight-4: {option: pretrain, intruders: 4, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  pretrain-4-s2-straight-6: {option: pretrain, intruders: 4, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  pretrain-4-s2-straight-8: {option: pretrain, intruders: 4, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  pretrain-4-s2-manoeuvring-4: {option: pretrain, intruders: 4, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  pretrain-4-s2-manoeuvring-8: {option: pretrain, intruders: 4, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  pretrain-4-s2-adsb-4: {option: pretrain, intruders: 4, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  pretrain-4-s2-adsb-8: {option: pretrain, intruders: 4, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  pretrain-4-s2-radar-4: {option: pretrain, intruders: 4, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  pretrain-4-s2-radar-8: {option: pretrain, intruders: 4, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  manoeuvring-1-s0-straight-1: {option: manoeuvring, intruders: 1, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  manoeuvring-1-s0-manoeuvring-1: {option: manoeuvring, intruders: 1, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  manoeuvring-1-s0-adsb-1: {option: manoeuvring, intruders: 1, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  manoeuvring-1-s0-radar-1: {option: manoeuvring, intruders: 1, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  manoeuvring-1-s1-straight-1: {option: manoeuvring, intruders: 1, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  manoeuvring-1-s1-manoeuvring-1: {option: manoeuvring, intruders: 1, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  manoeuvring-1-s1-adsb-1: {option: manoeuvring, intruders: 1, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  manoeuvring-1-s1-radar-1: {option: manoeuvring, intruders: 1, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  manoeuvring-1-s2-straight-1: {option: manoeuvring, intruders: 1, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  manoeuvring-1-s2-manoeuvring-1: {option: manoeuvring, intruders: 1, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  manoeuvring-1-s2-adsb-1: {option: manoeuvring, intruders: 1, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  manoeuvring-1-s2-radar-1: {option: manoeuvring, intruders: 1, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  manoeuvring-2-s0-straight-2: {option: manoeuvring, intruders: 2, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  manoeuvring-2-s1-straight-2: {option: manoeuvring, intruders: 2, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  manoeuvring-2-s2-straight-2: {option: manoeuvring, intruders: 2, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  manoeuvring-3-s0-straight-3: {option: manoeuvring, intruders: 3, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  manoeuvring-3-s1-straight-3: {option: manoeuvring, intruders: 3, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  manoeuvring-3-s2-straight-3: {option: manoeuvring, intruders: 3, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  manoeuvring-4-s0-straight-4: {option: manoeuvring, intruders: 4, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  manoeuvring-4-s0-straight-6: {option: manoeuvring, intruders: 4, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  manoeuvring-4-s0-straight-8: {option: manoeuvring, intruders: 4, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  manoeuvring-4-s0-manoeuvring-4: {option: manoeuvring, intruders: 4, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  manoeuvring-4-s0-manoeuvring-8: {option: manoeuvring, intruders: 4, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  manoeuvring-4-s0-adsb-4: {option: manoeuvring, intruders: 4, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  manoeuvring-4-s0-adsb-8: {option: manoeuvring, intruders: 4, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  manoeuvring-4-s0-radar-4: {option: manoeuvring, intruders: 4, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  manoeuvring-4-s0-radar-8: {option: manoeuvring, intruders: 4, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  manoeuvring-4-s1-straight-4: {option: manoeuvring, intruders: 4, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  manoeuvring-4-s1-straight-6: {option: manoeuvring, intruders: 4, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  manoeuvring-4-s1-straight-8: {option: manoeuvring, intruders: 4, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  manoeuvring-4-s1-manoeuvring-4: {option: manoeuvring, intruders: 4, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  manoeuvring-4-s1-manoeuvring-8: {option: manoeuvring, intruders: 4, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  manoeuvring-4-s1-adsb-4: {option: manoeuvring, intruders: 4, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  manoeuvring-4-s1-adsb-8: {option: manoeuvring, intruders: 4, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  manoeuvring-4-s1-radar-4: {option: manoeuvring, intruders: 4, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  manoeuvring-4-s1-radar-8: {option: manoeuvring, intruders: 4, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  manoeuvring-4-s2-straight-4: {option: manoeuvring, intruders: 4, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  manoeuvring-4-s2-straight-6: {option: manoeuvring, intruders: 4, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  manoeuvring-4-s2-straight-8: {option: manoeuvring, intruders: 4, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  manoeuvring-4-s2-manoeuvring-4: {option: manoeuvring, intruders: 4, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  manoeuvring-4-s2-manoeuvring-8: {option: manoeuvring, intruders: 4, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  manoeuvring-4-s2-adsb-4: {option: manoeuvring, intruders: 4, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  manoeuvring-4-s2-adsb-8: {option: manoeuvring, intruders: 4, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  manoeuvring-4-s2-radar-4: {option: manoeuvring, intruders: 4, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  manoeuvring-4-s2-radar-8: {option: manoeuvring, intruders: 4, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  radar-1-s0-straight-1: {option: radar, intruders: 1, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  radar-1-s0-manoeuvring-1: {option: radar, intruders: 1, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  radar-1-s0-adsb-1: {option: radar, intruders: 1, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  radar-1-s0-radar-1: {option: radar, intruders: 1, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  radar-1-s1-straight-1: {option: radar, intruders: 1, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  radar-1-s1-manoeuvring-1: {option: radar, intruders: 1, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  radar-1-s1-adsb-1: {option: radar, intruders: 1, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  radar-1-s1-radar-1: {option: radar, intruders: 1, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  radar-1-s2-straight-1: {option: radar, intruders: 1, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  radar-1-s2-manoeuvring-1: {option: radar, intruders: 1, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  radar-1-s2-adsb-1: {option: radar, intruders: 1, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  radar-1-s2-radar-1: {option: radar, intruders: 1, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  radar-2-s0-straight-2: {option: radar, intruders: 2, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  radar-2-s1-straight-2: {option: radar, intruders: 2, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  radar-2-s2-straight-2: {option: radar, intruders: 2, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  radar-3-s0-straight-3: {option: radar, intruders: 3, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  radar-3-s1-straight-3: {option: radar, intruders: 3, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  radar-3-s2-straight-3: {option: radar, intruders: 3, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  radar-4-s0-straight-4: {option: radar, intruders: 4, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  radar-4-s0-straight-6: {option: radar, intruders: 4, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  radar-4-s0-straight-8: {option: radar, intruders: 4, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  radar-4-s0-manoeuvring-4: {option: radar, intruders: 4, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  radar-4-s0-manoeuvring-8: {option: radar, intruders: 4, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  radar-4-s0-adsb-4: {option: radar, intruders: 4, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  radar-4-s0-adsb-8: {option: radar, intruders: 4, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  radar-4-s0-radar-4: {option: radar, intruders: 4, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  radar-4-s0-radar-8: {option: radar, intruders: 4, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  radar-4-s1-straight-4: {option: radar, intruders: 4, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  radar-4-s1-straight-6: {option: radar, intruders: 4, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  radar-4-s1-straight-8: {option: radar, intruders: 4, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  radar-4-s1-manoeuvring-4: {option: radar, intruders: 4, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  radar-4-s1-manoeuvring-8: {option: radar, intruders: 4, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  radar-4-s1-adsb-4: {option: radar, intruders: 4, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  radar-4-s1-adsb-8: {option: radar, intruders: 4, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  radar-4-s1-radar-4: {option: radar, intruders: 4, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  radar-4-s1-radar-8: {option: radar, intruders: 4, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  radar-4-s2-straight-4: {option: radar, intruders: 4, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  radar-4-s2-straight-6: {option: radar, intruders: 4, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  radar-4-s2-straight-8: {option: radar, intruders: 4, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  radar-4-s2-manoeuvring-4: {option: radar, intruders: 4, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  radar-4-s2-manoeuvring-8: {option: radar, intruders: 4, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  radar-4-s2-adsb-4: {option: radar, intruders: 4, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  radar-4-s2-adsb-8: {option: radar, intruders: 4, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  radar-4-s2-radar-4: {option: radar, intruders: 4, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  radar-4-s2-radar-8: {option: radar, intruders: 4, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  combined-8-s0-straight-1: {option: combined, intruders: 8, seed: 0, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  combined-8-s0-straight-2: {option: combined, intruders: 8, seed: 0, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  combined-8-s0-straight-3: {option: combined, intruders: 8, seed: 0, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  combined-8-s0-straight-4: {option: combined, intruders: 8, seed: 0, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  combined-8-s0-straight-6: {option: combined, intruders: 8, seed: 0, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  combined-8-s0-straight-8: {option: combined, intruders: 8, seed: 0, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  combined-8-s0-manoeuvring-1: {option: combined, intruders: 8, seed: 0, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  combined-8-s0-manoeuvring-4: {option: combined, intruders: 8, seed: 0, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  combined-8-s0-manoeuvring-8: {option: combined, intruders: 8, seed: 0, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  combined-8-s0-adsb-1: {option: combined, intruders: 8, seed: 0, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  combined-8-s0-adsb-4: {option: combined, intruders: 8, seed: 0, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  combined-8-s0-adsb-8: {option: combined, intruders: 8, seed: 0, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  combined-8-s0-radar-1: {option: combined, intruders: 8, seed: 0, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  combined-8-s0-radar-4: {option: combined, intruders: 8, seed: 0, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  combined-8-s0-radar-8: {option: combined, intruders: 8, seed: 0, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  combined-8-s1-straight-1: {option: combined, intruders: 8, seed: 1, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  combined-8-s1-straight-2: {option: combined, intruders: 8, seed: 1, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  combined-8-s1-straight-3: {option: combined, intruders: 8, seed: 1, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  combined-8-s1-straight-4: {option: combined, intruders: 8, seed: 1, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  combined-8-s1-straight-6: {option: combined, intruders: 8, seed: 1, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  combined-8-s1-straight-8: {option: combined, intruders: 8, seed: 1, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  combined-8-s1-manoeuvring-1: {option: combined, intruders: 8, seed: 1, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  combined-8-s1-manoeuvring-4: {option: combined, intruders: 8, seed: 1, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  combined-8-s1-manoeuvring-8: {option: combined, intruders: 8, seed: 1, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  combined-8-s1-adsb-1: {option: combined, intruders: 8, seed: 1, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  combined-8-s1-adsb-4: {option: combined, intruders: 8, seed: 1, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  combined-8-s1-adsb-8: {option: combined, intruders: 8, seed: 1, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  combined-8-s1-radar-1: {option: combined, intruders: 8, seed: 1, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  combined-8-s1-radar-4: {option: combined, intruders: 8, seed: 1, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  combined-8-s1-radar-8: {option: combined, intruders: 8, seed: 1, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
  combined-8-s2-straight-1: {option: combined, intruders: 8, seed: 2, set: straight, n: 1, scenarios: data/scenarios/test_1.parquet}
  combined-8-s2-straight-2: {option: combined, intruders: 8, seed: 2, set: straight, n: 2, scenarios: data/scenarios/test_2.parquet}
  combined-8-s2-straight-3: {option: combined, intruders: 8, seed: 2, set: straight, n: 3, scenarios: data/scenarios/test_3.parquet}
  combined-8-s2-straight-4: {option: combined, intruders: 8, seed: 2, set: straight, n: 4, scenarios: data/scenarios/test_4.parquet}
  combined-8-s2-straight-6: {option: combined, intruders: 8, seed: 2, set: straight, n: 6, scenarios: data/scenarios/test_6.parquet}
  combined-8-s2-straight-8: {option: combined, intruders: 8, seed: 2, set: straight, n: 8, scenarios: data/scenarios/test_8.parquet}
  combined-8-s2-manoeuvring-1: {option: combined, intruders: 8, seed: 2, set: manoeuvring, n: 1, scenarios: data/scenarios_traffic/manoeuvring/test_1.parquet}
  combined-8-s2-manoeuvring-4: {option: combined, intruders: 8, seed: 2, set: manoeuvring, n: 4, scenarios: data/scenarios_traffic/manoeuvring/test_4.parquet}
  combined-8-s2-manoeuvring-8: {option: combined, intruders: 8, seed: 2, set: manoeuvring, n: 8, scenarios: data/scenarios_traffic/manoeuvring/test_8.parquet}
  combined-8-s2-adsb-1: {option: combined, intruders: 8, seed: 2, set: adsb, n: 1, scenarios: data/scenarios_traffic/adsb/test_1.parquet}
  combined-8-s2-adsb-4: {option: combined, intruders: 8, seed: 2, set: adsb, n: 4, scenarios: data/scenarios_traffic/adsb/test_4.parquet}
  combined-8-s2-adsb-8: {option: combined, intruders: 8, seed: 2, set: adsb, n: 8, scenarios: data/scenarios_traffic/adsb/test_8.parquet}
  combined-8-s2-radar-1: {option: combined, intruders: 8, seed: 2, set: radar, n: 1, scenarios: data/scenarios_traffic/radar/test_1.parquet}
  combined-8-s2-radar-4: {option: combined, intruders: 8, seed: 2, set: radar, n: 4, scenarios: data/scenarios_traffic/radar/test_4.parquet}
  combined-8-s2-radar-8: {option: combined, intruders: 8, seed: 2, set: radar, n: 8, scenarios: data/scenarios_traffic/radar/test_8.parquet}
straight_baselines:
  direct-straight: {policy: direct, set: straight}
  mvp_turn-straight: {policy: mvp_turn, set: straight}
  mvp_turn_erratum-straight: {policy: mvp_turn_erratum, set: straight}
  planner-straight: {policy: planner, set: straight}
traffic_baselines:
  direct-manoeuvring: {policy: direct, set: manoeuvring}
  mvp_turn-manoeuvring: {policy: mvp_turn, set: manoeuvring}
  mvp_turn_erratum-manoeuvring: {policy: mvp_turn_erratum, set: manoeuvring}
  planner-manoeuvring: {policy: planner, set: manoeuvring}
  direct-adsb: {policy: direct, set: adsb}
  mvp_turn-adsb: {policy: mvp_turn, set: adsb}
  mvp_turn_erratum-adsb: {policy: mvp_turn_erratum, set: adsb}
  planner-adsb: {policy: planner, set: adsb}
  direct-radar: {policy: direct, set: radar}
  mvp_turn-radar: {policy: mvp_turn, set: radar}
  mvp_turn_erratum-radar: {policy: mvp_turn_erratum, set: radar}
  planner-radar: {policy: planner, set: radar}
