# PPO hyperparameters in RL Zoo's format, keyed by env id (python -m rl_zoo3.train ... -c agents/hyperparams/ppo.yml).
# The shipped agents train on the Randomized ids with the env's default reward. 32 envs of the native
# batched env, 256-step rollouts (issue 32: 0.1.0 had 8 envs and 1024 steps, the same 8192 samples and the same
# updates per rollout, with a quarter of the policy's calls): 1.5e6 env steps, about 2 minutes on one core
# (0.1.0: 3-5). Pilot, Example 1, seed 0: validation IQM 0.0039 in 130 s (0.1.0's seed 0: 0.0052 in 292 s). gSDE with a small initial std:
# PPO's Gaussian exploration at +-v_max otherwise settles into bang-bang control. Pilots on the
# validation list (Example 1, 6e5 steps, seed 0): RL Zoo's usual lr 3e-4 with 10 epochs of 512-step
# rollouts peaks at 1e5 steps and then drifts into chattering (IQM 0.04 -> 0.22, tv_rate 87 -> 1,970 /s);
# lr 1e-4, 5 epochs of 1024-step rollouts and normalised rewards learn steadily (IQM 0.0063, tv_rate 60 /s).
# The shipped arm and MotorArm agents come from the compiled path (issue 40: backlash train --backend jax --seeds
# 0 1 2 3 4, one program of the five seeds, 124 s and 130 s on one core): test IQM 0.0022 [0.0021, 0.0023] and 0.0056
# [0.0054, 0.0058] against the SB3 runs' 0.0022 [0.0021, 0.0023] and 0.0059 [0.0055, 0.0063] they replaced
# (benchmarks/retrained_quality.py). Example 1's are still SB3's: its compiled seeds scored 0.0054 [0.0053, 0.0055]
# against 0.0043 [0.0042, 0.0045], three of the five selected at a chattering point (tv_rate 2,700-3,200 /s).
backlash_envs/Example1Randomized-v0: &ppo-defaults
  n_envs: 32
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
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

backlash_envs/RobotArmRandomized-v0: &RobotArmRandomized-v0
  <<: *ppo-defaults

# The arm with its motor's armature (order 3): the same design, not retuned.
backlash_envs/MotorArmRandomized-v0: &MotorArmRandomized-v0
  <<: *ppo-defaults
  # 0.1.0's 8 envs of 1024-step rollouts, kept: with 32 of 256 its test IQM was 0.035 [0.033, 0.037] against
  # 0.0059 [0.0055, 0.0063] (issue 32). The shipped agents are these settings' runs on the compiled path (above).
  n_envs: 8
  n_steps: 1024

# The paper's scenario alone (not what the shipped agents train on).
backlash_envs/Example1-v0: &Example1-v0
  <<: *ppo-defaults

backlash_envs/RobotArm-v0: &RobotArm-v0
  <<: *ppo-defaults

backlash_envs/MotorArm-v0: &MotorArm-v0
  <<: *ppo-defaults

# v1's ids (issue 49: the log reward, a plant known to +-10 %): their v0 entries' settings, trained on the compiled
# path (backend jax, a grid's seeds in one program; issue 50), and the model kept is the most accurate validation
# point whose median tv_rate is within 1.5x nmpc's on the validation list (192, 184 and 147 /s on Example 1, the
# arm and MotorArm: agents.training.model_selection.score_policy): on v1 the most accurate points chatter (PPO, the arm,
# seed 2: 2.3e-4 at 621 /s, where 5.3e-4 at 253 /s was passed on the way).
# PPO on v1: gSDE's initial log-std -3.5, not -2 (its noise is the latent features times the matrix, about 0.6 of the
# action's range at -2): at -2 the exploration alone moves v by about 30 per step, so every training rollout chatters
# past the reward's chatter scale (1,000 /s), the chatter factor is flat and the policy learnt bang-bang control (the
# arm, 10 seeds at 1.5e6 steps: 9 selected at tv_rate 2,480-2,860 /s, validation IQM 0.0055-0.0080). At -3.5 (pilot,
# the arm, seeds 0-2, 1.5e6 steps): 0.0015, 0.0014, 0.0017 at 52, 90, 48 /s, still falling at the end: 3e6 steps.
# The shipped arm agents (backlash train --algo ppo --env backlash_envs/RobotArmRandomized-v1 --seeds 0 1 2 3 4 5 6 7 8 9,
# one program, 1,758 s on a core shared with other work): validation IQM 7.5e-4 to 1.2e-3 at 155-234 /s, every seed
# selected within the bound (at 1.8e6 to 2.7e6 steps).
# The shipped Example 1 agents (the same command on backlash_envs/Example1Randomized-v1, 1,771 s): validation IQM
# 0.0030 to 0.0056 at 38-74 /s, kept at 0.9e6 to 3.0e6 steps (the curves are noisy; v0's PPO: 0.0043 on validation).
# PPO does not learn MotorArm on v1 with these settings: of the shipped 10 seeds (the same command, 1,618 s on a core
# shared with other work) four track (validation IQM 0.030, 0.057, 0.067 and 0.20 at 86-184 /s), and six never do or
# collapse (0.14 to 0.78, kept at 0.3e6 to 2.1e6 steps; four of them diverge on every validation episode after 0.9e6
# to 1.2e6 steps). v0's PPO, with log-std -2 on v0's reward, reached 0.0056 on test.
backlash_envs/Example1Randomized-v1: &ppo-v1
  <<: *ppo-defaults
  backend: jax
  validation_tv_bound: 290
  n_timesteps: !!float 3e6
  policy_kwargs: "dict(log_std_init=-3.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
backlash_envs/RobotArmRandomized-v1:
  <<: *ppo-v1
  validation_tv_bound: 275
backlash_envs/MotorArmRandomized-v1:
  <<: *ppo-v1
  validation_tv_bound: 220
  n_envs: 8
  n_steps: 1024
backlash_envs/Example1-v1:
  <<: *Example1-v0
backlash_envs/RobotArm-v1:
  <<: *RobotArm-v0
backlash_envs/MotorArm-v1:
  <<: *MotorArm-v0

# The two-mass drive (issue 51): v1's design on the compiled path; the kept point's median tv_rate within
# 1.5x cascade_gap's on the task's own validation list (38 /s). The shipped agents: backlash train --algo ppo --env
# backlash_envs/TwoMassDriveRandomized-v1 --seeds 0 1 2 3 4, one program of 2,353 s on a shared core; one seed keeps
# within the bound (their note).
backlash_envs/TwoMassDriveRandomized-v1:
  <<: *ppo-v1
  validation_tv_bound: 57
backlash_envs/TwoMassDrive-v1:
  <<: *Example1-v0
