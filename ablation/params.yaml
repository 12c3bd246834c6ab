# The ablation of issue 12 (`dvc repro ablation/dvc.yaml`; README, "The ablation"): what a
# learned agent needs in order to beat MVP. Each config departs from the study's agent (the
# tuned preset, the shaped reward, the paper's observation of its model) in one way: `params`
# are overrides of ../params.yaml, nested like it, validated like it (cdr.study.ablation). Every
# config trains with `seeds` on `intruders`, with params.yaml's per-run budget, and is tested
# on all of that count's test scenarios. The departures that beat their model's base are then
# combined into `best` (reports/ablation/best.yaml, the `best` preset), the larger gain first,
# leaving out one that sets a key already set or that conflicts (cdr.study.ablation.select_best),
# trained with best.intruders and tested on best.test_intruders beside the baselines.

params: params.yaml           # the study's params, which every config extends
intruders: 1
seeds: [0, 1, 2]
preset: tuned                 # the agent every config starts from (reports/tuned/<model>.yaml)
test_scenarios: null          # all 1,000 scenarios of each test set
runs_dir: ablation/runs        # apart from runs/, which the default figures and report read
models_dir: ablation/models    # DVC's cache (not git)
reports_dir: reports/ablation
baselines: [mvp_turn, planner]  # the geometric rule to beat, and the ceiling
bases: {cnn: cnn, mlp: mlp}   # each model's departures are compared with its own base

configs:
  cnn: {model: cnn, about: "the study's CNN-DQN (image)"}
  mlp: {model: mlp, about: "the study's MLP-DQN (positions)"}
  # Observations (issue 11), each with its network.
  cnn_ego_image:
    model: cnn
    about: "ego-centric image (the ownship's frame, heading up)"
    params: {train: {observations: {cnn: ego_image}}}
  cnn_ssd:
    model: cnn
    about: "solution space diagram (velocity obstacles)"
    params: {train: {observations: {cnn: ssd}}}
  mlp_ego_positions:
    model: mlp
    about: "ego-centric features (bluesky-gym's HorizontalCR)"
    params: {train: {observations: {mlp: ego_positions}}}
  # Actions (issue 11). On the MLP, the stronger and cheaper of the two agents.
  mlp_heading_speed:
    model: mlp
    about: "speed actions too (slow down, speed up)"
    params: {env: {actions: heading_speed}}
  # Learning options (issue 12), on the MLP; random shift needs images, so the CNN.
  mlp_double_q:
    model: mlp
    about: "Double DQN targets"
    params: {agent: {double_q: true}}
  mlp_dueling:
    model: mlp
    about: "dueling head"
    params: {agent: {dueling: true}}
  mlp_qrdqn:                   # 25 quantiles: with sb3-contrib's 200, the quantile Huber loss
    model: mlp                 # (batch x 200 x 200 pairs) trained at 30 steps/s, 23 min a run
    about: "QR-DQN (sb3-contrib), 25 quantiles"
    params: {agent: {algorithm: qrdqn, n_quantiles: 25}}
  mlp_prioritized:
    model: mlp
    about: "prioritized replay"
    params: {agent: {prioritized_replay: true}}
  mlp_reward_scale:
    model: mlp
    about: "rewards x 0.1 (terminal +-10 -> +-1)"
    params: {agent: {reward_scale: 0.1}}
  mlp_action_penalty:
    model: mlp
    about: "-0.1 per change of action (the time penalty's size)"
    params: {agent: {action_change_penalty: -0.1}}
  cnn_random_shift:
    model: cnn
    about: "random-shift augmentation (DrQ)"
    params: {agent: {augmentation: random_shift}}

best:
  intruders: [1, 2, 3, 4]     # the combination trains with each count
  test_intruders: [1, 2, 3, 4, 6, 8]  # each run on its own count; the 4-intruder runs on 6, 8 too

targets:                      # issue 12's, which the report judges `best` by
  rolling_rate: 0.95          # "episodes to 0.95": rolling success stays >= this from then on
  success: 0.95               # 1 intruder: test success (seed mean) at least
  crr: 0.95                   # 1 intruder: test CRR at least
  episodes: 500               # 1 intruder: ... and the rolling rate from this episode on
  success_slack: 0.02         # 2-4 intruders: CRR >= the reference's, success >= its - this
  reference: mvp_turn         # the geometric rule to beat
