# Residual SAC on top of the saturation-aware Scheme I (backlash train --algo sac --residual scheme1_aw),
# in RL Zoo's format keyed by env id; the run keys residual and residual_scale name the base and the
# correction's bound (v = v_base + residual_scale * a). Four envs of the native batched env, one gradient
# step per four env steps: 3e5 env steps, the from-scratch SAC's budget (agents/hyperparams/sac.yml),
# about 8 minutes on one core. The actor's output layer starts at zero, so the untrained agent is its
# base; learning starts after 2000 steps of uniform corrections.
#
# The agent sees e and v_prev of the last 8 observations (history=8; a loaded agent rebuilds them on
# the plain env). Pilots on the validation list, seed 0, up to 2e5 steps (those whose trend was
# plain stopped early), as the best point's rmse_ss IQM / median tv_rate; scheme1_aw: 0.0110 / 135
# on Example 1, 0.0113 / 111 on the arm:
#   Example 1, scale 10: present observation 0.0059 / 157; history=8 0.0053 / 143 (chosen);
#     history=8 at scale 20 0.0059 / 177; history=8 with chatter_weight 1.0 in the training reward
#     0.0061 / 161; the present observation with chatter_weight 1.0 at chatter_scale 500 0.0083 / 186;
#     history=8 with the smoothness term (agents.methods.smoothing) 1.0: 0.0090 / 150.
#   Robot arm: present observation, scale 10: 0.0080 / 194; history=8, scale 10: 0.0075 / 131;
#     history=8, scale 20: 0.0054 / 155 (chosen); with smoothness 0.5: 0.0056 / 154, 2: 0.0074 / 145,
#     20: 0.0164 / 306; with chatter_weight 1.0: 0.0064 / 238.
# On the arm the corrections at scale 10 sat at their bound (|a| > 0.95) 17 % of the time.
backlash_envs/Example1Randomized-v0: &residual-sac-defaults
  residual: scheme1_aw
  residual_scale: 10.0
  env_kwargs:
    history: 8
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.98
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  ent_coef: 'auto_0.05'
  policy_kwargs: "dict(net_arch=[64, 64])"

backlash_envs/RobotArmRandomized-v0: &RobotArmRandomized-v0
  <<: *residual-sac-defaults
  residual_scale: 20.0

# The arm with its motor's armature (order 3): the arm's design, not piloted, at 9e4 env steps: two
# first runs to 3e5 (validated every 3e4 steps) had their best validation point at 9e4 and 3e4 steps
# (rmse_ss IQM 0.0172 and 0.0181, scheme1_aw's 0.0183) and no better one later. The five shipped seeds
# ran at 9e4, 631 to 1,179 s each on a core shared with other jobs.
backlash_envs/MotorArmRandomized-v0: &MotorArmRandomized-v0
  <<: *residual-sac-defaults
  residual_scale: 20.0
  n_timesteps: !!float 9e4

# v1's ids (issue 49: the log reward, a plant known to +-10 %): the same settings as their v0 entries.
# Example 1's v1 agents (issue 50: --seeds 0 1 2 and --seeds 3 4, two processes on the two cores, 368-682 s
# a seed): validation IQM 0.0044-0.0047 at 113-122 /s (scheme1_aw: 0.0110 at 135 /s on v1's validation list).
backlash_envs/Example1Randomized-v1:
  <<: *residual-sac-defaults
# The arm's v1 agents (backlash train --algo sac --residual scheme1_aw --env backlash_envs/RobotArmRandomized-v1
# --seeds 0 1 2 3 4, one process beside other runs, 788-1,247 s a seed): validation IQM 0.0034-0.0036
# at 143-180 /s (v0's: 0.0054 at 161 /s).
backlash_envs/RobotArmRandomized-v1:
  <<: *RobotArmRandomized-v0
# MotorArm's v1 agents (issue 50: backlash train --algo sac --residual scheme1_aw --env
# backlash_envs/MotorArmRandomized-v1 --seeds 0 1 2 and --seeds 3 4, two processes on the two cores,
# 220-276 s a seed) do not learn the task beyond their base: every validation point of every seed lies
# within 0.0187-0.0193 (scheme1_aw's 0.0198 at 586 /s), the kept ones at 1,870-2,020 /s.
backlash_envs/MotorArmRandomized-v1:
  <<: *MotorArmRandomized-v0
