# Residual TD3 on top of the saturation-aware Scheme I (backlash train --algo td3 --residual scheme1_aw),
# in RL Zoo's format keyed by env id; residual and residual_scale as in residual_sac.yml. Small
# exploration noise: the correction is bounded and the chatter cost of the reward punishes noise.
backlash_envs/Example1Randomized-v0: &residual-td3-defaults
  residual: scheme1_aw
  residual_scale: 10.0
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 200000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  noise_type: 'normal'
  noise_std: 0.05
  policy_kwargs: "dict(net_arch=[64, 64])"

backlash_envs/RobotArmRandomized-v0: &RobotArmRandomized-v0
  <<: *residual-td3-defaults

# The arm with its motor's armature (order 3): the same design, not tuned (no agent of this kind is shipped for it).
backlash_envs/MotorArmRandomized-v0: &MotorArmRandomized-v0
  <<: *residual-td3-defaults

# v1's ids (issue 49: the log reward, a plant known to +-10 %): the same settings as their v0 entries.
backlash_envs/Example1Randomized-v1:
  <<: *residual-td3-defaults
backlash_envs/RobotArmRandomized-v1:
  <<: *RobotArmRandomized-v0
backlash_envs/MotorArmRandomized-v1:
  <<: *MotorArmRandomized-v0
