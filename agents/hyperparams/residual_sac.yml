# Residual SAC on top of the saturation-aware Scheme I (backlash train --algo sac --residual scheme1_aw),
# in RL Zoo's format keyed by env id; the run keys residual and residual_scale name the base and the
# correction's bound (v = v_base + residual_scale * a). Four envs of the native batched env, one gradient
# step per four env steps: 2e5 env steps, about 5 minutes on one core. The actor's output layer starts
# at zero, so the untrained agent is its base; learning starts after 2000 steps of uniform corrections.
backlash_envs/Example1Randomized-v0: &residual-sac-defaults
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
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  ent_coef: 'auto_0.05'
  policy_kwargs: "dict(net_arch=[64, 64])"

backlash_envs/RobotArmRandomized-v0:
  <<: *residual-sac-defaults
