# PPO hyperparameters in RL Zoo's format, keyed by env id (python -m rl_zoo3.train ... -c agents/hyperparams/ppo.yml).
# The shipped agents train on the Randomized ids with the env's default reward. Eight envs of the
# native batched env; 2e6 env steps, about 10 minutes on one core. gSDE with a small initial std:
# PPO's Gaussian exploration at +-v_max otherwise settles into bang-bang control.
backlash_envs/Example1Randomized-v0: &ppo-defaults
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
  n_steps: 512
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

backlash_envs/RobotArmRandomized-v0:
  <<: *ppo-defaults

# The paper's scenario alone (not what the shipped agents train on).
backlash_envs/Example1-v0:
  <<: *ppo-defaults

backlash_envs/RobotArm-v0:
  <<: *ppo-defaults
