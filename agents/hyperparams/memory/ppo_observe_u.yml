# Memory ablation (python -m agents.experiments.memory_ablation): PPO with the shipped agents/hyperparams/ppo.yml
# settings, and the actuator's output u appended (observe_u=True): the full-state upper bound.
# tests/test_memory_ablation.py checks that only env_kwargs differs from ppo.yml. Trained by
# backlash train --algo ppo --env backlash_envs/<Task>Randomized-v0 --hyperparams agents/hyperparams/memory/ppo_observe_u.yml --seeds 0 1 2 3 4 --out agents/pretrained/memory/ppo_observe_u-<Task>-v0
backlash_envs/Example1Randomized-v0: &ppo-observe-u
  n_envs: 8
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  env_kwargs:
    observe_u: true
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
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

backlash_envs/RobotArmRandomized-v0:
  <<: *ppo-observe-u

# The arm with its motor's armature: the same variant (no agent of it is shipped for that task).
backlash_envs/MotorArmRandomized-v0:
  <<: *ppo-observe-u
