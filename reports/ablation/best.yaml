# The 'best' preset (cdr train --preset best): written by `cdr ablation select` from
# the ablation's test results. Generated; do not edit.
model: cnn
about: 'cnn with cnn_ssd (not combined: cnn_random_shift, cnn_ego_image)'
params:
  train:
    observations:
      cnn: ssd
departures:
- cnn_ssd
skipped:
  cnn_random_shift: 'cnn_ssd + cnn_random_shift: agent.augmentation ''random_shift''
    assumes a translation-invariant image, but train.observations.cnn is ''ssd'',
    anchored at the ownship: use augmentation: none, or observations.cnn in [''image'']'
  cnn_ego_image: sets train.observations.cnn, as cnn_ssd did
scores:
  cnn: 0.856413
  cnn_ego_image: 0.875553
  cnn_random_shift: 0.905094
  cnn_ssd: 0.998994
  mlp: 0.931121
  mlp_action_penalty: 0.915784
  mlp_double_q: 0.912794
  mlp_dueling: 0.915803
  mlp_ego_positions: 0.982303
  mlp_heading_speed: 0.900371
  mlp_prioritized: 0.878363
  mlp_qrdqn: 0.805958
  mlp_reward_scale: 0.802764
base: cnn
