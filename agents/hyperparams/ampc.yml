# ampc: nmpc's planner imitated by a network, DAgger on the learner's own states (agents.imitation).
#
# rounds: DAgger rounds after the teacher's own round 0; episodes: training episodes of the
# Randomized task gathered per round (2,000 labelled periods each); beta: the teacher's share of
# the periods in the learner's rounds; hidden: the network's tanh layers; epochs: Adam's passes over
# everything gathered, per round (warm-started from the last round's network). The round whose
# network scores best on the validation list is shipped. Set once from pilots on Example 1 and
# MotorArm on the validation list (seed 0); no out-of-distribution split was run to choose them. MotorArm
# gets more rounds: its validation IQM still fell by a quarter a round at round 7 (2.2e-4).
# After training, the inverse's deadband is chosen on the validation list (agents.imitation.policy.choose_deadband).
backlash_envs/Example1-v0: &Example1-v0
  rounds: 7
  episodes: 32
  beta: 0.5
  hidden: [128, 128]
  epochs: 10
backlash_envs/RobotArm-v0: &RobotArm-v0
  rounds: 7
  episodes: 32
  beta: 0.5
  hidden: [128, 128]
  epochs: 10
backlash_envs/MotorArm-v0: &MotorArm-v0
  rounds: 15
  episodes: 32
  beta: 0.5
  hidden: [128, 128]
  epochs: 10

# v1's ids (issue 49: the log reward, a plant known to +-10 %): the same settings as their v0 entries.
# The shipped v1 agents of Example 1 and the arm (issue 50): backlash train --algo ampc --env
# backlash_envs/<T>Randomized-v1 --seeds 0 1 2 3 4, seed after seed on a core shared with other work (357-615 s
# and 244-463 s a seed): validation IQM 6.5e-4 to 6.8e-4 and 1.5e-4 to 1.6e-4. MotorArm's likewise, two
# seed lists in two processes on the two cores (712-1,073 s a seed): validation IQM 7.33e-3 to 7.37e-3
# at 138-160 /s (the validation list's plants are known to +-10 %: v0's 2.2e-4 was on the exact plant).
backlash_envs/Example1-v1:
  <<: *Example1-v0
backlash_envs/RobotArm-v1:
  <<: *RobotArm-v0
backlash_envs/MotorArm-v1:
  <<: *MotorArm-v0
