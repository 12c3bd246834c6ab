# The vertical study (issue 24, part 4; docs/vertical.md, "The study"): what do
# altitude-corrective actions add? The paper's conclusion names the third dimension as its
# future work ("in order to account for altitude-corrective actions"). This file was committed,
# with the rules below, before any of the study's runs started (git log
# studies/vertical/plan.yaml); a rule added later is marked `added_after_data: true` and the
# report labels it so.
#
# Read by dvc.yaml (`runs` and `baselines`, the stages' matrices) and by `cdr vertical report`.
# params.yaml is the study's 3-D world over the default profile; params/<action set>.yaml sets
# the action set. The report: reports/vertical/README.md.

# The learned agents. `preset` is `cdr train --preset`'s.
agents:
  best:
    preset: best
    about: >-
      the ablation's `best` (reports/ablation/best.yaml): the study's tuned CNN-DQN on the
      solution space diagram, in 3-D three diagrams per frame (after DESCEND, KEEP and CLIMB)
  cnn:
    preset: tuned
    about: >-
      the paper's CNN-DQN on the rendered image, with an altitude channel per frame, at the
      study's tuned preset (the default pipeline's `cnn`; Table 1's preset does not learn at
      this budget: reports/paper)

# The two action sets, flown in the same 3-D world, on the same traffic, with the same
# observation: the only difference between a pair of runs is what the agent may do.
action_sets:
  heading: "the paper's four heading actions (KEEP, LEFT, RIGHT, DIRECT): 2-D resolution"
  heading_altitude: >-
    the four and CLIMB, DESCEND: one flight level (1,000 ft) at 2,000 ft/min, levelling off
    there, within +-2,000 ft of the cruise level
reference: heading           # the set each comparison departs from

# Each agent with each action set, trained with 1-4 intruders (each run tested on the 1,000
# scenarios of its own count), 3 seeds, at the default profile's budget (train.timesteps).
intruders: [1, 2, 3, 4]
seeds: [0, 1, 2]

# The geometric baselines, each flown with the action sets it has a form for.
baselines:
  direct: {actions: [heading]}
  mvp: {actions: [heading]}
  mvp_turn: {actions: [heading]}
  mvp_vertical: {actions: [heading_altitude]}
  mvp_both: {actions: [heading_altitude]}
  planner: {actions: [heading, heading_altitude]}

# The baselines each agent is judged against, per action set (the rule `against_rules`): the
# strongest MVP flown with that set and the planner, the ceiling.
rivals:
  heading: [mvp_turn, planner]
  heading_altitude: [mvp_both, planner]

# The rules that turn the runs into the report's verdicts, fixed before any run.
statistics:                  # judged; `lower` ones are better when smaller
  success_rate: {name: success rate}
  crr: {name: CRR}
  los_per_episode: {name: losses of separation per episode, lower: true}
  extra_path_pct: {name: extra path (%), lower: true}
described:                   # reported with intervals, no verdict: how the altitude is used
  - vertical_changes_per_episode
  - off_level_rate
  - altitude_deviation_ft
rules:
  adds:
    text: >-
      For each agent, intruder count and judged statistic, heading_altitude against heading:
      **better** when the 95% stratified bootstrap interval of its mean over seeds (rliable;
      the main report's intervals) lies entirely on the better side of the heading runs'
      interval, **worse** when entirely on the worse side, **not distinguishable** when they
      overlap. A baseline flown with both sets is compared the same way on its 95% bootstrap
      intervals over test episodes.
  answer:
    text: >-
      For each agent: altitude-corrective actions **add** when heading_altitude is better on
      success rate or CRR at 2 or more of the 4 intruder counts and worse on neither at any
      count; they **cost** when it is worse on success rate or CRR at 2 or more counts and
      better on neither at any; otherwise the effect is **not consistent**.
  against_rules:
    text: >-
      Each agent, with each action set, against the baselines flown with that set (heading:
      mvp_turn and planner; heading_altitude: mvp_both and planner) on success rate and CRR:
      the main report's rule (the agent's seed-mean interval against the baseline's episode
      interval; better, worse or not distinguishable).
  use:
    text: >-
      How often each policy climbs or descends (level changes per episode), how often it
      reaches the target off its cruise level, and its altitude deviation at the end: means
      with their intervals, no verdict.

