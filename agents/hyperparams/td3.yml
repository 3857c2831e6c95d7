# TD3 hyperparameters in RL Zoo's format, keyed by env id (python -m rl_zoo3.train ... -c agents/hyperparams/td3.yml).
# Budget: about 15 minutes per env on one CPU core.
backlash_envs/Example1-v0: &td3-defaults
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
  env_kwargs:
    reward:
      error_scale: 0.02
  learning_rate: !!float 1e-3
  buffer_size: 100000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"

backlash_envs/RobotArm-v0:
  <<: *td3-defaults
