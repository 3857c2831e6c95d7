# PPO hyperparameters in RL Zoo's format, keyed by env id (python -m rl_zoo3.train ... -c agents/hyperparams/ppo.yml).
# Budget: about 10 minutes per env on one CPU core. Actions rescaled to [-1, 1]; observations normalised.
# env_kwargs: a sharper tracking reward (error_scale 0.02) than the env's default, so that the last
# centimetres of error still pay; evaluation uses the env's metrics, not this reward.
backlash_envs/Example1-v0: &ppo-defaults
  n_envs: 4
  # 1e6 steps left Example 1 at rmse_ss 0.20 on the paper's scenario; 2e6 (about 16 minutes).
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
  env_kwargs:
    reward:
      error_scale: 0.02
  n_steps: 1024
  batch_size: 256
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  use_sde: true
  sde_sample_freq: 4
  policy_kwargs: "dict(log_std_init=-2, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

backlash_envs/RobotArm-v0:
  <<: *ppo-defaults
  n_timesteps: !!float 1e6