# The runs: every agent x action set x intruder count x seed (dvc.yaml's matrix; tested to be
# exactly that product).
runs:
  best-heading-1-s0: {agent: best, preset: best, actions: heading, intruders: 1, seed: 0}
  best-heading-1-s1: {agent: best, preset: best, actions: heading, intruders: 1, seed: 1}
  best-heading-1-s2: {agent: best, preset: best, actions: heading, intruders: 1, seed: 2}
  best-heading-2-s0: {agent: best, preset: best, actions: heading, intruders: 2, seed: 0}
  best-heading-2-s1: {agent: best, preset: best, actions: heading, intruders: 2, seed: 1}
  best-heading-2-s2: {agent: best, preset: best, actions: heading, intruders: 2, seed: 2}
  best-heading-3-s0: {agent: best, preset: best, actions: heading, intruders: 3, seed: 0}
  best-heading-3-s1: {agent: best, preset: best, actions: heading, intruders: 3, seed: 1}
  best-heading-3-s2: {agent: best, preset: best, actions: heading, intruders: 3, seed: 2}
  best-heading-4-s0: {agent: best, preset: best, actions: heading, intruders: 4, seed: 0}
  best-heading-4-s1: {agent: best, preset: best, actions: heading, intruders: 4, seed: 1}
  best-heading-4-s2: {agent: best, preset: best, actions: heading, intruders: 4, seed: 2}
  best-heading_altitude-1-s0: {agent: best, preset: best, actions: heading_altitude, intruders: 1, seed: 0}
  best-heading_altitude-1-s1: {agent: best, preset: best, actions: heading_altitude, intruders: 1, seed: 1}
  best-heading_altitude-1-s2: {agent: best, preset: best, actions: heading_altitude, intruders: 1, seed: 2}
  best-heading_altitude-2-s0: {agent: best, preset: best, actions: heading_altitude, intruders: 2, seed: 0}
  best-heading_altitude-2-s1: {agent: best, preset: best, actions: heading_altitude, intruders: 2, seed: 1}
  best-heading_altitude-2-s2: {agent: best, preset: best, actions: heading_altitude, intruders: 2, seed: 2}
  best-heading_altitude-3-s0: {agent: best, preset: best, actions: heading_altitude, intruders: 3, seed: 0}
  best-heading_altitude-3-s1: {agent: best, preset: best, actions: heading_altitude, intruders: 3, seed: 1}
  best-heading_altitude-3-s2: {agent: best, preset: best, actions: heading_altitude, intruders: 3, seed: 2}
  best-heading_altitude-4-s0: {agent: best, preset: best, actions: heading_altitude, intruders: 4, seed: 0}
  best-heading_altitude-4-s1: {agent: best, preset: best, actions: heading_altitude, intruders: 4, seed: 1}
  best-heading_altitude-4-s2: {agent: best, preset: best, actions: heading_altitude, intruders: 4, seed: 2}
  cnn-heading-1-s0: {agent: cnn, preset: tuned, actions: heading, intruders: 1, seed: 0}
  cnn-heading-1-s1: {agent: cnn, preset: tuned, actions: heading, intruders: 1, seed: 1}
  cnn-heading-1-s2: {agent: cnn, preset: tuned, actions: heading, intruders: 1, seed: 2}
  cnn-heading-2-s0: {agent: cnn, preset: tuned, actions: heading, intruders: 2, seed: 0}
  cnn-heading-2-s1: {agent: cnn, preset: tuned, actions: heading, intruders: 2, seed: 1}
  cnn-heading-2-s2: {agent: cnn, preset: tuned, actions: heading, intruders: 2, seed: 2}
  cnn-heading-3-s0: {agent: cnn, preset: tuned, actions: heading, intruders: 3, seed: 0}
  cnn-heading-3-s1: {agent: cnn, preset: tuned, actions: heading, intruders: 3, seed: 1}
  cnn-heading-3-s2: {agent: cnn, preset: tuned, actions: heading, intruders: 3, seed: 2}
  cnn-heading-4-s0: {agent: cnn, preset: tuned, actions: heading, intruders: 4, seed: 0}
  cnn-heading-4-s1: {agent: cnn, preset: tuned, actions: heading, intruders: 4, seed: 1}
  cnn-heading-4-s2: {agent: cnn, preset: tuned, actions: heading, intruders: 4, seed: 2}
  cnn-heading_altitude-1-s0: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 1, seed: 0}
  cnn-heading_altitude-1-s1: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 1, seed: 1}
  cnn-heading_altitude-1-s2: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 1, seed: 2}
  cnn-heading_altitude-2-s0: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 2, seed: 0}
  cnn-heading_altitude-2-s1: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 2, seed: 1}
  cnn-heading_altitude-2-s2: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 2, seed: 2}
  cnn-heading_altitude-3-s0: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 3, seed: 0}
  cnn-heading_altitude-3-s1: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 3, seed: 1}
  cnn-heading_altitude-3-s2: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 3, seed: 2}
  cnn-heading_altitude-4-s0: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 4, seed: 0}
  cnn-heading_altitude-4-s1: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 4, seed: 1}
  cnn-heading_altitude-4-s2: {agent: cnn, preset: tuned, actions: heading_altitude, intruders: 4, seed: 2}

# The baselines' stages: each baseline with each of its action sets (dvc.yaml's matrix).
baseline_runs:
  direct-heading: {policy: direct, actions: heading}
  mvp-heading: {policy: mvp, actions: heading}
  mvp_turn-heading: {policy: mvp_turn, actions: heading}
  mvp_vertical-heading_altitude: {policy: mvp_vertical, actions: heading_altitude}
  mvp_both-heading_altitude: {policy: mvp_both, actions: heading_altitude}
  planner-heading: {policy: planner, actions: heading}
  planner-heading_altitude: {policy: planner, actions: heading_altitude}
