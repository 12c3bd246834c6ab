# The readings study (issue 23): is it the paper or this study's reading of it? Every point
# where the paper is silent or ambiguous, the study's choice, the plausible alternatives, and
# the rules that turn the runs into verdicts. This file was committed, with the rules below,
# before any of the study's runs started (git log studies/readings/plan.yaml); a rule added
# later is marked `added_after_data: true` and the report labels it so.
#
# Read by dvc.yaml (`runs`, the stages' matrix) and by `cdr readings report` (everything).
# Each reading's parameters are params/<reading>.yaml: extends params.yaml (the base) and
# states its one departure. The report: reports/readings/README.md.

base: base                    # the reading every other departs from (params/base.yaml)

# The points, in the report's order. `paper` quotes the sentence the point reads (section);
# `study` is the choice of the study of record (../../params.yaml, the README's "Deviations"
# section); `readings` are the alternatives run here, each `name: exactly what it sets`.
points:
  base:
    title: "The base: Table 1 on the study's environment"
    paper: >-
      "After tuning, the resulting hyperparameter values set to our model are gathered in
      Table 1." (section 3.2.1)
    study: >-
      Table 1 (alpha 0.025, gamma 0.95, eps0 0.9, eps_min 0.05, eps_decay 0.0009, Adam betas
      0.9/0.999) with the study's choices for the rest, on the study's environment and reward.
    readings:
      base: "the `paper` preset, nothing changed"
  reward:
    title: "The reward's terms and magnitudes"
    paper: >-
      "If the ownship goes out of the observation space without having reached the target, a
      negative reward is obtained. Also, when the number of timesteps needed to reach the
      target is larger than an optimum value, a penalty is applied [...] r(a) = 0 if
      d_intruder > d_critical, -(d_critical - d_intruder)/d_critical otherwise [...] a large
      negative penalty is applied if the ownship collides" (section 3.2.1). No magnitudes, no
      reward for reaching the target is stated.
    study: >-
      The paper's terms at target +10, collision -10, out of bounds -5, proximity weight 3,
      0.1 per decision past the nominal time, plus two terms the paper does not have:
      potential-based progress shaping (0.5 per decision's worth of distance toward the
      target) and -5 per loss of separation.
    readings:
      reward_paper_terms: "progress_weight 0, loss_of_separation 0 (the study's magnitudes)"
      reward_atari_unit: >-
        the paper's terms only, within the Atari DQN's clipped [-1, 1]: target +1, collision
        -1, out of bounds -1, proximity weight 1, time penalty 0.01
  learning_rate:
    title: "The learning rate"
    paper: "Table 1: alpha, learning rate, 0.025 (Adam)."
    study: >-
      0.025 as printed (the `paper` preset); the study's own agent uses its tuned rate.
    readings:
      lr_atari: >-
        0.00025, the Atari DQN's (Mnih et al. 2015), which the paper says it builds on: a
        misprint of two digits is a plausible reading
  epsilon_decay:
    title: "The epsilon schedule: what 0.0009 decays, and how often"
    paper: >-
      "at the beginning of the computation, epsilon will be set to 1 [...] Then, after a
      certain threshold number of episodes, the model will start learning and the decay factor
      will be applied to decrease epsilon" (section 3.2.1); Table 1: "Decy value for epsilon,
      0.0009".
    study: >-
      Multiplicative per episode after the threshold: eps = max(0.05, 0.9 * 0.9991^(e - 50)),
      the floor at episode 3,261.
    readings:
      eps_linear_episode: >-
        linear per episode: eps = max(0.05, 0.9 - 0.0009 (e - 50)), the floor at episode 995
      eps_multiplicative_step: >-
        multiplicative per step (decision) from learning_starts: eps = max(0.05, 0.9 *
        0.9991^(t - 1000)), the floor 3,211 steps later (about episode 200)
  epsilon_start:
    title: "The initial epsilon"
    paper: >-
      "at the beginning of the computation, epsilon will be set to 1" (section 3.2.1) against
      Table 1's "Initial epsilon, 0.9".
    study: "0.9 (Table 1)."
    readings:
      eps0_text: "eps0 = 1.0 (the text)"
  threshold:
    title: "The exploration threshold"
    paper: >-
      "after a certain threshold number of episodes, the model will start learning and the
      decay factor will be applied" (section 3.2.1); no number is given.
    study: >-
      50 episodes at eps0, about the 1,000 steps of learning_starts, so that the decay and the
      updates begin together.
    readings:
      threshold_0: "0 episodes: the decay starts with the first episode"
      threshold_250: "250 episodes (about 5,000 steps) at eps0"
  decision:
    title: "The decision length"
    paper: >-
      "the states are directly extracted from the input images [...] the current image and the
      three previous" (section 3.2.2); the paper does not say how many simulation steps a
      decision lasts.
    study: "8 simulation steps per decision (nominal flights of 12-22 decisions)."
    readings:
      decision_1: >-
        one decision per simulation step (per frame); the 50,000-transition replay buffer binds
        here, and only here (about 300,000 transitions per run)
  network:
    title: "The network's kernels"
    paper: >-
      "3 convolutional layers (with filter sizes and strides of 8, 4, 3 and 4, 2, 1,
      respectively) [...] Sub-sampling was achieved without pooling layer by making the
      convolutional kernels larger (ranging from 20x20 pixels to 7x7 pixels per kernel)"
      (section 3.2.2).
    study: >-
      The 8/4/3 filters with strides 4/2/1 (the Atari DQN's); "20x20 to 7x7" read as their
      feature maps on 84 x 84 frames (20 x 20, 9 x 9, 7 x 7).
    readings:
      kernels_20_12_7: >-
        kernels of 20, 12 and 7 pixels (12: about the geometric mean of 20 and 7) with strides
        4/2/1 and TensorFlow's "same" padding (84 -> 21 -> 11 -> 11 pixels); the CNN only
  target_update:
    title: "The target-network update interval"
    paper: "Not given (Table 1 is silent)."
    study: "Every 1,000 steps (rl-baselines3-zoo's Atari DQN)."
    readings:
      target_10000: "every 10,000 steps (SB3's DQN default; Mnih et al. 2015)"

# The readings the screen runs, in the order the runs are started (the cheapest first, and the
# ones nearest the paper's own words before the others), with the models each applies to.
# Costs on the README's 2-core AMD EPYC, from the paper study's Table 1 runs (2,300 episodes,
# 1 intruder, 2 torch threads): 340 s per CNN run, 45 s per MLP run; decision_1 about 8 times
# that; kernels_20_12_7 about 9 times the CNN's multiply-adds.
readings:
  base: {point: base, models: [cnn, mlp]}
  lr_atari: {point: learning_rate, models: [cnn, mlp]}
  eps_linear_episode: {point: epsilon_decay, models: [cnn, mlp]}
  reward_paper_terms: {point: reward, models: [cnn, mlp]}
  eps0_text: {point: epsilon_start, models: [cnn, mlp]}
  eps_multiplicative_step: {point: epsilon_decay, models: [cnn, mlp]}
  target_10000: {point: target_update, models: [cnn, mlp]}
  threshold_0: {point: threshold, models: [cnn, mlp]}
  reward_atari_unit: {point: reward, models: [cnn, mlp]}
  threshold_250: {point: threshold, models: [cnn, mlp]}
  kernels_20_12_7: {point: network, models: [cnn]}
  decision_1: {point: decision, models: [cnn, mlp]}

# The reference row: the study's tuned agent at the paper's budget, whose runs the committed
# verdicts use (studies/paper, group `tuned`: 5 seeds, 1-4 intruders). Not rerun here.
reference:
  title: "The study's tuned agent (reports/paper)"
  runs_dir: studies/paper/runs/tuned
  metrics_dir: reports/paper/metrics

screen:
  intruders: 1
  seeds: [0, 1]
confirm:
  intruders: [1, 2, 3, 4]
  seeds: [0, 1, 2, 3, 4]

# The rules, fixed before the data.
rules:
  verdicts: >-
    Each reading's runs are judged on the paper's claims by the same rules, thresholds and
    code as reports/paper (src/cdr/claims.yaml; cdr.study.report.claims.paper_claims), over
    the intruder counts that reading ran. A claim whose rule needs counts or models the
    reading did not run is "not tested". At the screen (1 intruder), claim 1's "reproduced"
    holds for 1 intruder only and is shown so; only the confirm can give it for 1-4.
  moves_a_claim: >-
    A reading moves a claim when its verdict on any claim differs from the base's, or when its
    CNN's 1-intruder test success rate (95% stratified bootstrap interval of the mean over
    seeds) lies entirely above the base's.
  confirm: >-
    The confirm runs the readings that move a claim, and any whose CNN reaches a 1-intruder
    test success (mean over seeds) of 0.9 or more, with the confirm's seeds and intruder
    counts. Combinations of readings are run only where two or more readings each move a claim
    in the same direction; the report says which were run and why.
  closest: >-
    The reading closest to the paper's curves is the one whose CNN has the highest final
    1-intruder training success (successful episodes among each run's last 100, mean over
    seeds); "by how much" is its gap to the 0.95 that counts as converged, and the episode at
    which its seed-mean rolling success first stays at or above 0.95, if any (the paper: 100%
    by about 1,000 episodes).
  reproduces_the_curves: >-
    A reading reproduces the paper's curves when its CNN, with 1 intruder, gets "reproduced"
    on claim 1 (success converges) and on claim 3 (success converges by about 1,000
    episodes).
  stability: >-
    Every verdict is recomputed with each seed left out in turn; a verdict that any one
    left-out seed changes is marked fragile.

