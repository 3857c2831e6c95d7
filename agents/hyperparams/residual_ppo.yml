# Residual PPO on top of scheme1_aw (agents.methods.residual), in RL Zoo's format, keyed by env id: the
# shipped PPO's settings (agents/hyperparams/ppo.yml) on the residual task, whose action is already
# in [-1, 1] (v = v_base + residual_scale * a). The agent's output layer starts at zero, so the
# untrained agent is its base. About 5 minutes on one core.
backlash_envs/Example1Randomized-v0: &residual-ppo-defaults
  residual: scheme1_aw
  residual_scale: 10.0
  n_envs: 8
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 1024
  batch_size: 512
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 5
  ent_coef: 0.0
  learning_rate: !!float 1e-4
  clip_range: 0.2
  use_sde: true
  sde_sample_freq: 4
  policy_kwargs: "dict(log_std_init=-2, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

backlash_envs/RobotArmRandomized-v0: &RobotArmRandomized-v0
  <<: *residual-ppo-defaults

# The arm with its motor's armature (order 3): the same design, not tuned (no agent of this kind is shipped for it).
backlash_envs/MotorArmRandomized-v0: &MotorArmRandomized-v0
  <<: *residual-ppo-defaults

# v1's ids (issue 49: the log reward, a plant known to +-10 %): the same settings as their v0 entries.
# Example 1's v1 agents (issue 50: backlash train --algo ppo --residual scheme1_aw --env
# backlash_envs/Example1Randomized-v1 --seeds 0 1 2 3 4, one process beside another training run,
# 276-518 s a seed): validation IQM 0.0039-0.0042 at 225-464 /s (scheme1_aw: 0.0110 at 135 /s).
backlash_envs/Example1Randomized-v1:
  <<: *residual-ppo-defaults
# The arm's v1 agents (the same command on backlash_envs/RobotArmRandomized-v1, one process beside
# others, 442-642 s a seed): validation IQM 0.0066 (every seed within 0.00657-0.00663) at 256-295 /s.
backlash_envs/RobotArmRandomized-v1:
  <<: *RobotArmRandomized-v0
backlash_envs/MotorArmRandomized-v1:
  <<: *MotorArmRandomized-v0
