# TD3 hyperparameters in RL Zoo's format, keyed by env id (python -m rl_zoo3.train ... -c agents/hyperparams/td3.yml).
# The shipped agents train on the Randomized ids with the env's default reward. Four envs of the
# native batched env, two gradient steps per four env steps: 3e5 env steps, about 8 minutes on one core.
# The shipped arm agents come from the compiled path (issue 40: backlash train --backend jax --seeds 0 1 2 3 4, the
# five seeds in one program of 554 s on one core): test IQM 0.0046 [0.0045, 0.0046] against the SB3 runs' 0.0048
# [0.0047, 0.0048] they replaced (benchmarks/retrained_quality.py). Example 1's are still SB3's: its compiled seeds
# scored 0.0052 [0.0051, 0.0053] against 0.0044 [0.0043, 0.0045].
backlash_envs/Example1Randomized-v0: &td3-defaults
  n_envs: 4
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
  train_freq: 1
  gradient_steps: 2
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"

backlash_envs/RobotArmRandomized-v0: &RobotArmRandomized-v0
  <<: *td3-defaults

# The arm with its motor's armature (order 3): the same design, not tuned (no agent of this kind is shipped for it).
backlash_envs/MotorArmRandomized-v0: &MotorArmRandomized-v0
  <<: *td3-defaults

# The paper's scenario alone (not what the shipped agents train on).
backlash_envs/Example1-v0: &Example1-v0
  <<: *td3-defaults

backlash_envs/RobotArm-v0: &RobotArm-v0
  <<: *td3-defaults

backlash_envs/MotorArm-v0: &MotorArm-v0
  <<: *td3-defaults

# v1's ids (issue 49: the log reward, a plant known to +-10 %): their v0 entries' settings, trained on the compiled
# path (backend jax, a grid's seeds in one program; issue 50), and the model kept is the most accurate validation
# point whose median tv_rate is within 1.5x nmpc's on the validation list (192, 184 and 147 /s on Example 1, the
# arm and MotorArm: agents.training.model_selection.score_policy): on v1 the most accurate points chatter (PPO, the arm,
# seed 2: 2.3e-4 at 621 /s, where 5.3e-4 at 253 /s was passed on the way).
# TD3 on v1 learns bang-bang control (issue 50): the shipped Example 1 agents (backlash train --algo td3 --env
# backlash_envs/Example1Randomized-v1 --backend jax --seeds 0 ... 9, one program of 1,225 s on a core shared with other
# work) keep validation IQM 0.0045 to 0.0055, but at 3,900-4,700 /s at every point (no point within the bound: the
# most accurate is kept), and seed 3 diverges throughout; shipped with a note saying so. A tenth of the exploration
# noise is not the cure (noise_std 0.02, seeds 0-1, 295 s: 0.0043 and 0.0051 at 4,343 and 4,090 /s). The arm's
# likewise (--seeds 0 ... 9, one program of 1,113 s on a core shared with other work): validation IQM 0.0046 to
# 0.0051 at 3,800-4,100 /s, seeds 3, 4 and 6 diverge throughout; shipped with a note saying so. MotorArm's (one
# program of 1,873 s on a shared core) do not learn it: validation IQM 0.027 to 0.21, seven seeds past the bound
# (482-2,960 /s), seed 3 diverges throughout; shipped with a note saying so (TD3's first MotorArm agents).
backlash_envs/Example1Randomized-v1:
  <<: *td3-defaults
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
