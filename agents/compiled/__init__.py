"""Training with the env inside the compiled program (``backlash train --backend jax``).

The gymnax env (:mod:`backlash_envs.gymnax`), the observation normaliser, the replay buffer or the
rollout, and the networks' updates run in one jitted JAX program per run, and several seeds of one
task run in one program, vmapped. The algorithms are SB3's (the same losses, networks,
initialisation and settings), written over JAX arrays here: :mod:`~agents.compiled.sac`,
:mod:`~agents.compiled.ppo`; :mod:`~agents.compiled.run` drives them (validation, checkpoints,
the model files, which are SB3's: :mod:`~agents.compiled.export`).
"""
