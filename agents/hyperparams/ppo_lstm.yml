# RecurrentPPO (sb3-contrib; RL Zoo's ppo_lstm) hyperparameters in RL Zoo's format, keyed by env id:
# the memory ablation's recurrent agent (python -m agents.experiments.memory_ablation). The actuator's u is
# hidden, so where it sits in its gap is a function of the history of v; an LSTM can carry it.
# The shipped PPO's settings (agents/hyperparams/ppo.yml: lr 1e-4, 5 epochs, gSDE, normalised
# rewards, 1.5e6 env steps) where the LSTM allows them. Backpropagation through time runs along each
# stored sequence, as long as a rollout (n_steps), one step after another, so the rollouts are 256
# steps of 16 envs (four sequences per 1024-sample minibatch) rather than PPO's 1024 of 8, and the
# critic is an MLP (enable_critic_lstm=False): about 7 minutes on one core. Pilots on the
# validation list (Example 1, seed 0; the shipped PPO: rmse_ss IQM 0.0061, tv_rate 60 /s at 6e5):
# 128-step rollouts of 16 envs, 512-sample minibatches, pi=[64]: 0.021 at 7e5 steps, tv_rate rising
# to 1,730 /s; 512-step rollouts of 8 envs: every validation episode diverged up to 3e5 steps;
# 1024-step rollouts of 8 envs, 2048-sample minibatches, lr 3e-4: 0.47 at 4e5 steps, 14 % diverged;
# these settings: 0.044 at 6e5 steps and 0.036 at 1e6, tv_rate 1,660 /s.
backlash_envs/Example1Randomized-v0: &ppo-lstm-defaults
  n_envs: 16
  n_timesteps: !!float 1.5e6
  policy: 'MlpLstmPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
  n_steps: 256
  batch_size: 1024
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 5
  ent_coef: 0.0
  learning_rate: !!float 1e-4
  clip_range: 0.2
  use_sde: true
  sde_sample_freq: 4
  policy_kwargs: "dict(log_std_init=-2, net_arch=dict(pi=[64, 64], vf=[64, 64]), lstm_hidden_size=32, enable_critic_lstm=False)"

backlash_envs/RobotArmRandomized-v0: &RobotArmRandomized-v0
  <<: *ppo-lstm-defaults

# The arm with its motor's armature (order 3): the same design, not tuned (no agent of this kind is shipped for it).
backlash_envs/MotorArmRandomized-v0: &MotorArmRandomized-v0
  <<: *ppo-lstm-defaults

# v1's ids (issue 49: the log reward, a plant known to +-10 %): the same settings as their v0 entries.
backlash_envs/Example1Randomized-v1:
  <<: *ppo-lstm-defaults
backlash_envs/RobotArmRandomized-v1:
  <<: *RobotArmRandomized-v0
backlash_envs/MotorArmRandomized-v1:
  <<: *MotorArmRandomized-v0
