# SAC hyperparameters in RL Zoo's format, keyed by env id (python -m rl_zoo3.train ... -c agents/hyperparams/sac.yml).
# The shipped agents train on the Randomized ids (the benchmark's train split) with the env's default reward (the
# benchmark's reward): no reward overrides.
# The fast path (issue 32): SBX's SAC (JAX; backlash train's default backend for SAC, agents/training/sbx_backend.py) on 16
# envs of the native batched env with 8 gradient steps per 16 env steps: the same ratio of updates to samples as
# 0.1.0's 4 envs and 2 steps per 4, in a quarter of the calls. 3e5 env steps, 3.1-4.2 minutes on one core with the
# validation points (0.1.0: SB3, 4 envs, 13-22 minutes when two ran at once).
# The shipped SAC agents are still 0.1.0's (SB3, n_envs 4, gradient_steps 2: --backend sb3 with those settings):
# retrained on this path (5 seeds, issue 32) their test IQMs were 0.0033 [0.0033, 0.0034] (Example 1) and 0.0031
# [0.0030, 0.0031] (the arm) against 0.1.0's 0.0029 [0.0028, 0.0030] and 0.0026 [0.0025, 0.0026], worse by more than
# the intervals; MotorArm's 0.0144 [0.0133, 0.0157] matched 0.0151 [0.0140, 0.0165] but diverged on 5 of 500 test
# episodes (0.1.0's: none). 4.5e5 steps did not help (validation, Example 1 seeds 0-1: 0.0026, 0.0040; the arm seeds
# 0-2: 0.0032, 0.0031, 0.0027; 3e5: 0.0029, 0.0041 and 0.0034, 0.0031, 0.0026).
# Pilots on the validation list, seed 0, 3e5 steps: Example 1 16 envs / 8 steps 0.0029 in 206 s, 8 envs / 4 steps
# 0.0064 in 225 s, 16 envs / 16 steps 0.0030 at 2.4e5; the arm 16 / 8 0.0034 in 196 s (0.1.0's seed 0: 0.0025, 0.0030).
# The compiled path (issue 40: backlash train --backend jax --seeds 0 1 2 3 4, these settings, the five seeds in one
# program of 601 s, 1,012 s (a shared core) and 659 s on one core) did not reach the shipped agents either: test IQM
# 0.0044 [0.0044, 0.0045], 0.0027 [0.0027, 0.0028] and 0.0195 [0.0182, 0.0209] on Example 1, the arm and MotorArm
# (benchmarks/retrained_quality.py).
backlash_envs/Example1Randomized-v0: &sac-defaults
  n_envs: 16
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 8
  policy_kwargs: "dict(net_arch=[64, 64])"

backlash_envs/RobotArmRandomized-v0: &RobotArmRandomized-v0
  <<: *sac-defaults

# The arm with its motor's armature (order 3): the same design, not retuned.
backlash_envs/MotorArmRandomized-v0: &MotorArmRandomized-v0
  <<: *sac-defaults

# The paper's scenario alone (not what the shipped agents train on).
backlash_envs/Example1-v0: &Example1-v0
  <<: *sac-defaults

backlash_envs/RobotArm-v0: &RobotArm-v0
  <<: *sac-defaults

backlash_envs/MotorArm-v0: &MotorArm-v0
  <<: *sac-defaults

# v1's ids (issue 49: the log reward, a plant known to +-10 %): their v0 entries' settings, trained on the compiled
# path (backend jax, a grid's seeds in one program; issue 50), and the model kept is the most accurate validation
# point whose median tv_rate is within 1.5x nmpc's on the validation list (192, 184 and 147 /s on Example 1, the
# arm and MotorArm: agents.training.model_selection.score_policy): on v1 the most accurate points chatter (PPO, the arm,
# seed 2: 2.3e-4 at 621 /s, where 5.3e-4 at 253 /s was passed on the way).
# The shipped v1 agents (issue 50): backlash train --algo sac --env backlash_envs/Example1Randomized-v1 --backend jax
# --seeds 0 1 2 3 4 5 6 7 8 9, one program of 808 s on a core shared with other work: validation IQM 0.0021 to 0.0047
# at 121-281 /s (every seed kept within the bound, at 1.2e5 to 3e5 steps); the arm, the same command, 833 s: 0.0011
# to 0.0023 at 150-264 /s (1.8e5 to 3e5 steps); MotorArm, the same command, 1,351 s: eight seeds 0.013 to 0.048 at
# 88-217 /s, and seeds 3 and 5 never learn it (kept at 3e4 steps, IQM 1.7 and 4.4: shipped with a note saying so).
backlash_envs/Example1Randomized-v1:
  <<: *sac-defaults
  backend: jax
  validation_tv_bound: 290
backlash_envs/RobotArmRandomized-v1:
  <<: *RobotArmRandomized-v0
  backend: jax
  validation_tv_bound: 275
backlash_envs/MotorArmRandomized-v1:
  <<: *MotorArmRandomized-v0
  backend: jax
  validation_tv_bound: 220
backlash_envs/Example1-v1:
  <<: *Example1-v0
backlash_envs/RobotArm-v1:
  <<: *RobotArm-v0
backlash_envs/MotorArm-v1:
  <<: *MotorArm-v0

# The two-mass drive (issue 51): the paper tasks' design on the compiled path; the kept point's median tv_rate within
# 1.5x cascade_gap's on the task's own validation list (38 /s). The shipped agents: backlash train --algo sac --env
# backlash_envs/TwoMassDriveRandomized-v1 --seeds 0 1 2 3 4, one program of 1,583 s on a shared core; no seed keeps
# within the bound past 6e4 steps (their note).
backlash_envs/TwoMassDriveRandomized-v1:
  <<: *sac-defaults
  backend: jax
  validation_tv_bound: 57
backlash_envs/TwoMassDrive-v1:
  <<: *sac-defaults
