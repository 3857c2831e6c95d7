# RecurrentPPO (sb3-contrib; RL Zoo's ppo_lstm) hyperparameters in RL Zoo's format, keyed by env id:
# the memory ablation's recurrent agent. The actuator's u is hidden, so where it sits in its gap is
# a function of the history of v; an LSTM can carry it. Eight envs of the native batched env, 2e6
# env steps, as the PPO runs.
backlash_envs/Example1Randomized-v0: &ppo-lstm-defaults
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpLstmPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 256
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-2, net_arch=dict(pi=[64], vf=[64]), lstm_hidden_size=64)"

backlash_envs/RobotArmRandomized-v0:
  <<: *ppo-lstm-defaults
