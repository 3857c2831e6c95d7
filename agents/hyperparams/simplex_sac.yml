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

# v1's ids (issue 49: the log reward, a plant known to +-10 %): the same settings as their v0 entries.
backlash_envs/Example1-v1:
  <<: *Example1-v0
backlash_envs/RobotArm-v1:
  <<: *RobotArm-v0
