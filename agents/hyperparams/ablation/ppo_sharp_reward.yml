# Imitation ablation, "reward or not" (python -m agents.experiments.imitation_ablation): the shipped
# agents/hyperparams/ppo.yml settings of the arm (the compiled path's, as its shipped PPO was trained)
# with a reward ten times sharper in the error: reward = {error_scale: 0.002} (the env's documented
# keyword: the tracking factor is 1/2 at |e| = 0.002 instead of 0.02, so the last millimetres pay).
# Trained by backlash train --algo ppo --env backlash_envs/RobotArmRandomized-v0 --backend jax
# --hyperparams agents/hyperparams/ablation/ppo_sharp_reward.yml --seeds 0 1 2 3 4 --out DIR.
backlash_envs/RobotArmRandomized-v0:
  n_envs: 32
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  env_kwargs:
    reward:
      error_scale: 0.002
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
  n_steps: 256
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
