"""The agents' names, in a module that imports nothing, so that the command line's ``--help`` and
argument errors need neither NumPy nor torch (:mod:`agents.rl.config` re-exports them)."""

#: The algorithms ``backlash train`` runs.
ALGOS = ("ppo", "sac", "td3", "ppo_lstm")
#: Residual agents by name -> the algorithm that trains them (on top of a baseline).
RESIDUAL_AGENTS = {"residual_sac": "sac", "residual_td3": "td3", "residual_ppo": "ppo"}
#: Every learned agent's name (``backlash list`` shows which are shipped for which task).
AGENT_NAMES = ALGOS + tuple(RESIDUAL_AGENTS)
#: Supervised agents (:mod:`agents.rl.simplex`): name -> the shipped agents that drive under a fallback controller.
SUPERVISED_AGENTS = {"simplex_sac": "sac"}
