"""Training the RL agents: one run on SB3, SBX or the compiled path (:mod:`~agents.training.train`),
grids of runs (:mod:`~agents.training.grid`) and model selection on the validation list."""
