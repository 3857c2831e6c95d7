# simplex_sac: the shipped SAC agents (each seed) drive; scheme1_aw takes over when |e| > bound and
# hands back after |e| <= back * bound has held for dwell seconds (agents.methods.simplex).
#
# How the settings were chosen, on the validation list only, by a rule fixed before any
# out-of-distribution split was run: bound = 2 x the 99th percentile, over the 5 SAC seeds x 50
# validation scenarios, of each episode's max |e| on t >= 5 s (Example 1: 0.0190 -> 0.038, rounded
# to 0.04; the arm: 0.0120 -> 0.024, rounded to 0.025): in distribution the learned policy keeps the
# wheel. back = 0.5 and dwell = 1 s are round values, not tuned. fallback_digest: the digest of
# the fallback's constants the bound was chosen with (agents.methods.residual.base_record); loading
# refuses a fallback built with other constants.
backlash_envs/Example1-v0: &Example1-v0
  learned: sac
  fallback: scheme1_aw
  fallback_digest: c56f8c6d9bc6c3c8
  bound: 0.04
  back: 0.5
  dwell: 1.0
backlash_envs/RobotArm-v0: &RobotArm-v0
  learned: sac
  fallback: scheme1_aw
  fallback_digest: 056f2c7d011286bc
  bound: 0.025
  back: 0.5
  dwell: 1.0

# v1's ids (issue 49: the log reward, a plant known to +-10 %): v0's settings, the bound chosen again
# by the same rule on v1's own SAC agents (issue 50: python -m agents.experiments.simplex_bound --envs
# backlash_envs/Example1-v1 backlash_envs/RobotArm-v1 backlash_envs/MotorArm-v1): Example 1 0.0286 ->
# 0.060, the arm 0.0095 -> 0.020. MotorArm has no entry: its SAC seeds lose tracking on some
# validation scenarios, so the rule gives 19.6 -> 39.1, past the state bound, a supervisor that never
# takes over (simplex_sac there would be SAC itself).
backlash_envs/Example1-v1:
  <<: *Example1-v0
  bound: 0.06
backlash_envs/RobotArm-v1:
  <<: *RobotArm-v0
  bound: 0.02