# The runs: one train and one evaluate stage each (dvc.yaml). Keys are
# <reading>-<model>-<intruders>-s<seed>; tests/test_studies.py checks that these are exactly
# the screen's readings x models x seeds (and the confirm's, once it is planned).
runs:
  base-cnn-1-s0: {reading: base, model: cnn, intruders: 1, seed: 0}
  base-cnn-1-s1: {reading: base, model: cnn, intruders: 1, seed: 1}
  base-mlp-1-s0: {reading: base, model: mlp, intruders: 1, seed: 0}
  base-mlp-1-s1: {reading: base, model: mlp, intruders: 1, seed: 1}
  lr_atari-cnn-1-s0: {reading: lr_atari, model: cnn, intruders: 1, seed: 0}
  lr_atari-cnn-1-s1: {reading: lr_atari, model: cnn, intruders: 1, seed: 1}
  lr_atari-mlp-1-s0: {reading: lr_atari, model: mlp, intruders: 1, seed: 0}
  lr_atari-mlp-1-s1: {reading: lr_atari, model: mlp, intruders: 1, seed: 1}
  eps_linear_episode-cnn-1-s0: {reading: eps_linear_episode, model: cnn, intruders: 1, seed: 0}
  eps_linear_episode-cnn-1-s1: {reading: eps_linear_episode, model: cnn, intruders: 1, seed: 1}
  eps_linear_episode-mlp-1-s0: {reading: eps_linear_episode, model: mlp, intruders: 1, seed: 0}
  eps_linear_episode-mlp-1-s1: {reading: eps_linear_episode, model: mlp, intruders: 1, seed: 1}
  reward_paper_terms-cnn-1-s0: {reading: reward_paper_terms, model: cnn, intruders: 1, seed: 0}
  reward_paper_terms-cnn-1-s1: {reading: reward_paper_terms, model: cnn, intruders: 1, seed: 1}
  reward_paper_terms-mlp-1-s0: {reading: reward_paper_terms, model: mlp, intruders: 1, seed: 0}
  reward_paper_terms-mlp-1-s1: {reading: reward_paper_terms, model: mlp, intruders: 1, seed: 1}
  eps0_text-cnn-1-s0: {reading: eps0_text, model: cnn, intruders: 1, seed: 0}
  eps0_text-cnn-1-s1: {reading: eps0_text, model: cnn, intruders: 1, seed: 1}
  eps0_text-mlp-1-s0: {reading: eps0_text, model: mlp, intruders: 1, seed: 0}
  eps0_text-mlp-1-s1: {reading: eps0_text, model: mlp, intruders: 1, seed: 1}
  eps_multiplicative_step-cnn-1-s0: {reading: eps_multiplicative_step, model: cnn, intruders: 1, seed: 0}
  eps_multiplicative_step-cnn-1-s1: {reading: eps_multiplicative_step, model: cnn, intruders: 1, seed: 1}
  eps_multiplicative_step-mlp-1-s0: {reading: eps_multiplicative_step, model: mlp, intruders: 1, seed: 0}
  eps_multiplicative_step-mlp-1-s1: {reading: eps_multiplicative_step, model: mlp, intruders: 1, seed: 1}
  target_10000-cnn-1-s0: {reading: target_10000, model: cnn, intruders: 1, seed: 0}
  target_10000-cnn-1-s1: {reading: target_10000, model: cnn, intruders: 1, seed: 1}
  target_10000-mlp-1-s0: {reading: target_10000, model: mlp, intruders: 1, seed: 0}
  target_10000-mlp-1-s1: {reading: target_10000, model: mlp, intruders: 1, seed: 1}
  threshold_0-cnn-1-s0: {reading: threshold_0, model: cnn, intruders: 1, seed: 0}
  threshold_0-cnn-1-s1: {reading: threshold_0, model: cnn, intruders: 1, seed: 1}
  threshold_0-mlp-1-s0: {reading: threshold_0, model: mlp, intruders: 1, seed: 0}
  threshold_0-mlp-1-s1: {reading: threshold_0, model: mlp, intruders: 1, seed: 1}
  reward_atari_unit-cnn-1-s0: {reading: reward_atari_unit, model: cnn, intruders: 1, seed: 0}
  reward_atari_unit-cnn-1-s1: {reading: reward_atari_unit, model: cnn, intruders: 1, seed: 1}
  reward_atari_unit-mlp-1-s0: {reading: reward_atari_unit, model: mlp, intruders: 1, seed: 0}
  reward_atari_unit-mlp-1-s1: {reading: reward_atari_unit, model: mlp, intruders: 1, seed: 1}
  threshold_250-cnn-1-s0: {reading: threshold_250, model: cnn, intruders: 1, seed: 0}
  threshold_250-cnn-1-s1: {reading: threshold_250, model: cnn, intruders: 1, seed: 1}
  threshold_250-mlp-1-s0: {reading: threshold_250, model: mlp, intruders: 1, seed: 0}
  threshold_250-mlp-1-s1: {reading: threshold_250, model: mlp, intruders: 1, seed: 1}
  kernels_20_12_7-cnn-1-s0: {reading: kernels_20_12_7, model: cnn, intruders: 1, seed: 0}
  kernels_20_12_7-cnn-1-s1: {reading: kernels_20_12_7, model: cnn, intruders: 1, seed: 1}
  decision_1-cnn-1-s0: {reading: decision_1, model: cnn, intruders: 1, seed: 0}
  decision_1-cnn-1-s1: {reading: decision_1, model: cnn, intruders: 1, seed: 1}
  decision_1-mlp-1-s0: {reading: decision_1, model: mlp, intruders: 1, seed: 0}
  decision_1-mlp-1-s1: {reading: decision_1, model: mlp, intruders: 1, seed: 1}

  # The confirm (the rule `confirm`): `lr_atari` moves a claim at the screen (its CNN's test
  # success lies above the base's), so it runs with the confirm's seeds and counts; its
  # screen runs above are among them.
  lr_atari-cnn-1-s2: {reading: lr_atari, model: cnn, intruders: 1, seed: 2}
  lr_atari-cnn-1-s3: {reading: lr_atari, model: cnn, intruders: 1, seed: 3}
  lr_atari-cnn-1-s4: {reading: lr_atari, model: cnn, intruders: 1, seed: 4}
  lr_atari-mlp-1-s2: {reading: lr_atari, model: mlp, intruders: 1, seed: 2}
  lr_atari-mlp-1-s3: {reading: lr_atari, model: mlp, intruders: 1, seed: 3}
  lr_atari-mlp-1-s4: {reading: lr_atari, model: mlp, intruders: 1, seed: 4}
  lr_atari-cnn-2-s0: {reading: lr_atari, model: cnn, intruders: 2, seed: 0}
  lr_atari-cnn-2-s1: {reading: lr_atari, model: cnn, intruders: 2, seed: 1}
  lr_atari-cnn-2-s2: {reading: lr_atari, model: cnn, intruders: 2, seed: 2}
  lr_atari-cnn-2-s3: {reading: lr_atari, model: cnn, intruders: 2, seed: 3}
  lr_atari-cnn-2-s4: {reading: lr_atari, model: cnn, intruders: 2, seed: 4}
  lr_atari-mlp-2-s0: {reading: lr_atari, model: mlp, intruders: 2, seed: 0}
  lr_atari-mlp-2-s1: {reading: lr_atari, model: mlp, intruders: 2, seed: 1}
  lr_atari-mlp-2-s2: {reading: lr_atari, model: mlp, intruders: 2, seed: 2}
  lr_atari-mlp-2-s3: {reading: lr_atari, model: mlp, intruders: 2, seed: 3}
  lr_atari-mlp-2-s4: {reading: lr_atari, model: mlp, intruders: 2, seed: 4}
  lr_atari-cnn-3-s0: {reading: lr_atari, model: cnn, intruders: 3, seed: 0}
  lr_atari-cnn-3-s1: {reading: lr_atari, model: cnn, intruders: 3, seed: 1}
  lr_atari-cnn-3-s2: {reading: lr_atari, model: cnn, intruders: 3, seed: 2}
  lr_atari-cnn-3-s3: {reading: lr_atari, model: cnn, intruders: 3, seed: 3}
  lr_atari-cnn-3-s4: {reading: lr_atari, model: cnn, intruders: 3, seed: 4}
  lr_atari-mlp-3-s0: {reading: lr_atari, model: mlp, intruders: 3, seed: 0}
  lr_atari-mlp-3-s1: {reading: lr_atari, model: mlp, intruders: 3, seed: 1}
  lr_atari-mlp-3-s2: {reading: lr_atari, model: mlp, intruders: 3, seed: 2}
  lr_atari-mlp-3-s3: {reading: lr_atari, model: mlp, intruders: 3, seed: 3}
  lr_atari-mlp-3-s4: {reading: lr_atari, model: mlp, intruders: 3, seed: 4}
  lr_atari-cnn-4-s0: {reading: lr_atari, model: cnn, intruders: 4, seed: 0}
  lr_atari-cnn-4-s1: {reading: lr_atari, model: cnn, intruders: 4, seed: 1}
  lr_atari-cnn-4-s2: {reading: lr_atari, model: cnn, intruders: 4, seed: 2}
  lr_atari-cnn-4-s3: {reading: lr_atari, model: cnn, intruders: 4, seed: 3}
  lr_atari-cnn-4-s4: {reading: lr_atari, model: cnn, intruders: 4, seed: 4}
  lr_atari-mlp-4-s0: {reading: lr_atari, model: mlp, intruders: 4, seed: 0}
  lr_atari-mlp-4-s1: {reading: lr_atari, model: mlp, intruders: 4, seed: 1}
  lr_atari-mlp-4-s2: {reading: lr_atari, model: mlp, intruders: 4, seed: 2}
  lr_atari-mlp-4-s3: {reading: lr_atari, model: mlp, intruders: 4, seed: 3}
  lr_atari-mlp-4-s4: {reading: lr_atari, model: mlp, intruders: 4, seed: 4}
