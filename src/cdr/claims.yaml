# The paper's claims (section 5), its numbers, and the parameters of the rules that decide them.
# Read by cdr.study.report.claims (load_claims); no number of the paper is typed in the Python code.
# Text fields are Python format strings: {episodes:,} is the claim's `episodes`, and so on.

paper:
  # Length of the paper's training curves: its figures 3-5 span about 1000-2000 episodes.
  training_episodes: 2000
  # Intruder counts of the paper's scenarios.
  intruders: [1, 2, 3, 4]

thresholds:
  # A rate "converges to 100%" (paper section 5) when it reaches this and stays there.
  converged: 0.95
  # A timing claim ("after about N episodes") holds when the curve converges by this many times N.
  episode_tolerance: 1.5
  # Sums of rates carry rounding error; a rate within this of a threshold counts as reaching it.
  rounding: 1.0e-9

# Baselines the learned agents are judged against (section "Learned agents against the MVP
# baselines").
reference_baselines: [mvp, mvp_turn]

# The claims, in the report's order. `rule` names the verdict function of cdr.study.report.claims.
claims:
  - id: success_converges
    rule: final_rate
    title: "Success rate converges to 100% with 1-4 intruders"
    statement: >-
      In all scenarios (1-4 intruders) the final success rate converges to 100%
      (section 5, figure 3).
    model: cnn

  - id: crr_converges
    rule: timing
    title: "CRR converges to 100% after ~{episodes:,} episodes (1 intruder)"
    statement: >-
      With one intruder the CRR converges to 100% after approximately {episodes:,} training
      episodes (section 5, figure 4).
    model: cnn
    intruders: 1
    rate: crr
    rate_name: CRR
    episodes: 1500  # section 5, figure 4
    also_test: true

  - id: success_speed
    rule: timing
    title: "Success rate converges at ~{episodes:,} episodes (1 intruder)"
    statement: >-
      With one intruder the model converges to the maximum success rate at about {episodes:,}
      episodes (section 5, figure 3).
    model: cnn
    intruders: 1
    rate: success_rate
    rate_name: success rate
    episodes: 1000  # section 5, figure 3
    also_test: false

  - id: slower_with_more_intruders
    rule: ordering
    title: "Learning is slower with more intruders"
    statement: "Learning is slower when the number of intruders increases (section 5, figure 3)."
    model: cnn
    # The fallback when no count converges (>= `converged`) but the runs reach the paper's
    # `training_episodes`: the counts are compared at a level that every count sustains, this
    # fraction of the lowest final rolling success among them. Added after the paper-budget
    # study's CNN runs were seen to converge at no count (README, "Claim 4: the common level");
    # it was fixed before its verdict was computed. Remove it to get "not tested" there.
    common_level: 0.9
    # Fractions at which the report also shows the common-level comparison, because the
    # fraction was chosen after seeing the data; they do not change the verdict.
    sensitivity: [0.5, 0.6, 0.7, 0.8, 0.85, 0.95, 1.0]

  - id: cnn_vs_mlp
    rule: comparison
    title: "CNN-DQN ahead of MLP-DQN with 1-2 intruders, behind with 4"
    statement: >-
      CNN-DQN reaches higher success rates than MLP-DQN with 1 and 2 intruders, similar ones
      with 3 and lower ones with 4 (section 5, figure 5).
    models: [cnn, mlp]
    statistic: success_rate
    higher_is_better: true
    digits: 3
    # The paper's figure 5, read per intruder count: CNN-DQN vs MLP-DQN on success rate.
    expected: {1: better, 2: better, 3: not distinguishable, 4: worse}
    rule_text: >-
      Per intruder count, `cnn`'s 95% stratified bootstrap interval of the mean over seeds
      (rliable; Agarwal et al. 2021) on the test success rate against `mlp`'s (better / worse / not distinguishable). Reproduced if every count tested
      gives the paper's ordering ({expected}). The paper compares training curves; this
      compares the trained agents on the test sets.
    wording: {}

  - id: fewer_turns
    rule: comparison
    title: "CNN-DQN turns less than MLP-DQN with 2 intruders"
    statement: >-
      With 2 intruders the CNN-DQN's trajectories have fewer turns than MLP-DQN's; with 3 they
      are very close (section 5, figure 6, one scenario each).
    models: [cnn, mlp]
    statistic: heading_changes_per_episode
    higher_is_better: false
    digits: 2
    expected: {2: better, 3: not distinguishable}
    rule_text: >-
      Heading changes per test episode, `cnn`'s 95% stratified bootstrap interval of the mean
      over seeds (rliable; Agarwal et al. 2021) against `mlp`'s:
      reproduced if entirely below with 2 intruders and overlapping with 3 (each count that was
      tested).
    wording: {better: fewer turns, worse: more turns}
